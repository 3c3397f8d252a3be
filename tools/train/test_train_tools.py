#!/usr/bin/python3
"""Unit tests of the training tools' pieces that need no dataset: JPEG augmentation, curriculum ramp, backbone
selection (and its message without torchvision), the missing-package message, the card's training distribution,
the leave-one-patient-out table. Run by
tests/app/train_tools_test.cpp (skipped there when /usr/bin/python3 has no torch), or directly:
  /usr/bin/python3 tools/train/test_train_tools.py
"""
import os
import subprocess
import sys
import unittest

import numpy as np
import torch

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import lopo  # noqa: E402
import train_pose_net as tp  # noqa: E402


def images(n=4, size=32, seed=0):
    rng = np.random.default_rng(seed)
    # Smooth images with some texture, like the exports (pure noise is what JPEG keeps worst).
    y, x = np.mgrid[0:size, 0:size] / size
    base = np.stack([np.sin(6 * x + k) * 0.5 + 0.5 for k in range(3)])
    u8 = np.clip((base[None] * 200 + rng.random((n, 3, size, size)) * 40), 0, 255).astype(np.uint8)
    return torch.from_numpy(u8)


class Augmentation(unittest.TestCase):
    def test_jpeg_changes_pixels_more_at_low_quality_and_not_when_off(self):
        u8 = images()
        g = torch.Generator().manual_seed(1)
        off = tp.jpeg_compress(u8, g, 0.0, 10, 20)
        self.assertTrue(torch.equal(off, u8))
        low = tp.jpeg_compress(u8, torch.Generator().manual_seed(1), 1.0, 5, 6)
        high = tp.jpeg_compress(u8, torch.Generator().manual_seed(1), 1.0, 94, 95)
        self.assertEqual(low.dtype, torch.uint8)
        self.assertEqual(tuple(low.shape), tuple(u8.shape))
        d_low = (low.float() - u8.float()).abs().mean().item()
        d_high = (high.float() - u8.float()).abs().mean().item()
        self.assertGreater(d_high, 0.0)
        self.assertGreater(d_low, 1.5 * d_high)

    def test_strength_zero_only_requantises(self):
        u8 = images()
        x = tp.augment(u8, torch.Generator().manual_seed(2), strength=0.0, jpeg_prob=1.0)
        ref = tp.normalise_images(u8)
        # Strength 0: no gain, offset, noise or JPEG; the minimal blur (sigma 0.05) leaves 8-bit levels unchanged.
        self.assertLess((x - ref).abs().max().item(), 1e-5)
        y = tp.augment(u8, torch.Generator().manual_seed(2), strength=1.0, jpeg_prob=1.0)
        self.assertGreater((y - ref).abs().mean().item(), 0.01)

    def test_curriculum_ramps_to_full_strength(self):
        s = [tp.curriculum_strength(e, 10, 0.4) for e in range(10)]
        self.assertAlmostEqual(s[0], 0.25)
        self.assertEqual(s[3], 1.0)
        self.assertTrue(all(a <= b for a, b in zip(s, s[1:])))
        self.assertEqual(tp.curriculum_strength(0, 10, 0.0), 1.0)


