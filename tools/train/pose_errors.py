#!/usr/bin/python3
"""The pose errors of docs/metrics.md, as tracking/pose_errors.h computes them in C++ (numpy only):
translation error at the twin's centroid (mm), rotation error as the geodesic angle (deg), vertex error as the
mean distance over every vertex of the reference mesh (mm), and the translation at the mesh file's origin as an
extra figure. Poses are (N, 12) arrays: R row-major then t (mm); predicted rotations are orthonormalised first.

As a program it prints the errors of pose pairs as JSON, for the C++ test that both agree
(tests/tracking/pose_errors_test.cpp):
  /usr/bin/python3 tools/train/pose_errors.py --ply MESH.ply --centroid X Y Z --poses PAIRS.json
PAIRS.json: {"predicted": [[12 values], ...], "label": [[12 values], ...]}.
"""
import argparse
import json
import sys

import numpy as np

from ply_vertices import read_ply_vertices


def orthonormalise(p):
    """Nearest rotation (SVD, det +1) of each row's R; t kept. p: (N, 12)."""
    p = np.asarray(p, dtype=np.float64)
    R = p[:, :9].reshape(-1, 3, 3)
    U, _, Vt = np.linalg.svd(R)
    d = np.sign(np.linalg.det(U @ Vt))
    D = np.tile(np.eye(3), (len(p), 1, 1))
    D[:, 2, 2] = d
    R = U @ D @ Vt
    return np.concatenate([R.reshape(-1, 9), p[:, 9:]], axis=1)


def pose_errors(pred, label, vertices, centroid, chunk=64):
    """Per-pose errors of pred against label (both (N, 12), the same frame as `vertices` and `centroid`, mm).
    Returns a dict of (N,) arrays: translation_mm, rotation_deg, vertex_mm, origin_translation_mm."""
    pred = orthonormalise(pred)
    label = np.asarray(label, dtype=np.float64)
    vertices = np.asarray(vertices, dtype=np.float64)
    c = np.asarray(centroid, dtype=np.float64).reshape(3)
    Rp, Rl = pred[:, :9].reshape(-1, 3, 3), label[:, :9].reshape(-1, 3, 3)
    tp, tl = pred[:, 9:], label[:, 9:]
    # Geodesic angle of Rp Rl^T from its trace, clipped against rounding.
    cos = (np.einsum("bij,bij->b", Rp, Rl) - 1) / 2
    rotation = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    translation = np.linalg.norm((Rp - Rl) @ c + (tp - tl), axis=1)
    origin = np.linalg.norm(tp - tl, axis=1)
    vertex = np.empty(len(pred))
    dR = Rp - Rl
    dt = tp - tl
    for i in range(0, len(pred), chunk):  # (chunk, V, 3) at a time: bounded memory for big meshes
        d = np.einsum("bij,vj->bvi", dR[i:i + chunk], vertices) + dt[i:i + chunk, None]
        vertex[i:i + chunk] = np.linalg.norm(d, axis=2).mean(1)
    return {"translation_mm": translation, "rotation_deg": rotation, "vertex_mm": vertex,
            "origin_translation_mm": origin}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ply", required=True)
    ap.add_argument("--centroid", type=float, nargs=3, required=True)
    ap.add_argument("--poses", required=True)
    a = ap.parse_args()
    pairs = json.load(open(a.poses))
    e = pose_errors(np.array(pairs["predicted"]), np.array(pairs["label"]), read_ply_vertices(a.ply), a.centroid)
    json.dump({k: [float(x) for x in v] for k, v in e.items()}, sys.stdout)
    print()


if __name__ == "__main__":
    main()
