"""`simulate` from Python against `cablepath simulate`: the command's three CSV files, written
from Python's numbers with the command's formats, are byte-identical to the files it writes."""

import os
import shutil
import tempfile
import unittest

import numpy as np

import cablepath
from common import CLI, MINI_SCENARIO, SOURCE_DIR, cli_error, first_difference, run

SCENARIO = os.path.join(SOURCE_DIR, "data", "scenarios", "viper850-pick-place.yaml")


def metrics_csv(m):
    rows = ["time_s,max_impulse_ns,impulse_sub_segment,max_stretch_percent,stretch_joint,min_curvature_mm,"
            "curvature_joint"]
    for k in range(len(m["time"])):
        rows.append("%.6f,%.9g,%d,%.9g,%d,%.9g,%d" % (
            m["time"][k], m["max_impulse"][k], m["impulse_sub_segment"][k], m["max_stretch"][k] * 100,
            m["stretch_joint"][k], m["min_curvature_radius"][k] * 1e3, m["curvature_joint"][k]))
    return rows


def snapshots_csv(snapshots):
    rows = ["time_s,sub_segment,x_mm,y_mm,z_mm,qw,qx,qy,qz"]
    for t, poses in snapshots:
        for k, p in enumerate(poses):
            rows.append("%.6f,%d,%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f" % (
                t, k, p[0] * 1e3, p[1] * 1e3, p[2] * 1e3, p[3], p[4], p[5], p[6]))
    return rows


def markers_csv(markers):
    rows = ["pose,time_s,marker,segment,arc_mm,x_mm,y_mm,z_mm"]
    for mk in markers:
        x = mk["position"] * 1e3
        rows.append("%s,%.6f,%s,%s,%.6g,%.6f,%.6f,%.6f" % (mk["pose"], mk["time"], mk["marker"], mk["segment"],
                                                          mk["arc"] * 1e3, x[0], x[1], x[2]))
    return rows


class Simulate(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp()
        cls.stdout, _ = run([CLI, "simulate", SCENARIO, "--out", cls.tmp])
        cls.r = cablepath.simulate(cablepath.load_scenario(SCENARIO))

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp)

    def cli_lines(self, name):
        with open(os.path.join(self.tmp, name)) as f:
            return f.read().splitlines()

    def test_metrics_csv_identical(self):
        mine, cli = metrics_csv(self.r["metrics"]), self.cli_lines("metrics.csv")
        self.assertGreater(len(cli), 100)
        self.assertEqual(mine, cli, first_difference(mine, cli))

    def test_snapshots_csv_identical(self):
        mine, cli = snapshots_csv(self.r["snapshots"]), self.cli_lines("snapshots.csv")
        self.assertEqual(len(self.r["snapshots"]), 3)
        self.assertEqual(mine, cli, first_difference(mine, cli))

    def test_markers_csv_identical(self):
        mine, cli = markers_csv(self.r["markers"]), self.cli_lines("markers.csv")
        self.assertEqual(len(mine), 7)
        self.assertEqual(mine, cli, first_difference(mine, cli))

    def test_record_is_the_commands_summary(self):
        r, rec = self.r, self.r["record"]
        self.assertEqual(rec.status, "ok")
        self.assertEqual(rec.steps, len(r["metrics"]["time"]) - 1)
        self.assertIn("over motion %s (%.3f s, %d steps)" % (r["motion"], r["duration"], rec.steps), self.stdout)
        self.assertIn("max stretch   %.4f %% at %.3f s, joint %d" % (
            rec.max_stretch.value * 100, rec.max_stretch.time, rec.max_stretch.index), self.stdout)
        self.assertIn("min curvature %.2f mm at %.3f s, joint %d" % (
            rec.min_curvature.value * 1e3, rec.min_curvature.time, rec.min_curvature.index), self.stdout)
        self.assertIn("conditions: violated: " + r["violated"] if not r["conditions_met"] else "conditions: all met",
                      self.stdout)
        # The record's extremes are the extremes of the per-step metrics.
        m = r["metrics"]
        self.assertEqual(rec.max_stretch.value, np.max(m["max_stretch"]))
        self.assertEqual(rec.min_curvature.value, np.min(m["min_curvature_radius"]))

    def test_scenario_without_simulate_section(self):
        with self.assertRaises(ValueError) as e:
            cablepath.simulate(cablepath.load_scenario(MINI_SCENARIO))
        self.assertIn("key 'simulate': missing", str(e.exception))
        self.assertEqual(str(e.exception),
                         cli_error(["simulate", MINI_SCENARIO, "--out", os.path.join(self.tmp, "mini")], "simulate"))


if __name__ == "__main__":
    unittest.main()
