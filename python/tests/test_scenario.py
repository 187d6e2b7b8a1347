"""Scenarios from Python: loaded as the command line loads them, and a bad one raises with the
command line's message, naming the file, the key and the value."""

import os
import shutil
import tempfile
import unittest

import cablepath
from common import MINI_SCENARIO, SOURCE_DIR, cli_error


class LoadScenario(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp()

    def tearDown(self):
        shutil.rmtree(self.tmp)

    def mini_with(self, old, new):
        """A copy of the mini scenario with `old` replaced by `new` (the robot found from the copy)."""
        with open(MINI_SCENARIO) as f:
            text = f.read()
        self.assertIn(old, text)
        text = text.replace("../../data/robots", os.path.join(SOURCE_DIR, "data", "robots")).replace(old, new)
        path = os.path.join(self.tmp, "bad.yaml")
        with open(path, "w") as f:
            f.write(text)
        return path

    def assert_same_error(self, path, key_and_value):
        with self.assertRaises(RuntimeError) as e:
            cablepath.load_scenario(path)
        message = str(e.exception)
        self.assertIn(key_and_value, message)
        self.assertEqual(message, cli_error(["optimize", path, "--out", os.path.join(self.tmp, "out")], "optimize"))
        return message

    def test_loads(self):
        sc = cablepath.load_scenario(MINI_SCENARIO)
        self.assertEqual(sc.file, MINI_SCENARIO)
        self.assertEqual(sc.motions, ["nod", "turn-j4"])
        self.assertEqual(sc.guides, ["G3", "G4", "G6"])
        self.assertEqual([s["name"] for s in sc.segments], ["C3", "C4"])
        self.assertEqual(sc.segments[1], {"name": "C4", "from": "G4", "to": "G6", "sub_segments": [60, 64, 68]})
        self.assertEqual(sc.robustness, 1)
        self.assertEqual(sc.cable.pitch, 0.005)
        cable = sc.cable
        cable.pitch = 1.0  # a copy: the loaded, validated scenario stays as it was
        self.assertEqual(sc.cable.pitch, 0.005)
        self.assertFalse(sc.has_simulate)

    def test_bad_value_names_the_key(self):
        message = self.assert_same_error(self.mini_with("robustness_r: 1", "robustness_r: -1"),
                                         "key 'robustness_r': must be >= 0, got -1")
        self.assertIn("bad.yaml", message)

    def test_not_a_number_names_the_key(self):
        self.assert_same_error(self.mini_with("stretch_percent: 103", "stretch_percent: lots"),
                               "key 'thresholds.stretch_percent': expected a number, got 'lots'")

    def test_missing_file(self):
        self.assert_same_error(os.path.join(self.tmp, "nothere.yaml"), "nothere.yaml': file not found")

    def test_unknown_motion_is_named(self):
        with self.assertRaisesRegex(RuntimeError, r"no motion 'wave' \(motions: nod, turn-j4\)"):
            cablepath.optimize(MINI_SCENARIO, motion="wave")


if __name__ == "__main__":
    unittest.main()
