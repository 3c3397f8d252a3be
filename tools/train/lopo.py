#!/usr/bin/python3
"""Leave-one-patient-out evaluation of the pose network: one training per held-out export (one export per patient,
as `twinlabel export --format regression` writes it for a patient's project), with the other exports as training
data, then a table per held-out patient (frames, translation error mm, rotation error deg, vertex error mm, and the
mean-pose baseline) with the mean and standard deviation over the folds.

Takes every option of train_pose_net.py (epochs, stride, augmentations, backbone ...) except --val, which it sets
per fold; --out receives one folder per fold (pose_net.pt) and lopo.json. No ONNX is exported per fold.

  /usr/bin/python3 tools/train/lopo.py --exports EXPORT_A EXPORT_B EXPORT_C ... --out LOPO_DIR --epochs 4
"""
import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import train_pose_net as tp  # noqa: E402

COLUMNS = [("frames", "frames", "{:d}"), ("translation_mm", "translation mm", "{:.2f}"),
           ("rotation_deg", "rotation deg", "{:.2f}"), ("vertex_mm", "vertex mm", "{:.2f}"),
           ("mean_pose_vertex_mm", "mean-pose vertex mm", "{:.2f}")]


def table(rows):
    """Markdown table: one line per held-out patient, then mean and std (over folds, ddof 0)."""
    head = "| held-out patient | " + " | ".join(c[1] for c in COLUMNS) + " |"
    lines = [head, "|" + "---|" * (len(COLUMNS) + 1)]
    for r in rows:
        lines.append(f"| {r['export']} | " + " | ".join(fmt.format(r[k]) for k, _, fmt in COLUMNS) + " |")
    for label, fn in (("mean", np.mean), ("std", np.std)):
        cells = []
        for k, _, fmt in COLUMNS:
            v = float(fn([r[k] for r in rows]))
            cells.append(f"{v:.1f}" if k == "frames" else f"{v:.2f}")
        lines.append(f"| **{label}** | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main():
    ap = tp.make_parser()
    ap.description = __doc__
    ap.formatter_class = argparse.RawDescriptionHelpFormatter
    ap.add_argument("--folds", nargs="*", default=None,
                    help="names of the exports to hold out in turn (default: every export)")
    a = ap.parse_args()
    if a.val:
        sys.exit("lopo.py sets --val per fold; leave it out")
    names = [os.path.basename(os.path.normpath(e)) for e in a.exports]
    if len(set(names)) != len(names):
        sys.exit("export folder names must differ (they name the patients)")
    folds = a.folds if a.folds else names
    for f in folds:
        if f not in names:
            sys.exit(f"--folds {f}: not one of the exports ({', '.join(names)})")
    if len(names) < 2:
        sys.exit("leave-one-patient-out needs at least two exports")
    os.makedirs(a.out, exist_ok=True)
    t0 = time.time()
    rows = []
    for i, name in enumerate(folds):
        fold = argparse.Namespace(**vars(a))
        fold.val = [name]
        fold.no_export = True
        fold.quiet = True
        fold.out = os.path.join(a.out, "fold-" + name)
        card = tp.run(fold)
        ev = dict(card["training"]["evaluation"][0])
        rows.append(ev)
        print(f"fold {i + 1}/{len(folds)} {name}: {ev['frames']} frames, translation {ev['translation_mm']:.2f} mm, "
              f"rotation {ev['rotation_deg']:.2f} deg, vertex {ev['vertex_mm']:.2f} mm "
              f"(mean pose {ev['mean_pose_vertex_mm']:.2f} mm) [{time.time() - t0:.0f} s]", file=sys.stderr)
    settings = {k: v for k, v in vars(a).items() if k not in ("exports", "out", "folds", "val")}
    summary = {"folds": rows, "settings": settings, "seconds": round(time.time() - t0)}
    for k, _, _ in COLUMNS:
        vals = [r[k] for r in rows]
        summary[k] = {"mean": float(np.mean(vals)), "std": float(np.std(vals))}
    json.dump(summary, open(os.path.join(a.out, "lopo.json"), "w"), indent=1)
    print(table(rows))
    print(f"\n{len(rows)} folds in {time.time() - t0:.0f} s; per-fold results in {a.out}/lopo.json")


if __name__ == "__main__":
    main()
