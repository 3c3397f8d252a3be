#!/usr/bin/env python3
"""Independent check of a BOP scenewise dataset (as `twinlabel export --format bop` writes it).

Reads only the files, with the Python standard library (its own PNG decoder), so it shares no code with the
exporter. Checks, per the BOP format (bop_toolkit conventions):
  - camera.json has fx, fy, cx, cy, width, height;
  - models/models_info.json lists every obj_id used, with a positive diameter, and models/obj_XXXXXX.ply exists
    with vertices;
  - each train|val|test/<6-digit scene>/ has scene_camera.json, scene_gt.json, scene_gt_info.json with the same
    image ids; cam_K is 3x3 with the camera's size; cam_R_m2c is a rotation (to 1e-4: published ground truth is rounded); cam_t_m2c is finite (mm);
  - gt_info entries align with gt entries; px_count_visib and px_count_valid <= px_count_all (visib may exceed valid: valid needs depth); visib_fract equals
    px_count_visib / px_count_all; bboxes are [x, y, w, h];
  - rgb/<im_id>.png exists with the camera's size; where the scene has mask/ and mask_visib/ folders,
    <im_id>_<gt_idx>.png exist in them, and the
    non-zero pixels of each mask equal px_count_valid (mask) and px_count_visib (mask_visib), and lie inside
    bbox_visib (bop_toolkit's convention: w = x_max - x_min, so the box spans x .. x + w inclusive).
Usage: check_bop_layout.py DATASET_DIR [--max-images N] [--rotation-tolerance T] [--partial]
The last two are for published datasets: LM-O's rotations are orthonormal to only ~1e-2, and samples ship a
subset of the images and models (--partial skips missing rgb and model files).
Prints "ok: ..." and exits 0, or lists the problems and exits 1 (2 for usage errors).
"""
import json
import math
import os
import struct
import sys
import zlib


