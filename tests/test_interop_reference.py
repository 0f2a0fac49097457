"""Each FMU on its own in fmpy, driven by inputs from a CSV, against the committed reference
run of our master (tests/reference/interop/auv_survey_gs_60s.csv, `drape run` of the shipped
system with the smoothed planner, 60 s); and a test that fails when that reference is stale.

Regenerate the reference with one command:

    .venv/bin/python tests/reference/interop/regenerate.py

Inputs: for component c and each of its connected inputs u <- s.y, the CSV row at t_k holds
the value c saw during drape's tick k (stepping t_k -> t_k+1): s.y at t_k+1 (reference row
k+1) for a normal connection, s.y at t_k (row k) for the delayed controller.tau -> vehicle.tau.
During initialization c saw s.y at t_0 (row 0), or its own start value for the delayed input.
fmpy.simulate_fmu applies the input at t_k before each step, but it applies the same t_0 value
in initialization mode and before the first step, and here those differ; so the FMU is
instantiated and initialized by hand with the t_0 values and handed to simulate_fmu
(fmu_instance=..., initialize=False), which then does every step from the CSV.

Tolerance (TOL below): |fmpy - reference| <= TOL * max|reference column| per output column.
It is not 0 because fmpy.simulate_fmu places its communication points at start + n*interval
(3*0.1 = 0.30000000000000004, where drape uses 0.3) and steps by their differences
(0.10000000000000003 instead of 0.1), and interpolates the input table at those times; the
Vehicle's RK4 substeps and the estimator's integration see that rounding. Measured worst
ratio over all columns of the four FMUs: 4.7e-13 (Vehicle theta_ddot; Vehicle x is off by
2.3e-12 m at 60 m). TOL = 1e-10.
The same FMU stepped by FMU2Slave on drape's grid (t_k = k/10, h = 0.1) with the same inputs
is bit-identical to the reference, which shows the time grid is the only difference.
"""
import sys

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave
from fmpy.simulation import instantiate_fmu
from fmpy.util import read_csv, write_csv

from conftest import ROOT

sys.path.insert(0, str(ROOT / "tests" / "examples"))
sys.path.insert(0, str(ROOT / "tests" / "reference" / "interop"))
import fmpy_master  # noqa: E402
import regenerate  # noqa: E402
from common import (FMU_DIR, REFERENCE_CSV, REFERENCE_SET, REFERENCE_STOP,  # noqa: E402
                    REGENERATE, SSD, DrapeCsv)

TOL = 1e-10
COMPONENTS = ["vehicle", "sensors", "controller", "planner"]


@pytest.fixture(scope="module")
def reference():
    return DrapeCsv(REFERENCE_CSV)


@pytest.fixture(scope="module")
def system():
    return fmpy_master.SystemFile(SSD, [FMU_DIR])


class Setup:
    """One component's inputs from the reference: t_0 values and the per-step table."""

    def __init__(self, system, reference, comp, tmp_path):
        self.fmu = str(dict(system.components)[comp])
        self.md = fmpy.read_model_description(self.fmu)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]
        ref = np.array(reference.rows)
        col = {n: j for j, n in enumerate(reference.names)}
        n = len(ref) - 1
        inputs = [(b_var, a, a_var, d) for a, a_var, b, b_var, d in system.connections if b == comp]
        table = np.zeros(n + 1, dtype=[("time", float)] + [(iv, float) for iv, *_ in inputs])
        table["time"] = ref[:, 0]
        self.init = {}
        for iv, a, a_var, delayed in inputs:
            src = ref[:, col[f"{a}.{a_var}"]]
            if not delayed:
                self.init[iv] = src[0]
            table[iv][:n] = src[:n] if delayed else src[1:]
            table[iv][n] = table[iv][n - 1]
        self.csv = tmp_path / f"{comp}_inputs.csv"
        write_csv(str(self.csv), table)
        # parameters the reference run bound or overrode (origin other than start value)
        self.params = {k.split(".", 1)[1]: v for k, v in reference.parameters().items()
                       if k.startswith(comp + ".")}
        self.expected = {o: ref[:, col[f"{comp}.{o}"]] for o in self.outputs}

    def initialize(self, fmu):
        fmu.setupExperiment(startTime=0.0, stopTime=float(REFERENCE_STOP))
        for name, text in self.params.items():
            v = self.vars[name]
            if v.type == "Real":
                fmu.setReal([v.valueReference], [float(text)])
            else:
                fmu.setInteger([v.valueReference], [int(text)])
        fmu.enterInitializationMode()
        if self.init:
            fmu.setReal([self.vars[k].valueReference for k in self.init], list(self.init.values()))
        fmu.exitInitializationMode()


