#!/usr/bin/env python3
# Scores a synthetic scene's keyframe proposals against its exact ground truth: the mean vertex error of the
# parenchyma (mm) of each proposal (`twinlabel proposals PROJECT --json`) and, when given, of the start it came
# from (a pose-track JSON of the network's predictions, `twinlabel register learned --out-poses`), with the share
# within 1 / 2 mm and the grades of those worse than 3 mm.
# usage: score_proposals.py SCENE_DIR PROPOSALS.json [STARTS.json]   (SCENE_DIR: `twinlabel synth --out`)
# Needs numpy (/usr/bin/python3 on Debian).
import json
import sys

import numpy as np


def ply_vertices(path):
    data = open(path, 'rb').read()
    end = data.index(b'end_header\n') + len(b'end_header\n')
    header = data[:end].decode().splitlines()
    if 'format binary_little_endian 1.0' not in header:
        sys.exit(f'{path}: only binary little-endian PLY is read')
    count = int(next(l for l in header if l.startswith('element vertex')).split()[-1])
    floats = sum(1 for l in header if l.startswith('property float'))
    return np.frombuffer(data[end:end + count * 4 * floats], dtype='<f4').reshape(count, floats)[:, :3].astype(float)


def pose(entry):
    return np.array(entry['R'], dtype=float).reshape(3, 3), np.array(entry['t'], dtype=float)


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__ or 'usage: score_proposals.py SCENE_DIR PROPOSALS.json [STARTS.json]')
    scene = sys.argv[1]
    vertices = ply_vertices(scene + '/twin/parenchyma.ply')
    truth = {f['index']: pose(f) for f in json.load(open(scene + '/gt.json'))['frames']}
    starts = {}
    if len(sys.argv) == 4:
        starts = {f['index']: pose(f) for f in json.load(open(sys.argv[3]))['frames']}

    def error(rt, frame):
        (r, t), (rg, tg) = rt, truth[frame]
        return float(np.linalg.norm((vertices @ r.T + t) - (vertices @ rg.T + tg), axis=1).mean())

    rows = []
    for p in sorted(json.load(open(sys.argv[2]))['proposals'], key=lambda p: p['frame']):
        frame = p['frame']
        e = error(pose(p['cam_from_twin']), frame)
        s = error(starts[frame], frame) if frame in starts else float('nan')
        rows.append((frame, s, e, p['grade']))
        print(f'frame {frame:5d}: start {s:7.2f} mm -> {e:7.2f} mm  {p["grade"]}')
    if not rows:
        sys.exit('no proposals')
    e = np.array([r[2] for r in rows])
    bad = [r for r in rows if r[2] > 3]
    print(f'{len(rows)} proposals: median {np.median(e):.2f} mm, within 1 mm {100 * np.mean(e <= 1):.0f} %, '
          f'within 2 mm {100 * np.mean(e <= 2):.0f} %; worse than 3 mm {len(bad)}, of them not trusted '
          f'{sum(r[3] == "not_trusted" for r in bad)}, high {sum(r[3] == "high" for r in bad)}')
    high = [r for r in rows if r[3] == 'high']
    if high:
        print(f'graded high: {len(high)}, worst {max(r[2] for r in high):.2f} mm')


if __name__ == '__main__':
    main()
