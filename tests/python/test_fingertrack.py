"""Tests of the Python module: the same frames as `solve --online`, batch equal to frame by frame,
clear errors. Run by ctest with PYTHONPATH=<build>/python and FINGERTRACK=<build>/fingertrack."""
import json
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import fingertrack as ft

BIN = os.environ["FINGERTRACK"]


def run(*args):
    subprocess.run([BIN, *args], check=True, stdout=subprocess.DEVNULL)


def cloud(take, f):
    """The unlabelled markers seen in frame f, in the file's order (what solve hands the tracker)."""
    cols = [i for i in range(len(take["names"])) if not take["labelled"][i] and np.all(np.isfinite(take["markers"][f, i]))]
    return take["markers"][f, cols], cols


class Module(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="fingertrack-python-")
        cls.take_path = os.path.join(cls.dir, "left.c3d")
        run("synth", "--layout", "live5", "--seconds", "4", "--seed", "7", "--side", "left", "-o", cls.take_path)
        cls.scale = 0.18
        cls.solved = os.path.join(cls.dir, "solved.csv")
        run("solve", cls.take_path, "-o", cls.solved, "--side", "left", "--online", "--scale", str(cls.scale))
        cls.solved_five = os.path.join(cls.dir, "solved-five.csv")
        run("solve", cls.take_path, "-o", cls.solved_five, "--side", "left", "--online", "--scale", str(cls.scale), "--labeller-orders", "5")
        cls.solved_whole = os.path.join(cls.dir, "solved-whole.csv")
        run("solve", cls.take_path, "-o", cls.solved_whole, "--side", "left", "--scale", str(cls.scale))
        cls.take = ft.read_take(cls.take_path)

    def test_joint_names_are_solves(self):
        self.assertEqual(len(ft.JOINT_NAMES), 20)
        out = ft.read_take(self.solved)
        for name in ft.JOINT_NAMES:
            self.assertIn(name, out["names"], name)
        # Nothing seen yet: the frame says so by name.
        empty = ft.Tracker().process(np.zeros((0, 3)), np.zeros(3), np.array([0, 0, 0, 1.0]), 0.0)
        self.assertIn("not_initialised", empty.flag_names)
        self.assertEqual(empty.flags & (1 << ft.FLAG_NAMES.index("not_initialised")), 1 << ft.FLAG_NAMES.index("not_initialised"))

    def test_bone_rotations_point_along_the_bones(self):
        out = ft.read_take(self.solved)
        rows = [out["names"].index(n) for n in ft.JOINT_NAMES]
        frame = next(f for f in range(out["markers"].shape[0]) if np.all(np.isfinite(out["markers"][f, rows])))
        J = out["markers"][frame, rows]
        q = ft.bone_rotations(J)
        self.assertEqual(q.shape, (20, 4))
        np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1, atol=1e-5)
        for j in range(20):
            if j % 4 == 3:
                continue  # a tip: its last bone's rotation
            x, y, z, w = q[j]
            axis = np.array([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)])  # R e_x
            bone = J[j + 1] - J[j]
            self.assertGreater(axis @ bone / np.linalg.norm(bone), 0.9999, ft.JOINT_NAMES[j])
        with self.assertRaisesRegex(ValueError, r"joints has shape \(5, 3\), expected \(20, 3\)"):
            ft.bone_rotations(np.zeros((5, 3)))

    def test_c3d_reader_blocks_equal_read_take(self):
        r = ft.C3dReader(self.take_path)
        t = self.take
        self.assertEqual(r.frames, t["frames"])
        self.assertEqual(r.rate, t["rate"])
        self.assertEqual(r.names, t["names"])
        np.testing.assert_array_equal(r.labelled, t["labelled"])
        pts = [len(t["names"]) - 1, 0, 2]
        block = r.read(100, 250, pts)
        self.assertEqual(block.shape, (250, 3, 3))
        np.testing.assert_array_equal(np.isnan(block), np.isnan(t["markers"][100:350][:, pts]))
        np.testing.assert_allclose(block, t["markers"][100:350][:, pts], equal_nan=True, rtol=0, atol=0)
        self.assertEqual(r.read(0, 1).shape, (1, len(t["names"]), 3))
        with self.assertRaises(IndexError):
            r.read(r.frames - 1, 2, [0])
        with self.assertRaises(IndexError):
            r.read(0, 1, [len(t["names"])])
        with self.assertRaises(ValueError) as e:
            ft.C3dReader(os.path.join(self.dir, "missing.c3d"))
        self.assertIn("missing.c3d", str(e.exception))

    def test_read_take(self):
        t = self.take
        self.assertEqual(t["markers"].shape[0], t["frames"])
        self.assertEqual(t["markers"].shape[1:], (len(t["names"]), 3))
        self.assertAlmostEqual(t["rate"], 240.0)
        body = t["rigid_bodies"]["Hand"]
        self.assertEqual(body["pos"].shape, (t["frames"], 3))
        self.assertTrue(np.allclose(np.linalg.norm(body["quat_xyzw"], axis=1), 1.0))
        self.assertTrue(np.isnan(t["markers"]).any())  # occluded frames are NaN, not zeros

    def test_frames_are_solve_online(self):
        """Frame by frame, the module gives what solve --online wrote (to the CSV's precision)."""
        self.check_frames_are(self.solved, ft.Tracker(side="left", scale=self.scale))

    def test_five_labeller_orders_are_solves(self):
        """labeller_orders=5 gives what solve --online --labeller-orders 5 wrote; other counts are refused."""
        self.check_frames_are(self.solved_five, ft.Tracker(side="left", scale=self.scale, labeller_orders=5))
        with self.assertRaisesRegex(ValueError, "labeller_orders is 3, must be 1 or 5"):
            ft.Tracker(labeller_orders=3)

    def check_frames_are(self, solved, tr):
        """Frame by frame, tr gives what the solved CSV holds (to its precision)."""
        t, out = self.take, ft.read_take(solved)
        body = t["rigid_bodies"]["Hand"]
        cols = [out["names"].index(n) for n in ft.JOINT_NAMES]
        worst, compared = 0.0, 0
        for f in range(t["frames"]):
            m, _ = cloud(t, f)
            r = tr.process(m, body["pos"][f], body["quat_xyzw"][f], t["times"][f], bool(body["valid"][f]))
            self.assertEqual(r.joints.shape, (20, 3))
            expect = out["markers"][f, cols]
            if np.all(np.isfinite(expect)):
                worst = max(worst, float(np.max(np.abs(r.joints - expect))))
                compared += 1
        self.assertGreater(compared, 0.9 * t["frames"])
        self.assertLess(worst, 2e-6, f"largest difference {worst * 1000:.4f} mm")

    def test_batch_equals_frame_by_frame(self):
        t = self.take
        body = t["rigid_bodies"]["Hand"]
        unl = ~t["labelled"]
        batch = ft.Tracker(side="left").solve(t["markers"][:, unl], body["pos"], body["quat_xyzw"], t["times"], body["valid"])
        unl_cols = np.flatnonzero(unl)
        one = ft.Tracker(side="left")
        for f in range(t["frames"]):
            m, cols = cloud(t, f)
            r = one.process(m, body["pos"][f], body["quat_xyzw"][f], t["times"][f], bool(body["valid"][f]))
            np.testing.assert_array_equal(r.joints, batch["joints"][f])
            self.assertEqual(r.flags, batch["flags"][f])
            # marker_of_finger: rows of the frame's cloud vs columns of the array given
            for k in range(5):
                row = r.marker_of_finger[k]
                self.assertEqual(-1 if row < 0 else int(np.flatnonzero(unl_cols == cols[row])[0]), batch["marker_of_finger"][f, k])
        self.assertEqual(batch["joints"].shape, (t["frames"], 20, 3))
        self.assertIsNotNone(batch["centres"])
        # Labels found: most frames have all five fingertips from markers.
        self.assertGreater(np.mean(np.all(batch["marker_of_finger"] >= 0, axis=1)), 0.5)

    def test_whole_take_is_solve(self):
        """labels='whole_take' gives what solve (whole-take labels, its default) wrote, flags included."""
        t, out = self.take, ft.read_take(self.solved_whole)
        body = t["rigid_bodies"]["Hand"]
        unl = ~t["labelled"]
        tr = ft.Tracker(side="left", scale=self.scale)
        r = tr.solve(t["markers"][:, unl], body["pos"], body["quat_xyzw"], t["times"], body["valid"], labels="whole_take")
        cols = [out["names"].index(n) for n in ft.JOINT_NAMES]
        expect = out["markers"][:, cols]
        seen = np.all(np.isfinite(expect), axis=(1, 2))
        self.assertGreater(seen.mean(), 0.9)
        self.assertLess(float(np.max(np.abs(r["joints"][seen] - expect[seen]))), 2e-6)
        with open(os.path.splitext(self.solved_whole)[0] + ".flags.csv") as f:
            flags = [int(line.split(",")[2], 16) for line in f.readlines()[1:]]
        np.testing.assert_array_equal(r["flags"], flags)
        # The online labels of the same take are another solve (the first frames differ at least).
        online = tr.solve(t["markers"][:, unl], body["pos"], body["quat_xyzw"], t["times"], body["valid"])
        self.assertEqual(online["joints"].shape, r["joints"].shape)
        with self.assertRaisesRegex(ValueError, "labels must be 'online' or 'whole_take'"):
            tr.solve(t["markers"][:, unl], body["pos"], body["quat_xyzw"], t["times"], body["valid"], labels="offline")
        uneven = t["times"].copy()
        uneven[10:] += 0.5
        with self.assertRaisesRegex(ValueError, "not evenly spaced at frame 10"):
            tr.solve(t["markers"][:, unl], body["pos"], body["quat_xyzw"], uneven, body["valid"], labels="whole_take")

    def test_an_adapted_models_joints_are_fitted_as_solve_fits_them(self):
        """With a model `adapt` fitted (hand.json), the module fits the joints onto that hand frame
        by frame, as solve --online does (and serve): the same numbers; kinematic_fit='off' the
        networks' joints, as solve --kinematic-fit off."""
        model = os.path.join(self.dir, "adapted")
        adapt_take = os.path.join(self.dir, "adapt.c3d")
        run("synth", "--layout", "live5", "--seconds", "8", "--seed", "8", "--hand-seed", "77", "--side", "left", "-o", adapt_take)
        run("adapt", adapt_take, "-o", model, "--no-fine-tune", "--side", "left")
        take_path = os.path.join(self.dir, "adapted-test.c3d")
        run("synth", "--layout", "live5", "--seconds", "3", "--seed", "9", "--hand-seed", "77", "--side", "left", "-o", take_path)
        t = ft.read_take(take_path)
        body = t["rigid_bodies"]["Hand"]
        for mode in ("auto", "off"):
            out_path = os.path.join(self.dir, "adapted-%s.csv" % mode)
            run("solve", take_path, "-o", out_path, "--model", model, "--side", "left", "--online", "--kinematic-fit", mode)
            out = ft.read_take(out_path)
            cols = [out["names"].index(n) for n in ft.JOINT_NAMES]
            tr = ft.Tracker(model=model, side="left", kinematic_fit=mode)
            self.assertEqual(tr.kinematic_fit, mode == "auto")
            worst, compared = 0.0, 0
            for f in range(t["frames"]):
                m, _ = cloud(t, f)
                r = tr.process(m, body["pos"][f], body["quat_xyzw"][f], t["times"][f], bool(body["valid"][f]))
                expect = out["markers"][f, cols]
                if np.all(np.isfinite(expect)):
                    worst = max(worst, float(np.max(np.abs(r.joints - expect))))
                    compared += 1
            self.assertGreater(compared, 0.9 * t["frames"], mode)
            self.assertLess(worst, 2e-6, f"{mode}: largest difference {worst * 1000:.4f} mm")
            # The batch call gives the same frames.
            unl = ~t["labelled"]
            batch = ft.Tracker(model=model, side="left", kinematic_fit=mode).solve(t["markers"][:, unl], body["pos"], body["quat_xyzw"], t["times"], body["valid"])
            np.testing.assert_array_equal(batch["joints"][-1], r.joints)
        with self.assertRaisesRegex(ValueError, "calibrated on a left hand, not a right one"):
            ft.Tracker(model=model, side="right")
        other = os.path.join(self.dir, "other-calibration.json")
        with open(os.path.join(model, "calibration.json")) as a, open(other, "w") as b:
            b.write(a.read())
        with self.assertRaisesRegex(ValueError, "lives in the frame of"):
            ft.Tracker(model=model, side="left", calibration=other)
        self.assertFalse(ft.Tracker(model=model, side="left", calibration=other, kinematic_fit="off").kinematic_fit)
        with self.assertRaisesRegex(ValueError, "needs the hand"):
            ft.Tracker(kinematic_fit="on")
        with self.assertRaisesRegex(ValueError, "kinematic_fit must be"):
            ft.Tracker(kinematic_fit="maybe")

    def test_errors_are_clear(self):
        with self.assertRaisesRegex(ValueError, "side must be 'right' or 'left'"):
            ft.Tracker(side="up")
        tr = ft.Tracker()
        with self.assertRaisesRegex(ValueError, r"markers has shape \(4,\), expected \(N, 3\)"):
            tr.process(np.zeros(4), np.zeros(3), np.array([0, 0, 0, 1.0]), 0.0)
        with self.assertRaisesRegex(ValueError, r"body_quat_xyzw has shape \(3,\)"):
            tr.process(np.zeros((5, 3)), np.zeros(3), np.zeros(3), 0.0)
        bad = os.path.join(self.dir, "bad.c3d")
        with open(bad, "wb") as f:
            f.write(b"\x02\x50" + b"\0" * 100)
        with self.assertRaisesRegex(ValueError, "bad.c3d"):
            ft.read_take(bad)
        with self.assertRaisesRegex(ValueError, "nowhere"):
            ft.Tracker(model=os.path.join(self.dir, "nowhere"))


