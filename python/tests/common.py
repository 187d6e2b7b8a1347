"""Shared by the Python module's tests (run by ctest, which sets the environment below)."""

import os
import subprocess
import sys

CLI = os.environ["CABLEPATH_CLI"]              # build/cli/cablepath
REFERENCE = os.environ["CABLEPATH_REFERENCE"]  # build/python/python_reference
SOURCE_DIR = os.environ["CABLEPATH_SOURCE_DIR"]
MINI_SCENARIO = os.path.join(SOURCE_DIR, "tests", "data", "mini-scenario.yaml")


def g17(x):
    """A double as C's printf("%.17g") prints it: every bit of it."""
    return "%.17g" % x


def run(args, expect_rc=0):
    """Runs a command; returns (stdout, stderr). Fails the test on another exit code."""
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode != expect_rc:
        sys.exit("%s: exit %d (expected %d)\nstdout:\n%s\nstderr:\n%s" % (" ".join(args), p.returncode, expect_rc,
                                                                         p.stdout, p.stderr))
    return p.stdout, p.stderr


def reference(case):
    """The C++ reference's lines for `case` (python/tests/reference.cpp)."""
    return run([REFERENCE, case])[0].splitlines()


def cli_error(args, command):
    """The message the command line prints for a failing command (its exit code 2), without its
    'cablepath COMMAND: error: ' prefix."""
    _, err = run([CLI] + args, expect_rc=2)
    prefix = "cablepath %s: error: " % command
    assert err.startswith(prefix), err
    return err[len(prefix):].rstrip("\n")


def first_difference(a, b):
    """The first line where two lists of lines differ, for a failure message."""
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            return "line %d: %r != %r" % (i + 1, x, y)
    return "lengths %d != %d" % (len(a), len(b))