def read_png(path):
    """Returns (width, height, channels, rows) of an 8-bit non-interlaced PNG; rows are bytes objects."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG")
    pos, idat, header = 8, [], None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
    if header is None:
        raise ValueError("no IHDR")
    width, height, depth, colour, _, _, interlace = header
    channels = {0: 1, 2: 3, 4: 2, 6: 4}.get(colour)
    if depth != 8 or channels is None or interlace:
        raise ValueError("unsupported PNG (depth %d, colour %d, interlace %d)" % (depth, colour, interlace))
    raw = zlib.decompress(b"".join(idat))
    stride = width * channels
    rows, prev = [], bytearray(stride)
    for y in range(height):
        start = y * (stride + 1)
        kind, line = raw[start], bytearray(raw[start + 1:start + 1 + stride])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b = prev[i]
            c = prev[i - channels] if i >= channels else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 255
            elif kind != 0:
                raise ValueError("bad PNG filter %d" % kind)
        rows.append(bytes(line))
        prev = line
    return width, height, channels, rows


def is_rotation(r, tolerance=1e-4):
    m = [r[0:3], r[3:6], r[6:9]]
    for i in range(3):
        for j in range(3):
            dot = sum(m[k][i] * m[k][j] for k in range(3))
            if abs(dot - (1.0 if i == j else 0.0)) > tolerance:
                return False
    det = (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))
    return abs(det - 1.0) < tolerance


def load_json(path, problems):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        problems.append("%s: %s" % (path, e))
        return None


def check(root, max_images, rotation_tolerance=1e-4, partial=False):
    problems = []
    camera = load_json(os.path.join(root, "camera.json"), problems)
    if camera is not None:
        for key in ("fx", "fy", "cx", "cy", "width", "height"):
            if key not in camera:
                problems.append("camera.json: no %s" % key)
    models = load_json(os.path.join(root, "models", "models_info.json"), problems) or {}
    for obj, info in models.items():
        if not (isinstance(info.get("diameter"), (int, float)) and info["diameter"] > 0):
            problems.append("models_info.json: object %s has no positive diameter" % obj)
        ply = os.path.join(root, "models", "obj_%06d.ply" % int(obj))
        if partial and not os.path.exists(ply):
            continue
        try:
            with open(ply, "rb") as f:
                head = f.read(4096).decode("latin-1")
            counts = [int(l.split()[2]) for l in head.splitlines() if l.startswith("element vertex")]
            if not head.startswith("ply") or not counts or counts[0] <= 0:
                problems.append("%s: not a PLY with vertices" % ply)
        except OSError as e:
            problems.append("%s: %s" % (ply, e))
    scenes, images, masks = 0, 0, 0
    for split in ("train", "val", "test"):
        split_dir = os.path.join(root, split)
        if not os.path.isdir(split_dir):
            continue
        for scene in sorted(os.listdir(split_dir)):
            sdir = os.path.join(split_dir, scene)
            if not (len(scene) == 6 and scene.isdigit() and os.path.isdir(sdir)):
                problems.append("%s: scene folders are 6-digit ids" % sdir)
                continue
            scenes += 1
            cams = load_json(os.path.join(sdir, "scene_camera.json"), problems)
            gts = load_json(os.path.join(sdir, "scene_gt.json"), problems)
            infos = load_json(os.path.join(sdir, "scene_gt_info.json"), problems)
            if cams is None or gts is None or infos is None:
                continue
            if set(cams) != set(gts) or set(gts) != set(infos):
                problems.append("%s: scene_camera/scene_gt/scene_gt_info list different images" % sdir)
            for im in sorted(gts, key=int)[:max_images]:
                images += 1
                where = "%s image %s" % (sdir, im)
                k = cams.get(im, {}).get("cam_K", [])
                if len(k) != 9 or k[1] != 0 or k[3] != 0 or k[6:] != [0, 0, 1]:
                    problems.append("%s: cam_K is not a 3x3 intrinsic matrix" % where)
                rgb = os.path.join(sdir, "rgb", "%06d.png" % int(im))
                if partial and not os.path.exists(rgb):
                    continue
                try:
                    w, h, _, _ = read_png(rgb)
                    if camera is not None and (w, h) != (camera.get("width"), camera.get("height")):
                        problems.append("%s: rgb is %dx%d, camera.json says %sx%s" %
                                        (where, w, h, camera.get("width"), camera.get("height")))
                except (OSError, ValueError) as e:
                    problems.append("%s: %s" % (rgb, e))
                if len(gts[im]) != len(infos.get(im, [])):
                    problems.append("%s: %d gt entries but %d gt_info entries" % (where, len(gts[im]), len(infos.get(im, []))))
                    continue
                for idx, (gt, info) in enumerate(zip(gts[im], infos[im])):
                    if str(gt.get("obj_id")) not in models:
                        problems.append("%s: obj_id %s is not in models_info.json" % (where, gt.get("obj_id")))
                    r, t = gt.get("cam_R_m2c", []), gt.get("cam_t_m2c", [])
                    if len(r) != 9 or not is_rotation(r, rotation_tolerance):
                        problems.append("%s gt %d: cam_R_m2c is not a rotation" % (where, idx))
                    if len(t) != 3 or not all(math.isfinite(v) for v in t):
                        problems.append("%s gt %d: cam_t_m2c is not 3 finite numbers" % (where, idx))
                    a, v, s = info.get("px_count_all", -1), info.get("px_count_valid", -1), info.get("px_count_visib", -1)
                    if not (0 <= s <= a and 0 <= v <= a):
                        problems.append("%s gt %d: pixel counts out of order (all %s valid %s visib %s)" % (where, idx, a, v, s))
                    if a > 0 and abs(info.get("visib_fract", -1) - s / a) > 1e-4:
                        problems.append("%s gt %d: visib_fract %s is not px_count_visib / px_count_all" % (where, idx, info.get("visib_fract")))
                    for box in ("bbox_obj", "bbox_visib"):
                        if len(info.get(box, [])) != 4 or info[box][2] < -1 or info[box][3] < -1:
                            problems.append("%s gt %d: %s is not [x, y, w, h]" % (where, idx, box))
                    for folder, expected in (("mask", v), ("mask_visib", s)):
                        if not os.path.isdir(os.path.join(sdir, folder)):
                            continue  # test splits often ship without masks
                        path = os.path.join(sdir, folder, "%06d_%06d.png" % (int(im), idx))
                        try:
                            w, h, ch, rows = read_png(path)
                        except (OSError, ValueError) as e:
                            problems.append("%s: %s" % (path, e))
                            continue
                        masks += 1
                        count, xs, ys = 0, [], []
                        for y, row in enumerate(rows):
                            on = [x for x in range(w) if row[x * ch] != 0]
                            if on:
                                count += len(on)
                                xs += [on[0], on[-1]]
                                ys.append(y)
                        if count != expected:
                            problems.append("%s: %d mask pixels, gt_info says %d" % (path, count, expected))
                        bx, by, bw, bh = info.get("bbox_visib", [0, 0, -1, -1])
                        if folder == "mask_visib" and count > 0 and (
                                min(xs) < bx or max(xs) > bx + bw or ys[0] < by or ys[-1] > by + bh):
                            problems.append("%s: visible pixels outside bbox_visib %s" % (path, info.get("bbox_visib")))
    if scenes == 0:
        problems.append("%s: no train/val/test scenes" % root)
    return problems, "%d scenes, %d images, %d masks, %d objects" % (scenes, images, masks, len(models))


def main(argv):
    if len(argv) < 2 or argv[1] in ("-h", "--help"):
        print(__doc__.strip())
        return 2
    def option(name, default, kind):
        return kind(argv[argv.index(name) + 1]) if name in argv else default
    try:
        max_images = option("--max-images", 1000000, int)
        tolerance = option("--rotation-tolerance", 1e-4, float)
    except (IndexError, ValueError):
        print("bad option value; see --help")
        return 2
    problems, summary = check(argv[1], max_images, tolerance, "--partial" in argv)
    if problems:
        for p in problems:
            print("problem: " + p)
        print("%d problems (%s)" % (len(problems), summary))
        return 1
    print("ok: " + summary)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