class Backbones(unittest.TestCase):
    def test_small_is_the_default_cnn(self):
        self.assertEqual(tp.make_backbone("small", 96), (None, None))
        net = tp.PoseNet(96, np.zeros(12), np.ones(12), width=8)
        self.assertEqual(tuple(net(torch.zeros(2, 3, 96, 96)).shape), (2, 12))

    def test_without_torchvision_the_message_says_so(self):
        code = ("import sys; sys.modules['torchvision'] = None; sys.path.insert(0, %r); import train_pose_net as tp; "
                "tp.make_backbone('resnet18', 96)" % HERE)
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("needs torchvision", r.stderr)

    def test_missing_weights_file_is_refused(self):
        try:
            import torchvision  # noqa: F401
        except ImportError:
            self.skipTest("torchvision not installed")
        code = ("import sys; sys.path.insert(0, %r); import train_pose_net as tp; "
                "tp.make_backbone('resnet18', 96, '/nonexistent/r18.pth')" % HERE)
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("no such file", r.stderr)

    def test_resnet18_from_a_local_state_dict(self):
        try:
            import torchvision
        except ImportError:
            self.skipTest("torchvision not installed")
        import tempfile
        src = torchvision.models.resnet18(weights=None)
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "r18.pth")
            torch.save(src.state_dict(), path)
            net, feat = tp.make_backbone("resnet18", 64, path)
        self.assertEqual(feat, 512)
        self.assertTrue(torch.equal(net.conv1.weight, src.conv1.weight))  # the file's weights, not new ones
        model = tp.PoseNet(64, np.zeros(12), np.ones(12), backbone=net, feat=feat).eval()
        self.assertEqual(tuple(model(torch.zeros(1, 3, 64, 64)).shape), (1, 12))


class Dependencies(unittest.TestCase):
    def test_a_missing_module_is_named_with_the_install_command(self):
        code = ("import sys; sys.modules['onnx'] = None; sys.path.insert(0, %r); import train_pose_net" % HERE)
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        self.assertEqual(r.returncode, tp.EXIT_MISSING_DEPS)
        self.assertIn("needs onnx", r.stderr)
        self.assertIn("make train-deps", r.stderr)
        self.assertIn("apt-get install python3-onnx", r.stderr)

    def test_check_deps_passes_here(self):
        r = subprocess.run([sys.executable, os.path.join(HERE, "train_pose_net.py"), "--check-deps"],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)


class TrainingDistribution(unittest.TestCase):
    def test_ranges_rotation_spread_and_image_means(self):
        angles = np.radians([0.0, 10.0, -20.0])
        labels = []
        for a in angles:
            c, s = np.cos(a), np.sin(a)
            labels.append([c, -s, 0, s, c, 0, 0, 0, 1, a * 10, 0, 150 + a])
        labels = np.array(labels)
        u8 = torch.stack([torch.full((3, 8, 8), v, dtype=torch.uint8) for v in (100, 110, 120)])
        d = tp.training_distribution(labels, u8)
        self.assertEqual(d["outputs"]["count"], 3)
        self.assertAlmostEqual(d["outputs"]["max"][9], np.radians(10) * 10)
        self.assertAlmostEqual(d["outputs"]["min"][9], np.radians(-20) * 10)
        # Mean rotation about z at about -3.3 deg: the farthest label (-20 deg) is ~16.7 deg from it.
        self.assertAlmostEqual(d["rotation"]["max_angle_deg"], 20 - 10 / 3, delta=0.05)
        self.assertEqual(d["image"]["channel_mean"], [110.0, 110.0, 110.0])
        self.assertAlmostEqual(d["image"]["channel_mean_std"][0], np.std([100, 110, 120]))


class LopoTable(unittest.TestCase):
    def test_mean_and_std_over_folds(self):
        rows = [{"export": "a", "frames": 10, "translation_mm": 1.0, "rotation_deg": 2.0, "vertex_mm": 3.0,
                 "mean_pose_vertex_mm": 30.0},
                {"export": "b", "frames": 20, "translation_mm": 3.0, "rotation_deg": 4.0, "vertex_mm": 5.0,
                 "mean_pose_vertex_mm": 40.0}]
        t = lopo.table(rows).splitlines()
        self.assertEqual(len(t), 6)  # header, rule, 2 folds, mean, std
        self.assertIn("| a | 10 | 1.00 | 2.00 | 3.00 | 30.00 |", t)
        self.assertIn("| **mean** | 15.0 | 2.00 | 3.00 | 4.00 | 35.00 |", t)
        self.assertIn("| **std** | 5.0 | 1.00 | 1.00 | 1.00 | 5.00 |", t)


if __name__ == "__main__":
    unittest.main()
