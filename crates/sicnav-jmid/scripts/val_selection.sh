#!/usr/bin/env bash
# Model selection on the val folders (no test data): every committed leak-free compact JMID of a
# split, scored on that split's val/ folder with DDPM, DDIM-2 (eta 0) and DDIM-2 (eta 1), plus
# deterministic CV. Writes val_<sampler>.json next to each weights file (val_jmid_<sampler>.json
# and val_cv.json in the Table I folders weights/<split>/, which hold iMID too). Run from the
# repository root after `cargo build --release -p sicnav-jmid`; files present are skipped.
# Usage: crates/sicnav-jmid/scripts/val_selection.sh [split ...]   (default: all five)
set -euo pipefail
W=crates/sicnav-jmid/weights
BIN=${BIN:-./target/release/sicnav-jmid}
export RAYON_NUM_THREADS=${RAYON_NUM_THREADS:-1}
for s in ${@:-eth hotel univ zara1 zara2}; do
  [ -f $W/$s/val_cv.json ] || $BIN eval --split $s --val --model cv --out $W/$s/val_cv.json | tail -1
  for d in $W/$s $W/long/$s $W/long240/$s $W/seed1_240/$s $W/long360/$s; do
    [ -f $d/jmid.safetensors ] || continue
    if [ $d = $W/$s ]; then p=$d/val_jmid_; e0=ddim2_eta0; else p=$d/val_; e0=ddim2; fi
    [ -f ${p}$e0.json ] || $BIN eval --split $s --val --model jmid --sampler ddim --steps 2 --eta 0 \
      --weights $d/jmid.safetensors --out ${p}$e0.json | tail -1
    [ -f ${p}ddim2_eta1.json ] || $BIN eval --split $s --val --model jmid --sampler ddim --steps 2 --eta 1 \
      --weights $d/jmid.safetensors --out ${p}ddim2_eta1.json | tail -1
    [ -f ${p}ddpm.json ] || $BIN eval --split $s --val --model jmid --sampler ddpm \
      --weights $d/jmid.safetensors --out ${p}ddpm.json | tail -1
  done
done
