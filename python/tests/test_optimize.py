"""`optimize` from Python against `cablepath optimize --no-view` on the cut-down scenario:
result.json, pvs.csv and programs.csv byte-identical, and read back as Python objects."""

import os
import shutil
import tempfile
import unittest

import cablepath
from common import CLI, MINI_SCENARIO, run


def read_bytes(path):
    with open(path, "rb") as f:
        return f.read()


class Optimize(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp()

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp)

    def compare_with_cli(self, name, cli_flags, **kwargs):
        """Runs the command and Python into two folders; returns the Study after checking both files."""
        cli_out, py_out = os.path.join(self.tmp, name + "-cli"), os.path.join(self.tmp, name + "-py")
        run([CLI, "optimize", MINI_SCENARIO, "--out", cli_out, "--no-view", "--quiet"] + cli_flags)
        study = cablepath.optimize(MINI_SCENARIO, out=py_out, **kwargs)
        for f in ("result.json", "pvs.csv", "programs.csv"):
            cli_bytes = read_bytes(os.path.join(cli_out, f))
            self.assertGreater(len(cli_bytes), 100 if f != "programs.csv" else 50, f)
            self.assertEqual(read_bytes(os.path.join(py_out, f)), cli_bytes, "%s differs (%s)" % (f, name))
        self.assertEqual(study.result_json.encode(), read_bytes(os.path.join(py_out, "result.json")))
        self.assertEqual(study.pvs_csv.encode(), read_bytes(os.path.join(py_out, "pvs.csv")))
        self.assertEqual(study.result, cablepath.read_result(py_out))
        self.assertEqual(study.pvs, cablepath.read_pvs(py_out))
        self.assertEqual(study.programs_csv.encode(), read_bytes(os.path.join(py_out, "programs.csv")))
        return study

    def test_segments_identical_to_the_command(self):
        study = self.compare_with_cli("segments", [])
        motion = study.result["motions"][0]
        self.assertEqual(motion["name"], "nod")
        # The mini scenario has a d* (README): C3 = 36, C4 = 64 sub-segments.
        self.assertEqual([s["sub_segments"] for s in motion["best"]["segments"]], [36, 64])
        self.assertEqual(len(study.pvs), 2 * (12 + 6))  # two motions
        # Its program `both` (nod and turn-j4): one row per PV in programs.csv, and its entry.
        self.assertEqual(len(study.programs), 12 + 6)
        self.assertEqual(study.result["programs"][0]["name"], "both")
        self.assertEqual(study.result["programs"][0]["motions"], ["nod", "turn-j4"])
        self.assertEqual(study.pvs[0]["segment"], "C3")
        self.assertIsInstance(study.pvs[0]["max_stretch_percent"], float)
        # Pruning: the PVs not simulated are listed as such, and the counts agree with the rows.
        c4 = [p for p in study.pvs if p["segment"] == "C4" and p["motion"] == "nod"]
        self.assertEqual(sum(p["status"] == "not_simulated" for p in c4), motion["segments"][1]["not_simulated"])

    def test_program_identical_to_the_command(self):
        study = self.compare_with_cli("program", ["--program", "both"], program="both")
        self.assertEqual(study.result["motions"], [])
        rejected = [p for p in study.programs if p["rejected_in"]]
        self.assertEqual(len(rejected), sum(m["rejected"] for m in study.result["programs"][0]["per_motion"]))

    def test_exhaustive_identical_to_the_command(self):
        self.compare_with_cli("exhaustive", ["--exhaustive", "--threads", "1"], exhaustive=True, threads=1)

    def test_whole_cable_identical_to_the_command(self):
        study = self.compare_with_cli("whole", ["--whole-cable", "--threads", "2", "--motion", "nod"],
                                      whole_cable=True, threads=2, motion="nod")
        self.assertEqual(study.result["motions"][0]["mode"], "whole_cable")

    def test_without_a_folder_the_same_text(self):
        sc = cablepath.load_scenario(MINI_SCENARIO)
        study = cablepath.optimize(sc, threads=2)
        self.assertIsNone(study.out)
        written = cablepath.optimize(sc, out=os.path.join(self.tmp, "text"), threads=1)
        self.assertEqual(study.result_json, written.result_json)
        self.assertEqual(study.pvs_csv, written.pvs_csv)
        # Read back as the command wrote it: nod's |D3| (not zero: the mini scenario has a d*).
        cli_out = os.path.join(self.tmp, "text-cli")
        run([CLI, "optimize", MINI_SCENARIO, "--out", cli_out, "--no-view", "--quiet"])
        d3 = cablepath.read_result(cli_out)["motions"][0]["D3"]
        self.assertGreater(d3, 0)
        self.assertEqual(study.result["motions"][0]["D3"], d3)

    def test_output_over_an_input_is_refused(self):
        with self.assertRaises(ValueError) as e:
            cablepath.optimize(MINI_SCENARIO, out=MINI_SCENARIO)
        self.assertRegex(str(e.exception), r"^option out: '.*mini-scenario.yaml' is the input")
        # The command's limit (docs/RELIABILITY.md, "Limits"), with its message.
        for bad in (-1, 100000):
            with self.assertRaisesRegex(ValueError, r"^option threads: expected a whole number from 0 to 256, got %d$" % bad):
                cablepath.optimize(MINI_SCENARIO, threads=bad)


if __name__ == "__main__":
    unittest.main()
