"""A cable between two guides stepped from Python with NumPy poses, against the C++ API bit for bit."""

import math
import unittest

import numpy as np

import cablepath
from common import first_difference, g17, reference

# Guide B turned 30 deg about y: the digits python/tests/reference.cpp uses.
QB = [0.96592582628906831, 0.0, 0.25881904510252074, 0.0]


def guides(k):
    """Guide poses at step k of 500: A fixed at the origin, B moving 10 mm along x and 20 mm up."""
    f = k / 500.0
    return np.array([[0, 0, 0, 1, 0, 0, 0], [0.08 + 0.01 * f, 0.0, 0.02 * f] + QB])


def run_cable():
    cable = cablepath.Cable.between_guides(cablepath.CableProperties(), 20, gravity=[0, 0, -9.8])
    sim = cablepath.CableSimulation(cable, guides(0))
    for k in range(1, 501):
        poses = sim.step(guides(k))
    return sim, poses


class CableBetweenGuides(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.sim, cls.poses = run_cable()

    def test_equals_cpp_to_the_bit(self):
        sim, poses = self.sim, self.poses
        self.assertTrue(sim.status.ok, sim.status.message)
        self.assertEqual(poses.shape, (20, 7))
        mine = ["pose %d %s" % (s, " ".join(g17(v) for v in poses[s])) for s in range(20)]
        m = sim.metrics()
        mine.append("max_stretch %s %d" % (g17(m.max_stretch), m.max_stretch_joint))
        mine.append("min_curvature_radius %s %d" % (g17(m.min_curvature_radius), m.min_curvature_joint))
        stretch, radius = sim.stretch(), sim.curvature_radius()
        mine += ["joint %d %s %s" % (j, g17(stretch[j]), g17(radius[j])) for j in range(len(stretch))]
        mine.append("time " + g17(sim.time))
        cpp = reference("cable")
        self.assertEqual(mine, cpp, first_difference(mine, cpp))

    def test_state_reads_back(self):
        sim = self.sim
        self.assertEqual(sim.steps, 500)
        np.testing.assert_array_equal(sim.guide_poses, guides(500))
        np.testing.assert_array_equal(sim.poses, self.poses)
        self.assertEqual(sim.body_poses.shape, (22, 7))
        m = sim.metrics()
        self.assertEqual(m.max_stretch, max(sim.stretch()))
        self.assertEqual(m.min_curvature_radius, min(sim.curvature_radius()))
        # The cable (100 mm) spans a 90.6 mm chord: it bends, and stays near its rest length.
        self.assertLess(m.min_curvature_radius, 1.0)
        self.assertLess(abs(m.max_stretch - 1.0), 1e-3)

    def test_rerun_is_identical(self):
        _, again = run_cable()
        self.assertTrue(np.array_equal(again, self.poses))

    def test_bad_poses_are_named(self):
        cable = cablepath.Cable.between_guides(cablepath.CableProperties(), 20)
        with self.assertRaisesRegex(ValueError, r"^X_WG: expected 2 rows, got 1$"):
            cablepath.CableSimulation(cable, guides(0)[:1])
        bad = guides(0)
        bad[1, 3] = 0.5
        with self.assertRaisesRegex(ValueError, r"^X_WG row 1: quaternion \(0.5, 0, 0.25881904510252074, 0\) has norm"):
            cablepath.CableSimulation(cable, bad)
        bad = guides(0)
        bad[0, 2] = math.nan
        with self.assertRaisesRegex(ValueError, r"^X_WG row 0 column 2: not finite: nan$"):
            cablepath.CableSimulation(cable, bad)
        with self.assertRaisesRegex(ValueError, r"shape \(n, 7\)"):
            cablepath.CableSimulation(cable, np.zeros((2, 6)))

    def test_a_diverging_run_is_a_status_not_an_exception(self):
        cable = cablepath.Cable.between_guides(cablepath.CableProperties(), 20)
        sim = cablepath.CableSimulation(cable, guides(0), cablepath.StepOptions(max_speed=1e-6))
        before = sim.poses
        for _ in range(3):
            sim.step()
        self.assertFalse(sim.status.ok)
        self.assertEqual(sim.status.code, cablepath.SimCode.DIVERGED)
        self.assertEqual(sim.status.step, 0)
        self.assertIn("diverged at step 0, body 1: speed", sim.status.message)
        self.assertEqual(sim.steps, 1)  # the steps after the failing one did nothing
        self.assertEqual(sim.poses.shape, before.shape)

    def test_a_non_finite_bulge_roll_is_named(self):
        # Once accepted: NaN poses and an ok status until the first step failed.
        cable = cablepath.Cable.between_guides(cablepath.CableProperties(), 20)
        with self.assertRaisesRegex(ValueError, r"^invalid bulge_roll\[0\]: nan \(must be finite, rad\)$"):
            cablepath.CableSimulation(cable, guides(0), cablepath.StepOptions(), bulge_roll=[math.nan])

    def test_properties_are_a_copy(self):
        # Once a reference: setting a field changed the built cable's initial curve, unchecked.
        cable = cablepath.Cable.between_guides(cablepath.CableProperties(), 20)
        before = cable.initial_poses(guides(0))
        props = cable.properties
        props.pitch = 1.0
        self.assertEqual(cable.properties.pitch, cablepath.CableProperties().pitch)
        np.testing.assert_array_equal(cable.initial_poses(guides(0)), before)

    def test_bad_options_are_named(self):
        cable = cablepath.Cable.between_guides(cablepath.CableProperties(), 20)
        with self.assertRaisesRegex(ValueError, r"^invalid step option dt \[s\] = -1$"):
            cablepath.CableSimulation(cable, guides(0), cablepath.StepOptions(dt=-1.0))
        # Bounded as a scenario's: 10^9 substeps once made one step run for minutes, deaf to Ctrl-C.
        with self.assertRaisesRegex(ValueError, r"^invalid step option substeps \(1 to 1000\) = 1000000000$"):
            cablepath.CableSimulation(cable, guides(0), cablepath.StepOptions(substeps=10**9))

    def test_too_many_sub_segments_refused(self):
        with self.assertRaisesRegex(ValueError, r"^sub_segments\[0\] = 1000000000 \(at most 10 000\)$"):
            cablepath.Cable.between_guides(cablepath.CableProperties(), 10**9)

    def test_too_few_sub_segments_raises_the_librarys_message(self):
        with self.assertRaises(ValueError) as e:
            cablepath.Cable.between_guides(cablepath.CableProperties(), 1)
        self.assertIn("1", str(e.exception))


if __name__ == "__main__":
    unittest.main()
