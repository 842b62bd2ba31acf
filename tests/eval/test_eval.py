#!/usr/bin/python3
"""The evaluation tool's measures on clips with a known answer."""
import importlib.machinery
import importlib.util
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

import cv2
import numpy as np

TOOL = os.path.join(os.path.dirname(__file__), "..", "..", "tools", "stableflow-eval")
loader = importlib.machinery.SourceFileLoader("sfeval", TOOL)
spec = importlib.util.spec_from_loader("sfeval", loader)
sfeval = importlib.util.module_from_spec(spec)
loader.exec_module(sfeval)


def texture(w, h, seed=1):
    rng = np.random.default_rng(seed)
    fine = cv2.GaussianBlur(rng.random((h, w)).astype(np.float32), (0, 0), 1.5)
    coarse = cv2.GaussianBlur(rng.random((h, w)).astype(np.float32), (0, 0), 6)
    img = cv2.normalize(fine + coarse, None, 30, 230, cv2.NORM_MINMAX)
    return img.astype(np.uint8)


def shifted(scene, dx, dy, w=320, h=240, angle=0.0, border=None):
    """A w x h view of scene, content moved by (dx, dy) and angle degrees."""
    c = ((scene.shape[1] - 1) / 2, (scene.shape[0] - 1) / 2)
    m = cv2.getRotationMatrix2D(c, -angle, 1.0)
    m[0, 2] += dx - (scene.shape[1] - w) / 2
    m[1, 2] += dy - (scene.shape[0] - h) / 2
    mode = cv2.BORDER_REFLECT if border is None else cv2.BORDER_CONSTANT
    return cv2.warpAffine(scene, m, (w, h), borderMode=mode, borderValue=0)


def write_clip(path, frames, fps=30):
    out = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"FFV1"), fps,
                          (frames[0].shape[1], frames[0].shape[0]))
    for f in frames:
        out.write(cv2.cvtColor(f, cv2.COLOR_GRAY2BGR))
    out.release()


