#!/usr/bin/env bash
# Model selection on the val folders (no test data): every committed leak-free compact JMID
# of a split, scored on that split's val/ folder with DDPM, DDIM-2 (eta 0) and DDIM-2
# (eta 1), plus deterministic CV. Writes val_<sampler>.json next to each weights file
# (val_cv.json under weights/<split>/). Run from the repository root after
#   cargo build --release -p sicnav-jmid
# Usage: crates/sicnav-jmid/scripts/val_selection.sh [split ...]   (default: all five)
set -euo pipefail
W=crates/sicnav-jmid/weights
BIN=${BIN:-./target/release/sicnav-jmid}
export RAYON_NUM_THREADS=${RAYON_NUM_THREADS:-1}
candidates() {
  case $1 in
    eth) echo "$W/eth/jmid.safetensors $W/long/eth/jmid.safetensors $W/long240/eth/jmid.safetensors" ;;
    hotel) echo "$W/hotel/jmid.safetensors $W/long/hotel/jmid.safetensors $W/long240/hotel/jmid.safetensors" ;;
    univ) echo "$W/univ/jmid.safetensors $W/long/univ/jmid.safetensors $W/long240/univ/jmid.safetensors" ;;
    zara1) echo "$W/zara1/jmid.safetensors $W/long/zara1/jmid.safetensors $W/long240/zara1/jmid.safetensors" ;;
    zara2) echo "$W/zara2/jmid.safetensors $W/long/zara2/jmid.safetensors $W/long240/zara2/jmid.safetensors $W/seed1_240/zara2/jmid.safetensors $W/long360/zara2/jmid.safetensors" ;;
  esac
}
for S in "${@:-eth hotel univ zara1 zara2}"; do
  for s in $S; do
    [ -f $W/$s/val_cv.json ] || $BIN eval --split $s --val --model cv --out $W/$s/val_cv.json | tail -1
    for f in $(candidates $s); do
      [ -f "$f" ] || continue
      d=$(dirname "$f")
      [ -f $d/val_ddim2.json ] || $BIN eval --split $s --val --model jmid --sampler ddim --steps 2 --eta 0 --weights "$f" --out $d/val_ddim2.json | tail -1
      [ -f $d/val_ddim2_eta1.json ] || $BIN eval --split $s --val --model jmid --sampler ddim --steps 2 --eta 1 --weights "$f" --out $d/val_ddim2_eta1.json | tail -1
      [ -f $d/val_ddpm.json ] || $BIN eval --split $s --val --model jmid --sampler ddpm --weights "$f" --out $d/val_ddpm.json | tail -1
    done
  done
done
