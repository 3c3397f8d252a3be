#!/usr/bin/python3
"""Open3D side of bench_icp: point-to-plane ICP of SOURCE.ply onto TARGET.ply (target normals from the file),
from the identity, timed over repeats. Writes one JSON document: per-run ms, fitness, inlier RMSE, transformation.
Run with Debian's /usr/bin/python3 (python3-open3d 0.16)."""
import argparse
import json
import time

import numpy as np
import open3d as o3d


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("source")
    ap.add_argument("target")
    ap.add_argument("--max-distance", type=float, required=True)
    ap.add_argument("--iterations", type=int, required=True)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--fixed", action="store_true",
                    help="run exactly --iterations (convergence thresholds 0), else Open3D's defaults (1e-6)")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    source = o3d.io.read_point_cloud(a.source)
    target = o3d.io.read_point_cloud(a.target)
    if not target.has_normals():
        raise SystemExit("the target PLY has no normals")
    eps = 0.0 if a.fixed else 1e-6
    criteria = o3d.pipelines.registration.ICPConvergenceCriteria(
        relative_fitness=eps, relative_rmse=eps, max_iteration=a.iterations)
    method = o3d.pipelines.registration.TransformationEstimationPointToPlane()
    ms = []
    result = None
    for _ in range(a.repeats):
        t0 = time.perf_counter()
        result = o3d.pipelines.registration.registration_icp(
            source, target, a.max_distance, np.eye(4), method, criteria)
        ms.append(1000.0 * (time.perf_counter() - t0))
    doc = {"open3d": o3d.__version__, "ms": ms, "fitness": result.fitness, "rmse": result.inlier_rmse,
           "source_points": len(source.points), "target_points": len(target.points),
           "transformation": np.asarray(result.transformation).tolist()}
    with open(a.out, "w") as f:
        json.dump(doc, f)


if __name__ == "__main__":
    main()