class Measures(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.scene = texture(480, 400)
        cls.tmp = tempfile.mkdtemp()

    def test_known_shift_is_measured(self):
        a = shifted(self.scene, 0, 0)
        b = shifted(self.scene, 6.0, -3.5)
        reg = sfeval.Registrar((320, 240))
        dx, dy, da, s = sfeval.motion_params(reg.register("a", a, "b", b))
        self.assertAlmostEqual(dx, 6.0, delta=0.1)
        self.assertAlmostEqual(dy, -3.5, delta=0.1)
        self.assertAlmostEqual(da, 0.0, delta=0.02)
        c = shifted(self.scene, 0, 0, angle=1.5)
        _, _, da, _ = sfeval.motion_params(reg.register("a", a, "c", c))
        self.assertAlmostEqual(da, 1.5, delta=0.02)

    def test_static_clip_is_perfectly_steady(self):
        frame = shifted(self.scene, 0, 0)
        frames = [frame] * 20
        whole, valid, fraction = sfeval.itf(frames)
        self.assertEqual(whole, 99.0)  # identical frames
        self.assertAlmostEqual(fraction, 1.0)
        motions = sfeval.frame_motions(frames, sfeval.Registrar((320, 240)), "s")
        self.assertLess(np.abs(motions).max(), 0.05)

    def test_black_borders_are_excluded_from_valid_itf(self):
        # Jittering frames with black borders: whole-frame PSNR is inflated
        # by the identical black areas; the valid region is not.
        frames = [shifted(self.scene, 10 * (i % 2), 0, border=True) for i in range(10)]
        for f in frames:
            f[:, :24] = 0
            f[:, -24:] = 0
        whole, valid, fraction = sfeval.itf(frames)
        self.assertLess(fraction, 0.86)
        self.assertGreater(fraction, 0.7)
        self.assertGreater(whole, valid + 0.5)
        border = sfeval.border_mask(frames[0])
        self.assertTrue(border[:, :24].all())
        self.assertFalse(border[100:140, 150:170].any())

    def test_stability_prefers_the_smooth_path(self):
        t = np.arange(300)
        still = np.zeros((300, 3))
        shaky = still.copy()
        shaky[:, 0] = 3 * np.sin(2 * np.pi * 7 * t / 30)  # motion, per frame
        pan = still.copy()
        pan[:, 0] = np.where((t > 50) & (t < 250), 2.0, 0.0)
        shaky_pan = pan.copy()
        shaky_pan[:, 0] += shaky[:, 0]
        self.assertEqual(sfeval.stability(still)[0], 1.0)
        self.assertLess(sfeval.stability(shaky)[0], 0.1)
        self.assertGreater(sfeval.stability(pan)[0], 0.9)
        self.assertLess(sfeval.stability(shaky_pan)[0], sfeval.stability(pan)[0])

    def test_own_jitter_without_truth(self):
        t = np.arange(90, dtype=float)
        still = np.zeros((90, 3))
        self.assertEqual(sfeval.own_jitter(still, 30)[0], 0.0)
        # A steady pan is intended motion, not jitter.
        pan = np.stack([t, np.zeros(90), np.zeros(90)], 1)
        self.assertLess(sfeval.own_jitter(pan, 30)[0], 1e-9)
        shaky = still.copy()
        shaky[:, 0] = 2 * np.sin(2 * np.pi * 8 * t / 30)
        self.assertAlmostEqual(sfeval.own_jitter(shaky, 30)[0], 2 / math.sqrt(2), delta=0.2)

    def test_picture_jitter_is_the_rms_motion_of_the_pixels(self):
        # The oracle: every pixel of a 320x240 frame moved by a shift and a
        # turn about the centre, the RMS of the displacements taken directly.
        w, h = 320, 240
        ys, xs = np.mgrid[0:h, 0:w].astype(float)
        px, py = xs - (w - 1) / 2, ys - (h - 1) / 2
        for dx, dy, deg in ((3.0, 0.0, 0.0), (0.0, 0.0, 1.5), (2.0, 1.0, 0.7)):
            a = math.radians(deg)
            mx = dx + px * (math.cos(a) - 1) - py * math.sin(a)
            my = dy + px * math.sin(a) + py * (math.cos(a) - 1)
            rms = math.sqrt(np.mean(mx ** 2 + my ** 2))
            # A small turn: its chord and arc differ by a part in 10^4.
            self.assertAlmostEqual(
                sfeval.picture_jitter(math.hypot(dx, dy), deg, w, h), rms,
                delta=1e-3 * rms + 1e-9)

    def test_filled_share_is_the_area_no_input_pixel_reaches(self):
        # The oracle: a mask of ones warped with the output frame, the share
        # of the output it leaves at zero farther than the measure's
        # tolerance (1 px) from any pixel it reaches, by a distance
        # transform; the measure sees only the two frames' registration.
        w, h = 320, 240
        a = shifted(self.scene, 0, 0)
        c = ((w - 1) / 2, (h - 1) / 2)
        for dx, dy, deg, zoom in ((24.0, 0.0, 0.0, 1.0), (10.0, -8.0, 3.0, 1.0),
                                  (6.0, 4.0, 1.0, 1.15)):
            m = cv2.getRotationMatrix2D(c, deg, zoom)
            m[:, 2] += (dx, dy)
            b = cv2.warpAffine(a, m, (w, h), borderMode=cv2.BORDER_CONSTANT)
            ones = np.ones((h, w), np.uint8)
            reached = cv2.warpAffine(ones, m, (w, h), flags=cv2.INTER_NEAREST,
                                     borderMode=cv2.BORDER_CONSTANT)
            distance = cv2.distanceTransform((reached == 0).astype(np.uint8),
                                             cv2.DIST_L2, 5)
            truth = float(np.mean(distance > 1.0))
            reg = sfeval.Registrar((w, h))
            found = reg.register("a", a, "b", b, full_affine=True)
            self.assertIsNotNone(found)
            share = sfeval.outside_share(found, (w, h), (w, h))
            self.assertAlmostEqual(share, truth, delta=0.004,
                                   msg=f"shift {dx},{dy} turn {deg} zoom {zoom}")

    def test_filled_frames_counts_the_frames_with_any_fill(self):
        # 40 frames of a still scene; the "output" shifts one frame in four
        # by 24 px with a black edge and passes the others unchanged: the
        # oracle is that count, 10 of 40 (the tool measures every frame of
        # so short a clip). The unchanged output is the case without fill.
        w, h, n = 320, 240, 40
        still = [shifted(self.scene, 0, 0) for _ in range(n)]
        m = np.float32([[1, 0, 24], [0, 1, 0]])
        some = [cv2.warpAffine(f, m, (w, h), borderMode=cv2.BORDER_CONSTANT)
                if i % 4 == 0 else f for i, f in enumerate(still)]
        paths = {k: os.path.join(self.tmp, k + ".avi") for k in ("in", "some", "none")}
        write_clip(paths["in"], still)
        write_clip(paths["some"], some)
        write_clip(paths["none"], still)
        for name, truth in (("some", 0.25), ("none", 0.0)):
            out_dir = os.path.join(self.tmp, "filled-" + name)
            subprocess.run([sys.executable, TOOL, paths[name], "--original",
                            paths["in"], "--out", out_dir],
                           check=True, stdout=subprocess.DEVNULL)
            with open(os.path.join(out_dir, "report.json")) as f:
                report = json.load(f)
            self.assertAlmostEqual(report["filled_frames"], truth, delta=1e-9,
                                   msg=name)

    def test_zoom_breathing_is_the_zoom_about_its_own_second(self):
        # Output frames zoomed about the centre by a known series over a
        # panning input: the oracle is the series' own RMS about its centred
        # 1 s mean, the registration's noise (under 0.1%, docs/metrics.md)
        # added in quadrature.
        w, h, fps, n = 320, 240, 30, 90
        c = ((w - 1) / 2, (h - 1) / 2)
        inputs = [shifted(self.scene, 0.7 * i - 30, 0.2 * i) for i in range(n)]
        t = np.arange(n) / fps
        for label, zooms in (("constant", np.full(n, 1.1)),
                             ("1.5 Hz", 1.1 * np.exp(0.01 * np.sin(2 * np.pi * 1.5 * t)))):
            outputs = []
            for frame, z in zip(inputs, zooms):
                m = cv2.getRotationMatrix2D(c, 0.0, float(z))
                outputs.append(cv2.warpAffine(frame, m, (w, h),
                                              borderMode=cv2.BORDER_REFLECT))
            reg = sfeval.Registrar((w, h))
            for i, f in enumerate(inputs):
                reg.features(("in", i), f)
            found = sfeval.zoom_breathing(inputs, outputs, n, reg, fps)
            logs = 100 * np.log(zooms)
            high = logs - sfeval.moving_average(logs, fps // 2)
            truth = float(np.sqrt(np.mean(high[fps // 2:n - fps // 2] ** 2)))
            self.assertLess(found, math.hypot(truth, 0.1) + 0.02, msg=label)
            self.assertGreater(found, truth - 0.02, msg=label)
        self.assertGreater(truth, 0.5)  # the oscillating case breathes

    def test_correction_change_is_the_known_warps_change(self):
        # A scene that pans, with a bright square crossing it faster than
        # the pan (a moving object that a frame-to-frame measure of the
        # output would take for motion); each output frame its input warped
        # by a known similarity (a random walk about a 1.05 zoom, one frame
        # in five shifted 12 px to leave a black edge). The oracle is the
        # walk's own change per frame, from the matrices that made it.
        w, h, n = 320, 240, 16
        c = ((w - 1) / 2, (h - 1) / 2)
        rng = np.random.default_rng(5)
        inputs, outputs, parts = [], [], []
        for i in range(n):
            frame = shifted(self.scene, 0.5 * i, 0.1 * i)
            cv2.rectangle(frame, (20 + 6 * i, 80), (80 + 6 * i, 150), 250, -1)
            deg, zoom = rng.normal(0, 0.05), 1.05 * math.exp(rng.normal(0, 0.001))
            m = cv2.getRotationMatrix2D(c, deg, zoom)
            m[:, 2] += rng.normal(0, 0.3, 2) + (12 if i % 5 == 0 else 0)
            inputs.append(frame)
            outputs.append(cv2.warpAffine(frame, m, (w, h),
                                          borderMode=cv2.BORDER_CONSTANT))
            centre = m[:, :2] @ np.array(c) + m[:, 2]
            parts.append((centre[0] - c[0], centre[1] - c[1], deg, math.log(zoom)))
        steps = np.diff(np.array(parts), axis=0)
        found = sfeval.correction_change(inputs, outputs, n, sfeval.Registrar((w, h)))
        self.assertEqual(found["correction_registered"], 1.0)
        self.assertAlmostEqual(found["correction_change_px"],
                               np.mean(np.hypot(steps[:, 0], steps[:, 1])), delta=0.002)
        self.assertAlmostEqual(found["correction_change_max_px"],
                               np.max(np.hypot(steps[:, 0], steps[:, 1])), delta=0.005)
        self.assertAlmostEqual(found["correction_change_deg"],
                               np.mean(np.abs(steps[:, 2])), delta=0.0005)
        self.assertAlmostEqual(found["correction_change_scale_pct"],
                               100 * np.mean(np.abs(steps[:, 3])), delta=0.001)
        # The input passed through unchanged adds nothing.
        still = sfeval.correction_change(inputs, inputs, n, sfeval.Registrar((w, h)))
        self.assertLess(still["correction_change_px"], 1e-4)

    def test_shake_left_is_the_share_of_a_known_shake_kept(self):
        # A fixed camera's clean frames (a still scene, a square crossing
        # it), shaken by known offsets; the "output" undoes half of each
        # offset and adds a constant one (a zoom's shift, not shake). The
        # oracle: half the shake is left. Undoing all of it leaves none.
        w, h, n = 320, 240, 8
        rng = np.random.default_rng(6)
        offsets = rng.normal(0, 3, (n, 2))
        clean, shaken, half, none = [], [], [], []
        for i in range(n):
            frame = shifted(self.scene, 0, 0)
            cv2.rectangle(frame, (20 + 12 * i, 60), (90 + 12 * i, 160), 240, -1)
            clean.append(frame)
            for out, (dx, dy) in ((shaken, offsets[i]), (half, offsets[i] / 2 + 4),
                                  (none, (4, 4))):
                m = np.float32([[1, 0, dx], [0, 1, dy]])
                out.append(cv2.warpAffine(frame, m, (w, h), borderMode=cv2.BORDER_REFLECT))
        truth = float(np.sqrt(np.mean(np.sum((offsets - offsets.mean(axis=0)) ** 2, axis=1))))
        for out, share in ((half, 0.5), (none, 0.0)):
            found = sfeval.shake_left(clean, shaken, out, n, sfeval.Registrar((w, h)))
            self.assertAlmostEqual(found["shake_in_px"], truth, delta=0.01)
            self.assertAlmostEqual(found["shake_left"], share, delta=0.005)

    def test_lag_is_found(self):
        ramp = np.clip(np.arange(200) - 50.0, 0, 100)
        self.assertEqual(sfeval.lag_frames(ramp, np.roll(ramp, 5)), 5)
        self.assertEqual(sfeval.lag_frames(ramp, ramp), 0)

    def test_end_to_end_with_truth(self):
        # A static scene shaken by a known jitter, "stabilized" by undoing
        # exactly half of it: the residual must be half the input's.
        rng = np.random.default_rng(4)
        shake = rng.normal(0, 4, (40, 2))
        shaky = [shifted(self.scene, *s) for s in shake]
        half = [shifted(self.scene, *(s / 2)) for s in shake]
        paths = {n: os.path.join(self.tmp, n) for n in ["in.avi", "out.avi", "t.csv"]}
        write_clip(paths["in.avi"], shaky)
        write_clip(paths["out.avi"], half)
        with open(paths["t.csv"], "w") as f:
            f.write("frame,time,dx,dy,angle,zoom\n")
            for i, (dx, dy) in enumerate(shake):
                f.write(f"{i},{i / 30},{dx},{dy},0,1\n")
        out_dir = os.path.join(self.tmp, "report")
        subprocess.run([sys.executable, TOOL, paths["out.avi"], "--original",
                        paths["in.avi"], "--truth", paths["t.csv"], "--out", out_dir],
                       check=True, stdout=subprocess.DEVNULL)
        report = json.load(open(os.path.join(out_dir, "report.json")))
        ratio = report["jitter_px"] / report["jitter_in_px"]
        self.assertAlmostEqual(ratio, 0.5, delta=0.08)
        self.assertAlmostEqual(report["cropping"], 1.0, delta=0.02)
        self.assertGreater(report["distortion_worst"], 0.98)
        for name in ["mean.png", "trajectories.png", "trajectories.csv"]:
            self.assertTrue(os.path.getsize(os.path.join(out_dir, name)) > 0)
        self.assertIsNotNone(cv2.imread(os.path.join(out_dir, "trajectories.png")))


if __name__ == "__main__":
    unittest.main(verbosity=2)
