"""The cantilever from Python against the C++ library and the command line, bit for bit."""

import json
import unittest

import cablepath
from common import CLI, cli_error, first_difference, g17, reference, run

ARGS = dict(length_mm=100, mass_per_m=0.08, bend_stiffness=0.071)
CLI_ARGS = ["cantilever", "--length-mm", "100", "--mass-per-m", "0.08", "--bend-stiffness", "0.071"]


class Cantilever(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.r = cablepath.cantilever(**ARGS)

    def test_equals_cpp_to_the_bit(self):
        r = self.r
        mine = ["sub_segments %d" % r.sub_segments, "tip_drop " + g17(r.tip_drop), "tip_reach " + g17(r.tip_reach),
                "reference_drop " + g17(r.reference_drop), "reference_reach " + g17(r.reference_reach),
                "settled %d" % r.settled, "settle_time " + g17(r.settle_time)]
        cpp = reference("cantilever")
        self.assertEqual(mine, cpp, first_difference(mine, cpp))
        self.assertTrue(r.status.ok)
        self.assertTrue(r.settled)

    def test_equals_the_command_lines_json(self):
        out, _ = run([CLI] + CLI_ARGS + ["--json"])
        cli = json.loads(out)
        r = self.r
        # The command prints mm with 6 decimals: the same text from Python's doubles.
        for key, value in (("tip_drop_mm", r.tip_drop), ("tip_reach_mm", r.tip_reach),
                           ("reference_drop_mm", r.reference_drop), ("reference_reach_mm", r.reference_reach)):
            self.assertIn('"%s": %.6f' % (key, value * 1e3), out, key)
        self.assertEqual(cli["sub_segments"], r.sub_segments)
        self.assertEqual(cli["settled"], r.settled)

    def test_elastica_reference_callable(self):
        props = cablepath.CableProperties(pitch=0.005, mass_per_length=0.08, stiffness_bend=0.071)
        ref = cablepath.solve_cantilever_elastica(0.1, props.bending_rigidity(), 0.08 * 9.8)
        self.assertEqual(ref.tip_drop, self.r.reference_drop)
        self.assertEqual(ref.tip_reach, self.r.reference_reach)
        # A stiff cantilever (alpha = w L^3 / EI = 0.0078): the small-deflection closed form
        # w L^4 / (8 EI) within 0.1%.
        stiff = cablepath.solve_cantilever_elastica(0.1, 0.1, 0.08 * 9.8)
        closed_form = 0.08 * 9.8 * 0.1 ** 4 / (8 * 0.1)
        self.assertAlmostEqual(stiff.tip_drop / closed_form, 1.0, delta=1e-3)

    def test_bad_length_raises_the_commands_message(self):
        with self.assertRaises(ValueError) as e:
            cablepath.cantilever(length_mm=-5, mass_per_m=0.08, bend_stiffness=0.071)
        expected = cli_error(["cantilever", "--length-mm", "-5", "--mass-per-m", "0.08", "--bend-stiffness", "0.071"],
                             "cantilever")
        self.assertEqual(str(e.exception), expected)
        self.assertIn("length [m] = -0.005", str(e.exception))

    def test_unknown_field_is_named(self):
        with self.assertRaisesRegex(TypeError, "CableProperties: no field 'stifness_bend'"):
            cablepath.CableProperties(stifness_bend=1.0)


if __name__ == "__main__":
    unittest.main()
