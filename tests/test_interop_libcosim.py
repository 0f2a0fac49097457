"""The SSP system in libcosim (libcosimpy from PyPI, pinned in tests/requirements.txt) against
our master in Jacobi mode (`drape run --jacobi`): libcosim's fixed-step algorithm is a Jacobi
master (every component steps on the values transferred at the end of the previous step).

libcosim is run in a subprocess (tests/examples/libcosim_run.py): on unsupported SSP content
it aborts the whole process (C++ `terminate`), which must not kill pytest.

What libcosimpy 0.0.6 (libcosim 0.11.2) does with the shipped systems/auv_survey.ssd:

1. It aborts on the unchanged file: `ssp_parser.cpp:42: Internal error: Don't know how to
   handle Enumeration type!` for the planner's `<ssd:Connector name="mode">` declared
   `<ssc:Enumeration name="PlannerMode"/>` (and, once that connector is removed,
   `ssp_parser.cpp:69: Internal error` for the `<ssv:Enumeration value="constant_depth"/>`
   parameter). test_shipped_ssd_runs_unchanged_in_libcosim is a strict xfail for that reason.
2. It ignores every FMI 2.0 Enumeration variable ("FMI 2.0 Enumeration variable type not
   supported, variable with name mode will be ignored"): planner.mode cannot be set at all
   (not even as `<ssv:Integer value="1"/>`: "No such variable: planner:mode"), so in libcosim
   the Planner always runs at its start value, mode = smoothed, not the default survey's
   constant_depth. The comparison below therefore uses the SSD minus the binding and the
   enumeration connector (tests/examples/make_ssp.py --libcosim), and drape with `--set planner.mode=smoothed`.
3. Initialization: libcosim iterates the components N = 4 times in initialization mode,
   transferring every connection, the cycle included, so the Vehicle initializes with
   tau = the controller's initial output; drape initializes in stepping order and the delayed
   vehicle.tau keeps its start value (0). The only visible consequence: the Vehicle's z_ddot
   at t_0 differs by that tau (3.6e-4 m/s^2), which the SensorSuite reads during the first
   step: sensors.true_viga at t_1 differs (measured 5.1e-4 m/s^2 = 51 mGal); libcosimpy does
   not expose the t_0 row itself. Running drape with `--set vehicle.tau=<controller.tau at
   t_0>` gives libcosim's initialization.
4. Step sizes: libcosim keeps time in integer nanoseconds and passes
   communicationStepSize = double(t_k+1) - double(t_k) (0.10000000000000003 at t_2), drape
   passes 0.1. That rounding is the only remaining difference: measured over 3000 steps, at
   most 4.0e-12 of the column's scale (vehicle.theta_ddot; 6.1e-12 m on altitude), TOL = 1e-10
   of scale below; tests/examples/fmpy_master.py with step_sizes="difference"
   and libcosim's initialization reproduces libcosim bit for bit.
"""
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from conftest import ROOT

pytest.importorskip("libcosimpy", reason="libcosimpy is not installed: PyPI has wheels only "
                    "for CPython 3.x manylinux_2_28 x86_64 / win_amd64 (libcosimpy==0.0.6)")

sys.path.insert(0, str(ROOT / "tests" / "examples"))
sys.path.insert(0, str(ROOT / "tests" / "reference" / "interop"))
import fmpy_master  # noqa: E402
from common import FMU_DIR, SSD, DrapeCsv, run_drape, ssp_archive  # noqa: E402

STOP = 300
TOL = 1e-10
ORDER = "vehicle,sensors,controller,planner"
RUNNER = ROOT / "tests" / "examples" / "libcosim_run.py"
KNOWN_ABORT = "Don't know how to handle Enumeration type"


class LibcosimRefusesEnumeration(Exception):
    pass


def run_libcosim(system, out):
    r = subprocess.run([sys.executable, str(RUNNER), str(system), str(out),
                        "--stop-time", str(STOP), "--order", ORDER],
                       capture_output=True, text=True, timeout=300)
    return r


def read(path):
    return DrapeCsv(path)


