"""The Python blocks of README.md and docs/PYTHON.md run as written (so the pages cannot drift),
from a working folder that sees the source's data/ and tests/ (their relative paths), so their
outputs (out/...) land in a temporary folder and not in the source tree."""

import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

from common import SOURCE_DIR


def python_blocks(page):
    with open(os.path.join(SOURCE_DIR, page)) as f:
        return re.findall(r"^```python\n(.*?)^```$", f.read(), flags=re.S | re.M)


class Docs(unittest.TestCase):
    def setUp(self):
        self.cwd = tempfile.mkdtemp()
        for folder in ("data", "tests"):
            os.symlink(os.path.join(SOURCE_DIR, folder), os.path.join(self.cwd, folder))

    def tearDown(self):
        shutil.rmtree(self.cwd)

    def run_block(self, code):
        p = subprocess.run([sys.executable, "-c", code], cwd=self.cwd, capture_output=True, text=True)
        self.assertEqual(p.returncode, 0, "this block failed:\n%s\n%s" % (code, p.stderr))
        return p.stdout

    def test_readme_three_lines(self):
        blocks = python_blocks("README.md")
        self.assertEqual(len(blocks), 1)
        self.assertEqual(len(blocks[0].strip().splitlines()), 3)
        # The line's comment gives what it prints.
        self.assertEqual(self.run_block(blocks[0]), "500\n")

    def test_python_md_blocks(self):
        blocks = python_blocks("docs/PYTHON.md")
        self.assertGreaterEqual(len(blocks), 3)
        for code in blocks:
            self.assertNotEqual(self.run_block(code), "")


if __name__ == "__main__":
    unittest.main()