class MotionCalibration(unittest.TestCase):
    """Tracker.calibrate_from_motion: the mounting `fingertrack calibrate --from-motion` fits, from arrays."""

    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="fingertrack-python-cal-")
        # A left hand whose rigid body sits off the hand frame (the CLI test's hand, docs/real-hands.md).
        cls.take_path = os.path.join(cls.dir, "mounted.c3d")
        run("synth", "--layout", "live5", "--seconds", "30", "--seed", "104", "--hand-seed", "5004", "--side", "left",
            "--mount-rotation", "20", "--mount-offset", "12", "-o", cls.take_path)
        cls.cli_cal = os.path.join(cls.dir, "cli-calibration.json")
        run("calibrate", cls.take_path, "--from-motion", "-o", cls.cli_cal)
        t = ft.read_take(cls.take_path)
        unl = ~t["labelled"]
        body = t["rigid_bodies"]["Hand"]
        cls.args = (t["markers"][:, unl], body["pos"], body["quat_xyzw"], t["times"])
        cls.valid = body["valid"]

    def test_the_clis_mounting_from_arrays(self):
        out = os.path.join(self.dir, "py-calibration.json")
        r = ft.Tracker(side="left").calibrate_from_motion(*self.args, body_valid=self.valid, output=out)
        with open(self.cli_cal) as f:
            cli = json.load(f)
        with open(out) as f:
            written = json.load(f)
        q, cq = np.array(r["hand_T_body_q_xyzw"]), np.array(cli["hand_T_body"]["q_xyzw"])
        self.assertLess(min(np.abs(q - cq).max(), np.abs(q + cq).max()), 1e-6, f"{q} against the CLI's {cq}")
        np.testing.assert_allclose(r["hand_T_body_t"], cli["hand_T_body"]["t"], atol=1e-6)
        self.assertAlmostEqual(r["scale_m"], cli["scale_m"], delta=1e-6)
        self.assertEqual(r["side"], "left")
        self.assertGreater(r["tip_frames"], 0.5 * len(self.valid))
        self.assertGreater(r["turned_deg"], 1.0)  # the rigid body is off the hand frame: the fit moved it
        self.assertGreater(r["moved_m"], 0.005)
        self.assertEqual(written["method"], "from-motion")
        np.testing.assert_allclose(written["hand_T_body"]["t"], r["hand_T_body_t"], atol=1e-12)
        # What it wrote is a calibration the tracker takes (and for this side only).
        self.assertAlmostEqual(ft.Tracker(side="left", calibration=out).scale, r["scale_m"], delta=1e-12)
        with self.assertRaisesRegex(ValueError, "calibrated on a left hand"):
            ft.Tracker(side="right", calibration=out)

    def test_errors_are_clear(self):
        tr = ft.Tracker(side="left")
        with self.assertRaisesRegex(ValueError, "marker_diameter_mm must be a positive number"):
            tr.calibrate_from_motion(*self.args, marker_diameter_mm=0)
        few = tuple(a[:20] for a in self.args)
        with self.assertRaisesRegex(ValueError, "frames with the rigid body and all five fingertips known: [0-9]+"):
            tr.calibrate_from_motion(*few)
        times = self.args[3].copy()
        times[100] += 0.5
        with self.assertRaisesRegex(ValueError, "not evenly spaced at frame 100.*calibrate_from_motion needs a take's frame rate"):
            tr.calibrate_from_motion(*self.args[:3], times)


if __name__ == "__main__":
    unittest.main(verbosity=2)
