"""tests/examples/fmpy_master.py with FMI 3.0 components (fmpy's FMU3Slave): the system of four
FMI 3.0 FMUs (systems/auv_survey_fmi3.ssd) and the mixed one (an FMI 3.0 Vehicle beside three
FMI 2.0 FMUs, systems/auv_survey_mixed.ssd) must each reproduce `drape run` of the same system
bit for bit, every column at every step, over the FMI 2.0 test's run (STOP s) and cases.
"""
import pytest
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from conftest import ROOT
from test_interop_master import CASES, STOP, first_difference
import fmpy_master  # noqa: E402  (tests/examples, put on sys.path by test_interop_master)
from common import FMU_DIR, DrapeCsv, run_drape  # noqa: E402

SYSTEMS = {
    "fmi3": (ROOT / "systems" / "auv_survey_fmi3.ssd",
             {"vehicle", "sensors", "controller", "planner"}),
    "mixed": (ROOT / "systems" / "auv_survey_mixed.ssd", {"vehicle"}),
}


@pytest.fixture(scope="module")
def drape_runs(fmu_dir, tmp_path_factory):
    out = {}
    d = tmp_path_factory.mktemp("drape_fmi3")
    for system, (ssd, _) in SYSTEMS.items():
        for case, (sets, jacobi) in CASES.items():
            path = d / f"{system}-{case}.csv"
            run_drape(ssd, path, STOP, sets, jacobi)
            out[system, case] = DrapeCsv(path)
    return out


@pytest.mark.parametrize("system", list(SYSTEMS))
def test_components_are_driven_through_their_own_fmi_version(fmu_dir, tmp_path, system):
    ssd, fmi3 = SYSTEMS[system]
    sf = fmpy_master.SystemFile(ssd, [FMU_DIR])
    for name, path in sf.components:
        c = fmpy_master.Component(name, path, tmp_path)
        want = FMU3Slave if name in fmi3 else FMU2Slave
        assert type(c.fmu) is want, (name, path)
        assert c.md.fmiVersion == ("3.0" if name in fmi3 else "2.0")
    # FMI 3.0 numbers value references across types: the Int32 output is not FMI 2.0's.
    ctrl = dict(sf.components)["controller"]
    ref3 = fmpy_master.Component("c3", FMU_DIR / "fmi3" / "EstimatorController.fmu", tmp_path)
    ref2 = fmpy_master.Component("c2", FMU_DIR / "EstimatorController.fmu", tmp_path)
    assert (ref3.vars["saturated_commands"].valueReference
            != ref2.vars["saturated_commands"].valueReference)
    assert ("fmi3" in ctrl.parts) == ("controller" in fmi3)


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("system", list(SYSTEMS))
def test_fmpy_master_reproduces_drape_bit_for_bit(drape_runs, system, case):
    ssd, _ = SYSTEMS[system]
    sets, jacobi = CASES[case]
    ref = drape_runs[system, case]
    assert ref.status == f"# status: completed ({STOP * 10} steps)"
    names, rows = fmpy_master.run(ssd, STOP, sets, jacobi, [FMU_DIR])
    assert names == ref.names
    assert len(rows) == len(ref.rows) == STOP * 10 + 1
    assert first_difference(names, ref.rows, rows) is None, first_difference(names, ref.rows, rows)
