#!/usr/bin/python3
"""Trains the image -> pose network on regression-format exports (`twinlabel export --format regression`) and
exports it as ONNX with its model card and reference outputs for the C++ equality test.

Run with Debian's /usr/bin/python3 (python3-torch, python3-onnx, python3-pil); see README.md for the commands.
Label: cam_from_prototype, 12 values (R row-major, t mm), in the OpenCV camera of K_default.
"""
import argparse
import json
import math
import os
import shutil
import sys
import time

# Module -> the Debian package that provides it for /usr/bin/python3 (`make train-deps` installs them all).
REQUIRED = (("numpy", "python3-numpy"), ("torch", "python3-torch"), ("onnx", "python3-onnx"), ("PIL", "python3-pil"))
EXIT_MISSING_DEPS = 3


def missing_dependencies():
    """The (module, Debian package) pairs of REQUIRED that this interpreter cannot import."""
    missing = []
    for module, package in REQUIRED:
        try:
            __import__(module)
        except ImportError:
            missing.append((module, package))
    return missing


def require_dependencies():
    """Stops with the list of missing modules and the command that installs them."""
    missing = missing_dependencies()
    if missing:
        names = ", ".join(m for m, _ in missing)
        packages = " ".join(p for _, p in missing)
        print(f"the trainer needs {names}, which {sys.executable} cannot import. Install them with `make train-deps` "
              f"(or: apt-get install {packages}); Debian's packages serve /usr/bin/python3 only, so run the trainer "
              f"with /usr/bin/python3", file=sys.stderr)
        sys.exit(EXIT_MISSING_DEPS)


require_dependencies()  # before the imports below, also when lopo.py imports this module
if __name__ == "__main__" and "--check-deps" in sys.argv[1:]:
    print("trainer dependencies present", file=sys.stderr)
    sys.exit(0)

import numpy as np  # noqa: E402
import torch  # noqa: E402
import torch.nn as nn  # noqa: E402
import torch.nn.functional as F  # noqa: E402
from PIL import Image  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ply_vertices import read_ply_vertices  # noqa: E402
from pose_errors import orthonormalise, pose_errors  # noqa: E402

FORMAT = "twinlabel-pose-network-1"
MEAN = [0.5, 0.5, 0.5]   # after scaling to [0, 1], RGB
STD = [0.25, 0.25, 0.25]


def load_export(folder, n_vertices, rng, stride=1):
    m = json.load(open(os.path.join(folder, "manifest.json")))
    if m.get("format") != "twinlabel-regression-1":
        sys.exit(f"{folder}: not a regression-format export")
    images, labels = [], []
    m["frames"] = m["frames"][::stride]
    for fr in m["frames"]:
        img = np.asarray(Image.open(os.path.join(folder, fr["image"])).convert("RGB"), dtype=np.uint8)
        images.append(img.transpose(2, 0, 1))
        p = fr["cam_from_prototype"]
        labels.append(list(p["R"]) + list(p["t"]))
    if not m["frames"]:
        sys.exit(f"{folder}: the export holds no frames (see its manifest's \"excluded\")")
    verts = read_ply_vertices(os.path.join(folder, m["prototype_mesh"]))
    pick = rng.choice(len(verts), size=min(n_vertices, len(verts)), replace=False)
    ref = m.get("error_reference", {})
    if "centroid_in_prototype" in ref:
        centroid = np.array(ref["centroid_in_prototype"], dtype=np.float64)
    else:  # an export of an older twinlabel: the vertex mean stands in for the twin's centroid
        print(f"{folder}: manifest has no error_reference; translation errors are taken at the vertex mean",
              file=sys.stderr)
        centroid = verts.mean(0)
    return {"name": os.path.basename(os.path.normpath(folder)), "size": m["size"], "K_default": m["K_default"],
            "images": np.stack(images), "labels": np.array(labels, dtype=np.float64), "vertices": verts[pick],
            "all_vertices": verts, "centroid": centroid,
            "patients": sorted({fr["patient_id"] for fr in m["frames"]}), "manifest": m}