@pytest.fixture(scope="module")
def runs(fmu_dir, tmp_path_factory):
    d = tmp_path_factory.mktemp("libcosim")
    ssp = ssp_archive(d / "auv_survey_libcosim.ssp", libcosim=True)
    with zipfile.ZipFile(ssp) as z:
        ssd = z.read("SystemStructure.ssd").decode()
    assert "Enumeration value=" not in ssd and '<ssd:Connector name="mode"' not in ssd
    lc = run_libcosim(ssp, d / "libcosim.csv")
    assert lc.returncode == 0, (lc.stdout + lc.stderr)[-3000:]
    run_drape(SSD, d / "jacobi.csv", STOP, ["planner.mode=smoothed"], jacobi=True)
    jac = read(d / "jacobi.csv")
    tau0 = jac.rows[0][jac.names.index("controller.tau")]
    run_drape(SSD, d / "jacobi_tau0.csv", STOP, ["planner.mode=smoothed", f"vehicle.tau={tau0!r}"],
              jacobi=True)
    return {"libcosim": read(d / "libcosim.csv"), "log": lc.stdout + lc.stderr, "jacobi": jac,
            "jacobi_tau0": read(d / "jacobi_tau0.csv"), "tau0": tau0}


def scaled_errors(ref, other):
    """Per column: max |other - ref| / max |ref| over rows 1..N (libcosim has no t_0 row)."""
    a = np.array(ref.rows[1:])
    b = np.array(other.rows)
    assert a.shape == b.shape
    err = np.abs(a - b).max(axis=0)
    scale = np.abs(a).max(axis=0)
    return {n: (e / s if s > 0 else e) for n, e, s in zip(ref.names, err, scale)}, a, b


@pytest.mark.xfail(strict=True, raises=LibcosimRefusesEnumeration,
                   reason="libcosim 0.11.2 aborts on <ssc:Enumeration> connectors and "
                          "<ssv:Enumeration> parameters (ssp_parser.cpp:42/69); "
                          "systems/auv_survey.ssd declares planner.mode that way")
def test_shipped_ssd_runs_unchanged_in_libcosim(fmu_dir, tmp_path):
    r = run_libcosim(SSD, tmp_path / "out.csv")
    log = r.stdout + r.stderr
    if r.returncode != 0 and KNOWN_ABORT in log:
        raise LibcosimRefusesEnumeration(next(x for x in log.splitlines() if KNOWN_ABORT in x))
    assert r.returncode == 0, log[-3000:]
    assert len(read(tmp_path / "out.csv").rows) == STOP * 10


def test_libcosim_ignores_enumeration_variables(runs):
    for var in ("mode", "envelope_source", "gravimeter_sampling"):
        assert (f"FMI 2.0 Enumeration variable type not supported, variable with name {var} "
                "will be ignored") in runs["log"]


def test_libcosim_agrees_with_drape_jacobi_except_the_initial_tau(runs):
    lc, jac = runs["libcosim"], runs["jacobi"]
    assert lc.names == jac.names and len(lc.rows) == STOP * 10
    errors, a, b = scaled_errors(jac, lc)
    assert np.array_equal(a[:, 0], b[:, 0])  # same communication points
    viga = jac.names.index("sensors.true_viga")
    # the one place the initialization shows: the first step's true_viga
    first = abs(a[0, viga] - b[0, viga])
    assert 1e-5 < first < 1e-3, first
    assert np.abs(a[1:, viga] - b[1:, viga]).max() <= TOL * np.abs(a[:, viga]).max()
    del errors["sensors.true_viga"]
    worst = max(errors.items(), key=lambda kv: kv[1])
    assert worst[1] <= TOL, worst
    print("worst scaled |libcosim - drape --jacobi|:", worst, "true_viga at t_1:", first)


def test_with_libcosims_initialization_drape_agrees_everywhere(runs):
    lc, jac0 = runs["libcosim"], runs["jacobi_tau0"]
    errors, a, b = scaled_errors(jac0, lc)
    worst = max(errors.items(), key=lambda kv: kv[1])
    assert worst[1] <= TOL, worst
    # the first two steps are bit-identical (step-size rounding needs a few steps to show)
    assert np.array_equal(a[:2], b[:2])


def test_libcosim_is_jacobi_with_its_own_step_sizes_bit_for_bit(runs):
    names, rows = fmpy_master.run(SSD, STOP, ["planner.mode=smoothed",
                                              f"vehicle.tau={runs['tau0']!r}"],
                                  jacobi=True, fmu_dirs=[FMU_DIR], step_sizes="difference")
    lc = runs["libcosim"]
    assert names == lc.names
    got = np.array(rows[1:])
    exp = np.array(lc.rows)
    bad = np.argwhere(got != exp)
    assert len(bad) == 0, (f"first difference at t = {exp[bad[0][0], 0]}, "
                           f"{names[bad[0][1]]}: fmpy {got[tuple(bad[0])]!r} vs libcosim "
                           f"{exp[tuple(bad[0])]!r}")