@pytest.mark.parametrize("comp", COMPONENTS)
def test_fmu_alone_in_simulate_fmu_matches_reference(system, reference, comp, tmp_path):
    s = Setup(system, reference, comp, tmp_path)
    unzip = fmpy.extract(s.fmu, unzipdir=str(tmp_path / "unzip"))
    fmu = instantiate_fmu(unzip, s.md, "CoSimulation")
    s.initialize(fmu)
    r = fmpy.simulate_fmu(unzip, model_description=s.md, fmu_instance=fmu, initialize=False,
                          stop_time=REFERENCE_STOP, output_interval=0.1,
                          input=read_csv(str(s.csv)), output=s.outputs)
    fmu.freeInstance()
    assert len(r) == len(reference.rows)
    worst = {}
    for o in s.outputs:
        exp, got = s.expected[o], r[o].astype(float)
        scale = np.max(np.abs(exp))
        err = np.max(np.abs(got - exp))
        worst[o] = err / scale if scale > 0 else err
        assert err <= TOL * scale, f"{comp}.{o}: max |fmpy - drape| = {err:.3e}, scale {scale:.3e}"
    # the measured worst ratio, for the docstring's claim (visible with pytest -rP)
    print(comp, max(worst.items(), key=lambda kv: kv[1]))


@pytest.mark.parametrize("comp", COMPONENTS)
def test_fmu_alone_on_drapes_time_grid_is_bit_identical(system, reference, comp, tmp_path):
    s = Setup(system, reference, comp, tmp_path)
    table = read_csv(str(s.csv))
    unzip = fmpy.extract(s.fmu, unzipdir=str(tmp_path / "unzip"))
    fmu = FMU2Slave(guid=s.md.guid, unzipDirectory=unzip,
                    modelIdentifier=s.md.coSimulation.modelIdentifier, instanceName=comp)
    fmu.instantiate()
    s.initialize(fmu)
    inputs = [n for n in table.dtype.names if n != "time"]
    vrs_in = [s.vars[n].valueReference for n in inputs]
    outs = [s.vars[o] for o in s.outputs]
    reals = [v.valueReference for v in outs if v.type == "Real"]
    ints = [v.valueReference for v in outs if v.type != "Real"]
    got = []

    def sample():
        values = dict(zip(reals, fmu.getReal(reals))) if reals else {}
        values.update(zip(ints, fmu.getInteger(ints)) if ints else {})
        got.append([values[v.valueReference] for v in outs])

    sample()
    clock = fmpy_master.Clock(0.0, 0.1)
    for k in range(len(table) - 1):
        if inputs:
            fmu.setReal(vrs_in, [float(table[n][k]) for n in inputs])
        fmu.doStep(clock.time(k), clock.span(1))
        sample()
    fmu.terminate()
    fmu.freeInstance()
    got = np.array(got, dtype=float)
    for j, o in enumerate(s.outputs):
        diff = np.nonzero(got[:, j] != s.expected[o])[0]
        assert len(diff) == 0, (f"{comp}.{o} differs first at row {diff[0]}: "
                                f"{got[diff[0], j]!r} vs drape {s.expected[o][diff[0]]!r}")


def test_reference_was_made_with_the_documented_settings(reference):
    assert reference.status == f"# status: completed ({REFERENCE_STOP * 10} steps)"
    assert len(reference.rows) == REFERENCE_STOP * 10 + 1
    assert REFERENCE_SET == ("planner.mode=smoothed",)
    assert reference.parameters()["planner.mode"] == "3"


def test_reference_csv_is_not_stale(reference, tmp_path):
    """Re-runs our master as regenerate.py does and compares with the committed CSV: the
    column names, every number (as text), the non-default parameters and the status line.
    FMU paths, GUIDs and hashes in the header are not compared (a rebuild that changes no
    number is not stale)."""
    fresh = regenerate.regenerate(tmp_path / "fresh.csv")
    hint = f"tests/reference/interop is stale: regenerate it with `{REGENERATE}`"
    assert fresh.names == reference.names, hint
    assert len(fresh.text_rows) == len(reference.text_rows), hint
    for k, (a, b) in enumerate(zip(reference.text_rows, fresh.text_rows)):
        if a != b:
            j = next(j for j, (x, y) in enumerate(zip(a, b)) if x != y)
            pytest.fail(f"{hint}\nfirst difference: row {k}, {reference.names[j]}: "
                        f"committed {a[j]}, now {b[j]}")
    params = [c for c in reference.comments if c.startswith(("# parameter", "# seed"))]
    fresh_params = [c for c in fresh.comments if c.startswith(("# parameter", "# seed"))]
    assert params == fresh_params, hint
    assert fresh.status == reference.status, hint