class PoseNet(nn.Module):
    """Small CNN backbone; a regressor of 3 fully connected layers (LeakyReLU, dropout) refined by iterative error
    feedback from the mean pose; outputs 12 pose values (R row-major, t mm) de-normalised inside the graph."""

    def __init__(self, size, mu, sigma, iterations=3, width=32, backbone=None, feat=None):
        super().__init__()
        if backbone is None:
            chans = [3, width // 2, width, 2 * width, 3 * width, 4 * width]
            layers = []
            for i in range(5):
                layers += [nn.Conv2d(chans[i], chans[i + 1], 5 if i == 0 else 3, stride=2,
                                     padding=2 if i == 0 else 1, bias=False), nn.BatchNorm2d(chans[i + 1]),
                           nn.LeakyReLU(0.1)]
            backbone = nn.Sequential(*layers)
            side = size
            for _ in range(5):
                side = (side + 1) // 2
            feat = chans[-1] * side * side
        self.backbone = backbone
        self.iterations = iterations
        hidden = 256
        self.fc1_feat = nn.Linear(feat, hidden)
        self.fc1_pose = nn.Linear(12, hidden, bias=False)  # the current estimate, fed back (no Concat in the graph)
        self.fc2 = nn.Linear(hidden, hidden)
        self.fc3 = nn.Linear(hidden, 12)
        self.drop = nn.Dropout(0.2)
        nn.init.zeros_(self.fc3.weight)
        nn.init.zeros_(self.fc3.bias)
        self.register_buffer("mu", torch.tensor(mu, dtype=torch.float32).view(1, 12))
        self.register_buffer("sigma", torch.tensor(sigma, dtype=torch.float32).view(1, 12))

    def forward_normalised(self, x):
        f = self.fc1_feat(torch.flatten(self.backbone(x), 1))
        # The start is the normalised mean pose, zero: the first step skips fc1_pose(0) = 0 and start + delta, so
        # the graph has no MatMul of two constants (OpenCV 4.6 refuses those).
        p = None
        for _ in range(self.iterations):
            h = self.drop(F.leaky_relu(f if p is None else f + self.fc1_pose(p), 0.1))
            h = self.drop(F.leaky_relu(self.fc2(h), 0.1))
            p = self.fc3(h) if p is None else p + self.fc3(h)
        return p

    def forward(self, x):
        return self.forward_normalised(x) * self.sigma + self.mu


IMAGENET_MEAN = [0.485, 0.456, 0.406]  # the torchvision backbones' own normalisation (RGB)
IMAGENET_STD = [0.229, 0.224, 0.225]


def normalise_images(u8, mean=None, std=None):
    x = u8.float() / 255.0
    mean = torch.tensor(MEAN if mean is None else mean).view(1, 3, 1, 1)
    std = torch.tensor(STD if std is None else std).view(1, 3, 1, 1)
    return (x - mean) / std


def jpeg_compress(u8, gen, prob, quality_lo, quality_hi):
    """Re-encodes each image (B, 3, H, W uint8 RGB) as JPEG at a random quality with probability `prob` (PIL,
    in memory), as a video codec or a JPEG export would degrade it."""
    import io
    out = u8.clone()
    for i in range(u8.shape[0]):
        if float(torch.rand(1, generator=gen)) >= prob:
            continue
        q = int(quality_lo + float(torch.rand(1, generator=gen)) * (quality_hi - quality_lo))
        buf = io.BytesIO()
        Image.fromarray(u8[i].permute(1, 2, 0).numpy()).save(buf, format="JPEG", quality=max(1, min(q, 95)))
        buf.seek(0)
        out[i] = torch.from_numpy(np.asarray(Image.open(buf).convert("RGB"), dtype=np.uint8).transpose(2, 0, 1).copy())
    return out


def augment(u8, gen, strength=1.0, jpeg_prob=0.0, jpeg_quality=(30, 90), mean=None, std=None):
    """Photometric augmentations only (the label fixes the geometry): JPEG compression, gain/offset, blur, sensor
    noise. strength (0..1) scales every amplitude (the curriculum ramps it); 1 is the full augmentation."""
    if jpeg_prob > 0 and strength > 0:
        # Weaker strength: fewer images compressed, and at higher quality.
        lo = jpeg_quality[1] - strength * (jpeg_quality[1] - jpeg_quality[0])
        u8 = jpeg_compress(u8, gen, jpeg_prob * strength, lo, jpeg_quality[1])
    x = u8.float() / 255.0
    b = x.shape[0]
    gain = 1.0 + strength * 0.15 * (torch.rand(b, 1, 1, 1, generator=gen) * 2 - 1)
    offset = strength * 0.05 * (torch.rand(b, 3, 1, 1, generator=gen) * 2 - 1)
    x = x * gain + offset
    sigma = max(0.05, float(torch.rand(1, generator=gen)) * 1.2 * strength)  # one blur per batch (cheap on a CPU)
    k = torch.arange(-2, 3, dtype=torch.float32)
    kx = torch.exp(-(k ** 2) / (2 * sigma ** 2))
    kx = (kx / kx.sum()).view(1, 1, 1, 5).repeat(3, 1, 1, 1)
    x = F.conv2d(F.pad(x, (2, 2, 0, 0), mode="replicate"), kx, groups=3)
    x = F.conv2d(F.pad(x, (0, 0, 2, 2), mode="replicate"), kx.transpose(2, 3), groups=3)
    x = x + torch.randn(x.shape, generator=gen) * (torch.rand(b, 1, 1, 1, generator=gen) * 0.03 * strength)
    x = (x * 255).round().clamp(0, 255) / 255.0  # back to 8-bit levels, as at inference
    mean = torch.tensor(MEAN if mean is None else mean).view(1, 3, 1, 1)
    std = torch.tensor(STD if std is None else std).view(1, 3, 1, 1)
    return (x - mean) / std


def curriculum_strength(epoch, epochs, ramp):
    """Augmentation strength of an epoch (0-based): a linear ramp from 0 to 1 over the first `ramp` fraction of
    the epochs, then 1; ramp 0 = no curriculum (always 1)."""
    if ramp <= 0:
        return 1.0
    ramp_epochs = max(1.0, ramp * epochs)
    return min(1.0, (epoch + 1) / ramp_epochs)


def make_backbone(name, size, weights=None):
    """The feature extractor and its output size: 'small' (our CNN, below) or a torchvision 'resnet18' / 'vit_b_16'
    built without weights and filled from a local state dict (`weights`); nothing is downloaded."""
    if name == "small":
        return None, None
    try:
        import torchvision
    except ImportError:
        sys.exit(f"--backbone {name} needs torchvision (Debian: apt install python3-torchvision), which is not "
                 f"installed for {sys.executable}; the default --backbone small needs only torch")
    if name == "resnet18":
        net = torchvision.models.resnet18(weights=None)
        feat = net.fc.in_features
        net.fc = nn.Identity()
    elif name == "vit_b_16":
        if size % 16:
            sys.exit(f"--backbone vit_b_16 needs an input size divisible by 16 (export --size), got {size}")
        net = torchvision.models.vit_b_16(weights=None, image_size=size)
        feat = net.heads.head.in_features
        net.heads = nn.Identity()
    else:
        sys.exit(f"unknown --backbone {name} (small, resnet18, vit_b_16)")
    if weights:
        if not os.path.isfile(weights):
            sys.exit(f"--weights {weights}: no such file (weights are only read from local files)")
        state = torch.load(weights, map_location="cpu")
        if isinstance(state, dict) and "state_dict" in state:
            state = state["state_dict"]
        state = {k: v for k, v in state.items() if not (k.startswith("fc.") or k.startswith("heads."))}
        pos = state.get("encoder.pos_embedding")
        if pos is not None and pos.shape != net.encoder.pos_embedding.shape:
            # A ViT trained at another resolution: interpolate its patch position embeddings to this grid.
            cls, grid = pos[:, :1], pos[:, 1:]
            old = int(round(math.sqrt(grid.shape[1])))
            new = size // 16
            grid = grid.reshape(1, old, old, -1).permute(0, 3, 1, 2)
            grid = F.interpolate(grid, size=(new, new), mode="bicubic", align_corners=False)
            state["encoder.pos_embedding"] = torch.cat([cls, grid.permute(0, 2, 3, 1).reshape(1, new * new, -1)], 1)
        missing, unexpected = net.load_state_dict(state, strict=False)
        print(f"backbone {name}: weights from {weights} ({len(missing)} missing, {len(unexpected)} unexpected keys)",
              file=sys.stderr)
    else:
        print(f"backbone {name}: random initialisation (no --weights given; nothing is downloaded)", file=sys.stderr)
    return net, feat


def vertex_error(pred, label, verts):
    """Mean distance (mm) between prototype vertices under the predicted and the true pose. pred/label: (B, 12)."""
    Rp, tp = pred[:, :9].view(-1, 3, 3), pred[:, 9:]
    Rl, tl = label[:, :9].view(-1, 3, 3), label[:, 9:]
    vp = torch.einsum("bij,bvj->bvi", Rp, verts) + tp[:, None]
    vl = torch.einsum("bij,bvj->bvi", Rl, verts) + tl[:, None]
    return (vp - vl).norm(dim=2).mean(1)


def training_distribution(labels, images_u8):
    """What `register learned` compares a prediction with (tracking/pose_network_range.h): per output value (R
    row-major then t mm) the training labels' min, max, mean and std; the labels' mean rotation and the largest
    geodesic angle of a label from it; per colour channel (RGB, 0-255) the mean and std over the training images
    of each image's mean."""
    per_image = torch.cat([images_u8[i:i + 256].double().mean(dim=(2, 3))  # (N, 3), in chunks: bounded memory
                           for i in range(0, len(images_u8), 256)]).numpy()
    mean_R = mean_pose(labels)[:9]
    spread = pose_errors(labels, np.tile(np.concatenate([mean_R, np.zeros(3)]), (len(labels), 1)),
                         np.zeros((1, 3)), np.zeros(3))["rotation_deg"]
    return {"outputs": {"layout": "r9t3", "count": int(len(labels)),
                        "min": [float(v) for v in labels.min(0)], "max": [float(v) for v in labels.max(0)],
                        "mean": [float(v) for v in labels.mean(0)], "std": [float(v) for v in labels.std(0)]},
            "rotation": {"mean_R": [float(v) for v in mean_R], "max_angle_deg": float(spread.max())},
            "image": {"colour_order": "rgb", "channel_mean": [float(v) for v in per_image.mean(0)],
                      "channel_mean_std": [float(v) for v in per_image.std(0)]}}


def mean_pose(labels):
    return orthonormalise(labels.mean(0, keepdims=True))[0]


def fold_identities(path):
    """OpenCV 4.6 refuses Identity nodes fed by constants: rewire their consumers to the Identity's input."""
    import onnx
    model = onnx.load(path)
    g = model.graph
    rename = {}
    keep = []
    for n in g.node:
        if n.op_type == "Identity":
            rename[n.output[0]] = n.input[0]
        else:
            keep.append(n)
    graph_outputs = {o.name for o in g.output}
    for n in keep:
        for i, name in enumerate(n.input):
            while name in rename:
                name = rename[name]
            n.input[i] = name
    for o in list(rename):
        if o in graph_outputs:  # an Identity producing a graph output stays
            keep.append(next(n for n in g.node if n.op_type == "Identity" and n.output[0] == o))
    del g.node[:]
    g.node.extend(keep)
    onnx.checker.check_model(model)
    onnx.save(model, path)
    return len(rename)


def make_parser():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--exports", nargs="+", required=True, help="regression-format export folders (one per patient)")
    ap.add_argument("--val", nargs="*", default=[], help="names of export folders held out for validation")
    ap.add_argument("--out", required=True, help="output folder for pose_net.onnx, pose_net.card.json, reference/")
    ap.add_argument("--epochs", type=int, default=30)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--lr", type=float, default=2e-3)
    ap.add_argument("--weight-decay", type=float, default=1e-4)
    ap.add_argument("--lam", type=float, default=0.5, help="loss = lam * L_pose + (1 - lam) * L_mesh")
    ap.add_argument("--mesh-scale", type=float, default=10.0, help="mm per unit of the mesh loss")
    ap.add_argument("--width", type=int, default=32)
    ap.add_argument("--vertices", type=int, default=256)
    ap.add_argument("--stride", type=int, default=1, help="use every N-th frame of each export")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--version", default="0.1.0")
    ap.add_argument("--init", help="start from this checkpoint (pose_net.pt of an earlier run); --epochs 0 only "
                                   "re-evaluates and re-exports it")
    ap.add_argument("--jpeg-prob", type=float, default=0.0,
                    help="JPEG-compression augmentation: fraction of training images re-encoded per batch (0 = off)")
    ap.add_argument("--jpeg-quality", type=int, nargs=2, default=[30, 90], metavar=("LO", "HI"),
                    help="JPEG quality range of that augmentation")
    ap.add_argument("--curriculum", type=float, default=0.0, metavar="FRACTION",
                    help="ramp the augmentation strength from 0 to full over this fraction of the epochs (0 = off)")
    ap.add_argument("--backbone", default="small", choices=["small", "resnet18", "vit_b_16"],
                    help="feature extractor; resnet18 / vit_b_16 need torchvision and take --weights")
    ap.add_argument("--weights", help="local state dict of the backbone (torchvision layout); never downloaded")
    ap.add_argument("--no-export", action="store_true",
                    help="train and evaluate only (no ONNX, card or reference files): what lopo.py uses per fold")
    ap.add_argument("--quiet", action="store_true", help="no per-epoch lines")
    ap.add_argument("--check-deps", action="store_true",
                    help="only check that torch, onnx, PIL and numpy import (exit 0) or say what is missing (exit 3)")
    return ap


def main():
    card = run(make_parser().parse_args())
    if card is None:
        sys.exit(1)


def run(a):
    """Trains, evaluates the --val exports and (unless --no-export) writes ONNX, card and references into --out.
    Returns the card (with training.evaluation: one entry per held-out export)."""
    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    rng = np.random.default_rng(a.seed)
    t0 = time.time()

    sets = [load_export(f, a.vertices, rng, a.stride) for f in a.exports]
    size, K = sets[0]["size"], sets[0]["K_default"]
    for s in sets:
        if s["size"] != size or not np.allclose(s["K_default"], K):
            sys.exit(f"{s['name']}: size/K_default differ from {sets[0]['name']}; export all with the same settings")
    train = [s for s in sets if s["name"] not in a.val]
    val = [s for s in sets if s["name"] in a.val]
    if not train:
        sys.exit("no training exports left after --val")

    def stack(group):
        imgs = torch.from_numpy(np.concatenate([s["images"] for s in group]))
        labels = np.concatenate([s["labels"] for s in group])
        verts = np.stack([s["vertices"] for s in group])
        mesh_idx = np.concatenate([np.full(len(s["labels"]), i) for i, s in enumerate(group)])
        return imgs, labels, verts, mesh_idx

    tr_img, tr_lab, tr_verts, tr_mesh = stack(train)
    mu = tr_lab.mean(0)
    sigma = np.maximum(tr_lab.std(0), 1e-3)
    mpose = mean_pose(tr_lab)
    print(f"train: {len(tr_lab)} frames from {len(train)} exports; val: {sum(len(s['labels']) for s in val)} frames; "
          f"size {size}; loaded in {time.time() - t0:.0f} s", file=sys.stderr)

    net_mean, net_std = (MEAN, STD) if a.backbone == "small" else (IMAGENET_MEAN, IMAGENET_STD)
    backbone, feat = make_backbone(a.backbone, size, a.weights)
    model = PoseNet(size, mu, sigma, width=a.width, backbone=backbone, feat=feat)
    if a.init:
        model.load_state_dict(torch.load(a.init))  # mu/sigma come with it
        mu, sigma = model.mu.numpy()[0].astype(np.float64), model.sigma.numpy()[0].astype(np.float64)
    opt = torch.optim.AdamW(model.parameters(), lr=a.lr, weight_decay=a.weight_decay)
    steps = max(1, a.epochs * math.ceil(len(tr_lab) / a.batch))
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=a.lr, total_steps=steps, pct_start=0.15)
    gen = torch.Generator().manual_seed(a.seed)
    lab_n = torch.tensor((tr_lab - mu) / sigma, dtype=torch.float32)
    lab_t = torch.tensor(tr_lab, dtype=torch.float32)
    verts_t = torch.tensor(tr_verts, dtype=torch.float32)
    mesh_t = torch.tensor(tr_mesh)

    def predict(imgs):
        model.eval()
        with torch.no_grad():
            return torch.cat([model(normalise_images(imgs[i:i + 256], net_mean, net_std))
                              for i in range(0, len(imgs), 256)]).numpy()

    history = []
    for epoch in range(a.epochs):
        model.train()
        perm = torch.randperm(len(lab_n), generator=gen)
        total, count = 0.0, 0
        strength = curriculum_strength(epoch, a.epochs, a.curriculum)
        for i in range(0, len(perm), a.batch):
            idx = perm[i:i + a.batch]
            x = augment(tr_img[idx], gen, strength, a.jpeg_prob, tuple(a.jpeg_quality), net_mean, net_std)
            pn = model.forward_normalised(x)
            l_pose = (pn - lab_n[idx]).abs().mean()
            pred = pn * model.sigma + model.mu
            l_mesh = vertex_error(pred, lab_t[idx], verts_t[mesh_t[idx]]).mean() / a.mesh_scale
            loss = a.lam * l_pose + (1 - a.lam) * l_mesh
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            total += loss.item() * len(idx)
            count += len(idx)
        history.append(total / count)
        if a.quiet:
            continue
        line = f"epoch {epoch + 1}/{a.epochs} loss {total / count:.4f}"
        if a.curriculum > 0:
            line += f" (augmentation {strength:.2f})"
        for s in val:
            v = pose_errors(predict(torch.from_numpy(s["images"])), s["labels"], s["all_vertices"],
                            s["centroid"])["vertex_mm"]
            line += f" | {s['name']} vertex {v.mean():.2f} mm"
        print(line + f" ({time.time() - t0:.0f} s)", file=sys.stderr)
    os.makedirs(a.out, exist_ok=True)
    torch.save(model.state_dict(), os.path.join(a.out, "pose_net.pt"))

    # Evaluation per held-out patient against the mean-pose baseline.
    evaluation = []
    for s in val:
        pred = predict(torch.from_numpy(s["images"]))
        e = pose_errors(pred, s["labels"], s["all_vertices"], s["centroid"])
        tr, rot, vert = e["translation_mm"], e["rotation_deg"], e["vertex_mm"]
        base = pose_errors(np.tile(mpose, (len(pred), 1)), s["labels"], s["all_vertices"], s["centroid"])
        evaluation.append({"export": s["name"], "patients": s["patients"], "frames": len(pred),
                           "translation_mm": float(tr.mean()), "rotation_deg": float(rot.mean()),
                           "vertex_mm": float(vert.mean()), "vertex_mm_std": float(vert.std()),
                           "translation_at_file_origin_mm": float(e["origin_translation_mm"].mean()),
                           "mean_pose_vertex_mm": float(base["vertex_mm"].mean()),
                           "mean_pose_translation_mm": float(base["translation_mm"].mean()),
                           "mean_pose_rotation_deg": float(base["rotation_deg"].mean())})
        print(f"{s['name']}: {len(pred)} frames, translation {tr.mean():.2f} mm, rotation {rot.mean():.2f} deg, "
              f"vertex {vert.mean():.2f} +- {vert.std():.2f} mm (mean pose: {base['vertex_mm'].mean():.2f} mm)",
              file=sys.stderr)

    training = {"exports": [s["name"] for s in train], "held_out": [s["name"] for s in val],
                "frames": int(len(tr_lab)), "stride": a.stride, "epochs": a.epochs, "batch": a.batch, "lr": a.lr,
                "weight_decay": a.weight_decay, "lambda": a.lam, "seed": a.seed, "width": a.width,
                "backbone": a.backbone, "backbone_weights": os.path.basename(a.weights) if a.weights else None,
                "augmentations": "gain/offset, gaussian blur sigma 0-1.2 px (per batch), noise sigma 0-0.03" +
                                 (f", JPEG p={a.jpeg_prob} q={a.jpeg_quality[0]}-{a.jpeg_quality[1]}"
                                  if a.jpeg_prob > 0 else "") +
                                 (f", curriculum ramp over {a.curriculum:.0%} of the epochs" if a.curriculum > 0
                                  else ""),
                "final_loss": history[-1] if history else None, "seconds": round(time.time() - t0),
                "evaluation": evaluation, "torch": torch.__version__}
    if a.no_export:
        return {"format": FORMAT, "version": a.version, "training": training}

    onnx_path = os.path.join(a.out, "pose_net.onnx")
    model.eval()
    torch.onnx.export(model, torch.zeros(1, 3, size, size), onnx_path, input_names=["image"], output_names=["pose"],
                      opset_version=11, do_constant_folding=True)
    folded = fold_identities(onnx_path)
    print(f"exported {onnx_path} ({os.path.getsize(onnx_path) / 1e6:.2f} MB, {folded} Identity nodes folded)",
          file=sys.stderr)

    # Reference outputs of PyTorch for a few exported images (held-out when there are some), for the C++ test.
    ref_dir = os.path.join(a.out, "reference")
    shutil.rmtree(ref_dir, ignore_errors=True)
    os.makedirs(ref_dir)
    src = val[0] if val else train[0]
    refs = []
    for j, k in enumerate(np.linspace(0, len(src["labels"]) - 1, 4).astype(int)):
        fr = src["manifest"]["frames"][k]
        name = f"ref_{j}.png"
        shutil.copyfile(os.path.join(a.exports[[s["name"] for s in sets].index(src["name"])], fr["image"]),
                        os.path.join(ref_dir, name))
        u8 = torch.from_numpy(src["images"][k:k + 1])
        x = normalise_images(u8, net_mean, net_std)
        with torch.no_grad():
            out = model(x)[0].numpy()
        flat = x.flatten().numpy()
        probe = [0, 1, 777, size * size + 5, 2 * size * size + size * (size // 2) + size // 2, flat.size - 1]
        refs.append({"image": name, "export": src["name"], "frame": fr["frame"], "output": [float(v) for v in out],
                     "label": [float(v) for v in src["labels"][k]],
                     "input_sum": float(x.double().sum()), "input_probe_index": probe,
                     "input_probe_value": [float(flat[i]) for i in probe]})
    json.dump({"model": "pose_net.onnx", "tolerance": 1e-4, "references": refs},
              open(os.path.join(ref_dir, "reference.json"), "w"), indent=1)

    card = {
        "format": FORMAT, "version": a.version, "model": "pose_net.onnx",
        "input": {"size": size, "layout": "NCHW", "colour_order": "rgb", "scale": 1.0 / 255.0, "mean": net_mean,
                  "std": net_std},
        "K_default": K,
        "output": {"layout": "r9t3", "count": 12,
                   "meaning": "cam_from_prototype: R row-major (not orthonormal; SVD after) then t in mm"},
        "pose_frame": "prototype",
        "iterative_refinement_in_graph": True,
        "mean_pose": {"R": [float(v) for v in mpose[:9]], "t": [float(v) for v in mpose[9:]]},
        "training_distribution": training_distribution(tr_lab, tr_img),
        "training": training,
    }
    json.dump(card, open(os.path.join(a.out, "pose_net.card.json"), "w"), indent=1)
    print(f"done in {time.time() - t0:.0f} s", file=sys.stderr)
    return card


if __name__ == "__main__":
    main()
