"""cablepath from Python: the cable solver, scenarios, ``simulate`` and ``optimize``.

The compiled part (``cablepath._cablepath``) binds the C++ library; this file adds the readers of
the files ``optimize`` writes and the cantilever with the command line's units. Units are SI
(m, kg, s, rad, N) except where a name says otherwise (``length_mm``). Errors are the library's,
with its messages: bad input raises ValueError, a scenario or file that cannot be used
RuntimeError. docs/PYTHON.md has the whole interface.
"""

import csv
import io
import json
import os
from dataclasses import dataclass, field

from ._cablepath import (  # noqa: F401  (the compiled interface, re-exported)
    Cable,
    CableMetrics,
    CableProperties,
    CableSimulation,
    CantileverResult,
    CantileverRun,
    ElasticaSolution,
    EquilibriumOptions,
    EquilibriumReport,
    Extreme,
    RunRecord,
    Scenario,
    SimCode,
    SimStatus,
    StepOptions,
    __version__,
    load_scenario,
    run_cantilever,
    simulate,
    solve_cantilever_elastica,
)
from . import _cablepath

__all__ = [
    "Cable", "CableMetrics", "CableProperties", "CableSimulation", "CantileverResult", "CantileverRun",
    "ElasticaSolution", "EquilibriumOptions", "EquilibriumReport", "Extreme", "RunRecord", "Scenario",
    "SimCode", "SimStatus", "StepOptions", "Study", "cantilever", "load_scenario", "optimize", "parse_pvs_csv",
    "read_pvs", "read_result", "run_cantilever", "simulate", "solve_cantilever_elastica",
]


def cantilever(length_mm, mass_per_m, bend_stiffness, segment_mm=5.0, tip_load_n=0.0, dt=2e-3, max_time=60.0):
    """The Appendix's cantilever as ``cablepath cantilever`` runs it (the same defaults and the
    same conversions from mm): returns a CantileverResult (SI units). Raises ValueError with the
    command's message for bad values."""
    props = CableProperties()
    props.pitch = segment_mm * 1e-3
    props.cylinder_length = 0.7 * props.pitch
    props.mass_per_length = mass_per_m
    props.stiffness_bend = bend_stiffness
    run = CantileverRun()
    run.length = length_mm * 1e-3
    run.tip_load = tip_load_n
    step = StepOptions()
    step.dt = dt
    run.step = step
    run.max_time = max_time
    return run_cantilever(props, run)


def _value(text):
    """A pvs.csv field as int, float or str (the text itself when it is not a number)."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def parse_pvs_csv(text):
    """pvs.csv's text as a list of dicts, one per PV, keyed by the header's column names; numbers
    as int or float, other fields as str."""
    return [{k: _value(v) for k, v in row.items()} for row in csv.DictReader(io.StringIO(text))]


def read_result(folder):
    """folder/result.json as a dict (json.load)."""
    with open(os.path.join(folder, "result.json"), encoding="utf-8") as f:
        return json.load(f)


def read_pvs(folder):
    """folder/pvs.csv as a list of dicts (parse_pvs_csv)."""
    with open(os.path.join(folder, "pvs.csv"), encoding="utf-8", newline="") as f:
        return parse_pvs_csv(f.read())


@dataclass
class Study:
    """What ``optimize`` gives: result.json as a dict, pvs.csv as a list of dicts, their texts
    (byte for byte what the command writes), and the folder they were written to (or None)."""

    result: dict
    pvs: list
    result_json: str = field(repr=False)
    pvs_csv: str = field(repr=False)
    out: str = None
    programs: list = field(default_factory=list)  # programs.csv as a list of dicts
    programs_csv: str = field(default="", repr=False)


def optimize(scenario, out=None, motion=None, threads=0, exhaustive=False, whole_cable=False, progress=False,
             program=None):
    """D0 -> D1 -> D2 -> D3 -> d* on a scenario (a path or a Scenario), as
    ``cablepath optimize SCENARIO --out OUT --no-view --no-supervisor`` runs it: every motion and
    then every program, or the motion or the program named, on `threads` threads (0: OpenMP's
    default), exhaustive or pruned, per segment or whole cable. With `out`, writes
    out/result.json, out/pvs.csv and out/programs.csv (and resumes from out/checkpoint/). Returns a Study. A candidate that crashes the process ends it (the command's
    supervisor is not used here)."""
    if isinstance(scenario, (str, os.PathLike)):
        scenario = load_scenario(os.fspath(scenario))
    if out is not None:
        out = os.fspath(out)
    result_json, pvs_csv, programs_csv = _cablepath._optimize(scenario, out, motion, program, threads, exhaustive,
                                                              whole_cable, progress)
    return Study(result=json.loads(result_json), pvs=parse_pvs_csv(pvs_csv), result_json=result_json,
                 pvs_csv=pvs_csv, out=out, programs=parse_pvs_csv(programs_csv), programs_csv=programs_csv)
