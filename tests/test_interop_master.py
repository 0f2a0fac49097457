"""A second master, written in Python with fmpy's FMU2Slave (tests/examples/fmpy_master.py),
steps the four FMUs of systems/auv_survey.ssd with the semantics docs/orchestrator.md
documents (order, step, initialization, delayed tau) and must reproduce `drape run`'s CSV
exactly: same binaries (target/fmus), same inputs, so every output at every step is
bit-identical, or one of the two masters has a bug.

The stop time is shortened from the SSD's 1000 s to STOP = 300 s (3000 steps) to keep the
suite fast; the runs are otherwise the shipped system unchanged.
"""
import sys
from decimal import Decimal

import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "tests" / "examples"))
sys.path.insert(0, str(ROOT / "tests" / "reference" / "interop"))
import fmpy_master  # noqa: E402
from common import FMU_DIR, SSD, DrapeCsv, run_drape  # noqa: E402

STOP = 300
CASES = {
    "default-survey-gauss-seidel": ((), False),
    "smoothed-planner-gauss-seidel": (("planner.mode=smoothed",), False),
    "default-survey-jacobi": ((), True),
}


@pytest.fixture(scope="module")
def drape_runs(fmu_dir, tmp_path_factory):
    out = {}
    d = tmp_path_factory.mktemp("drape")
    for name, (sets, jacobi) in CASES.items():
        path = d / f"{name}.csv"
        run_drape(SSD, path, STOP, sets, jacobi)
        out[name] = DrapeCsv(path)
    return out


def first_difference(names, a_rows, b_rows):
    for k, (ra, rb) in enumerate(zip(a_rows, b_rows)):
        for j, (x, y) in enumerate(zip(ra, rb)):
            if x != y and not (x != x and y != y):
                return f"row {k} (t = {ra[0]!r}), column {names[j]}: drape {x!r}, fmpy {y!r}"
    return None


def test_stepping_order_and_delayed_connection_from_the_ssd():
    system = fmpy_master.SystemFile(SSD, [FMU_DIR])
    assert system.order() == ["vehicle", "sensors", "planner", "controller"]
    delayed = [c[:4] for c in system.connections if c[4]]
    assert delayed == [("controller", "tau", "vehicle", "tau")]
    assert (system.start, system.stop, system.step) == (0.0, 1000.0, 0.1)


@pytest.mark.parametrize("case", list(CASES))
def test_fmpy_master_reproduces_drape_bit_for_bit(drape_runs, case):
    sets, jacobi = CASES[case]
    ref = drape_runs[case]
    assert ref.status == f"# status: completed ({STOP * 10} steps)"
    names, rows = fmpy_master.run(SSD, STOP, sets, jacobi, [FMU_DIR])
    assert names == ref.names
    assert len(rows) == len(ref.rows) == STOP * 10 + 1
    assert first_difference(names, ref.rows, rows) is None, first_difference(names, ref.rows, rows)


def test_the_comparison_can_tell_the_algorithms_apart(drape_runs):
    """Gauss-Seidel and Jacobi give different rows: equality above is not vacuous."""
    gs, jac = drape_runs["default-survey-gauss-seidel"], drape_runs["default-survey-jacobi"]
    assert gs.rows[0] == jac.rows[0]  # same initialization
    assert first_difference(gs.names, gs.rows[:3], jac.rows[:3]) is not None


def test_drape_csv_numbers_are_shortest_round_trip(drape_runs):
    """Every number in drape's CSV parses back to the same double and has no extra digit."""
    bad = []
    for run in drape_runs.values():
        for k, row in enumerate(run.text_rows):
            for name, text in zip(run.names, row):
                shortest = repr(float(text))
                if Decimal(text) != Decimal(shortest):
                    bad.append((k, name, text, shortest))
    assert bad == [], bad[:5]
