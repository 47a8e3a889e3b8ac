#!/usr/bin/env python3
"""Model selection on val: for every split, the committed leak-free compact JMID candidates
(budget x seed x sampler) with their val SADE/SFDE, the one with the lowest val SADE, and
that candidate's test SADE/SFDE against deterministic CV's. Reads only the JSON files written
by `sicnav-jmid eval` (scripts/val_selection.sh and the committed test evaluations); run from
the repository root: python3 crates/sicnav-jmid/scripts/val_selection_table.py"""
import json
import os

W = "crates/sicnav-jmid/weights"
SPLITS = ["eth", "hotel", "univ", "zara1", "zara2"]
# (folder, label); the Table I folder names its files after the model kind.
CANDIDATES = [("{s}", "40 ep"), ("long/{s}", "120 ep"), ("long240/{s}", "240 ep"),
              ("seed1_240/{s}", "240 ep seed 1"), ("long360/{s}", "360 ep")]
SAMPLERS = [("ddpm", "DDPM"), ("ddim2_eta0", "DDIM-2"), ("ddim2_eta1", "DDIM-2 eta 1")] + [
    (f"ddim2_eta{eta}_ns{ns}", f"DDIM-2 eta {eta} ns {ns}") for eta in (0, 1) for ns in ("0.5", "0.7", "0.85")]


def load(path):
    if not os.path.isfile(path):
        return None
    with open(path) as f:
        return json.load(f)["metrics"]


def files(folder, tag, part):
    table_one = "/" not in folder.split(W + "/", 1)[1]
    if table_one:
        return os.path.join(folder, f"{part}_jmid_{tag}.json")
    short = tag.replace("ddim2_eta0", "ddim2")
    return os.path.join(folder, f"{part}_{short}.json")


def main():
    picks = []
    for s in SPLITS:
        cv_val = load(f"{W}/{s}/val_cv.json")
        cv_test = load(f"{W}/{s}/eval_cv.json")
        rows = []
        for pattern, label in CANDIDATES:
            folder = os.path.join(W, pattern.format(s=s))
            for tag, name in SAMPLERS:
                v = load(files(folder, tag, "val"))
                t = load(files(folder, tag, "eval"))
                if v is not None:
                    rows.append((v["sade"], v["sfde"], f"{label}, {name}", t))
        print(f"\n{s}: val CV {cv_val['sade']:.3f}/{cv_val['sfde']:.3f}" if cv_val else f"\n{s}:")
        for sade, sfde, name, t in sorted(rows):
            test = f"{t['sade']:.3f}/{t['sfde']:.3f}" if t else "-"
            print(f"  {name:28s} val {sade:.3f}/{sfde:.3f}  test {test}")
        if rows:
            best = min(rows)
            picks.append((s, best, cv_test))
    print("\n| split | selected on val | val SADE/SFDE (CV) | test ADE/FDE | test SADE/SFDE | CV test SADE/SFDE |")
    print("| --- | --- | --- | --- | --- | --- |")
    done = []
    for s, (sade, sfde, name, t), cv in picks:
        cv_val = load(f"{W}/{s}/val_cv.json")
        val = f"{sade:.3f}/{sfde:.3f} ({cv_val['sade']:.3f}/{cv_val['sfde']:.3f})"
        if t is None or cv is None:
            print(f"| {s} | {name} | {val} | - | - | - |")
            continue
        done.append((t, cv))
        print(f"| {s} | {name} | {val} | {t['ade']:.2f}/{t['fde']:.2f} | "
              f"{t['sade']:.4f}/{t['sfde']:.3f} | {cv['sade']:.4f}/{cv['sfde']:.3f} |")
    if len(done) == len(SPLITS):
        avg = lambda k, src: sum(p[src][k] for p in done) / len(done)
        print(f"| avg | | | {avg('ade', 0):.3f}/{avg('fde', 0):.3f} | "
              f"{avg('sade', 0):.4f}/{avg('sfde', 0):.3f} | {avg('sade', 1):.4f}/{avg('sfde', 1):.3f} |")
    print(f"\n{sum(1 for _ in iter_val_files())} val evaluations")


def iter_val_files():
    for root, _, names in os.walk(W):
        for n in names:
            if n.startswith("val_") and n.endswith(".json") and n != "val_cv.json":
                yield os.path.join(root, n)

if __name__ == "__main__":
    main()
