#!/usr/bin/env bash
# The noise-scale candidates of the val selection: every committed leak-free compact JMID of a
# split (as in val_selection.sh) with DDIM-2, eta 0 and 1, and its Gaussian draws scaled by
# 0.5, 0.7 and 0.85, scored on the split's val/ folder. Writes val_<sampler>_ns<s>.json next
# to the weights (val_jmid_<sampler>_ns<s>.json in the Table I folders). Run from the
# repository root after `cargo build --release -p sicnav-jmid`.
# Usage: crates/sicnav-jmid/scripts/val_noise_scale.sh [split ...]   (default: all five)
set -euo pipefail
W=crates/sicnav-jmid/weights
BIN=${BIN:-./target/release/sicnav-jmid}
export RAYON_NUM_THREADS=${RAYON_NUM_THREADS:-1}
for s in ${@:-eth hotel univ zara1 zara2}; do
  for d in $W/$s $W/long/$s $W/long240/$s $W/seed1_240/$s $W/long360/$s; do
    [ -f $d/jmid.safetensors ] || continue
    for ns in 0.5 0.7 0.85; do
      for eta in 0 1; do
        if [ $d = $W/$s ]; then out=$d/val_jmid_ddim2_eta${eta}_ns$ns.json
        elif [ $eta = 0 ]; then out=$d/val_ddim2_ns$ns.json
        else out=$d/val_ddim2_eta1_ns$ns.json; fi
        [ -f $out ] || $BIN eval --split $s --val --model jmid --sampler ddim --steps 2 --eta $eta \
          --noise-scale $ns --weights $d/jmid.safetensors --out $out | tail -1
      done
    done
  done
done
