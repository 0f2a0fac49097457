"""The shipped SSP system in libcosim (libcosimpy from PyPI, pinned in tests/requirements.txt)
against our master in Jacobi mode (`drape run --jacobi`): libcosim's fixed-step algorithm is a
Jacobi master (every component steps on the values transferred at the end of the previous step).

libcosim is run in a subprocess (tests/examples/libcosim_run.py): on unsupported SSP content
it aborts the whole process (C++ `terminate`), which must not kill pytest.

What libcosimpy 0.0.6 (libcosim 0.11.2) does with systems/auv_survey.ssd:

1. It runs the file unchanged. It would abort on an `<ssc:Enumeration>` connector
   (`ssp_parser.cpp:42: Internal error: Don't know how to handle Enumeration type!`) and on an
   `<ssv:Enumeration>` parameter value (`ssp_parser.cpp:69: Internal error`), so the shipped
   file has neither and no `ssd:Enumerations`: its default survey (constant depth) is the
   Planner's start value mode = constant_depth (docs/planner.md, "Default mode"). The runs
   below use the file packed by tests/examples/make_ssp.py, which only rewrites `source` (so
   that $DRAPE_FMU_DIR is honoured); test_bare_shipped_ssd_runs_in_libcosim_like_the_archive
   runs the bare .ssd too when its relative sources are the FMUs under test.
2. It ignores every FMI 2.0 Enumeration variable ("FMI 2.0 Enumeration variable type not
   supported, variable with name mode will be ignored"): planner.mode cannot be set in
   libcosim at all, so only the default survey (the start value) runs there. drape runs it
   with the same start value: no `--set` is needed for the comparison.
3. Initialization: libcosim iterates the components N = 4 times in initialization mode,
   transferring every connection, the cycle included, so the Vehicle initializes with
   tau = the controller's initial output (0.25 m/s^2: the controller saturates at tau_max,
   the vehicle starting 30 m above the 1930 m goal); drape initializes in stepping order and
   the delayed vehicle.tau keeps its start value (0). The only visible consequence: the
   Vehicle's z_ddot at t_0 differs by that tau, which the SensorSuite reads during the first
   step: sensors.true_viga at t_1 differs by 0.354 m/s^2 (measured), 1.416 tau: the lever arm
   adds J1 theta_ddot (docs/sensor-suite.md; with lever_x = lever_z = 0 the difference is
   exactly tau); libcosimpy does not expose the t_0 row itself. Running drape with
   `--set vehicle.tau=<controller.tau at t_0>` gives libcosim's initialization.
4. Step sizes: libcosim keeps time in integer nanoseconds and passes
   communicationStepSize = double(t_k+1) - double(t_k) (0.10000000000000003 at t_2), drape
   passes 0.1. That rounding is the only remaining difference: measured over 3000 steps, at
   most 5.2e-14 of the column's scale (sensors.altitude: 6.1e-12 m), TOL = 1e-12 of scale
   below; tests/examples/fmpy_master.py with step_sizes="difference" and libcosim's
   initialization reproduces libcosim bit for bit.
"""
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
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
TOL = 1e-12
ORDER = "vehicle,sensors,controller,planner"
RUNNER = ROOT / "tests" / "examples" / "libcosim_run.py"
SOURCE = re.compile(r'(<ssd:Component\b[^>]*\bsource=")([^"]+)(")')


def run_libcosim(system, out):
    return subprocess.run([sys.executable, str(RUNNER), str(system), str(out),
                           "--stop-time", str(STOP), "--order", ORDER],
                          capture_output=True, text=True, timeout=300)


def read(path):
    return DrapeCsv(path)


@pytest.fixture(scope="module")
def runs(fmu_dir, tmp_path_factory):
    d = tmp_path_factory.mktemp("libcosim")
    ssp = ssp_archive(d / "auv_survey.ssp")
    lc = run_libcosim(ssp, d / "libcosim.csv")
    assert lc.returncode == 0, (lc.stdout + lc.stderr)[-3000:]
    run_drape(SSD, d / "jacobi.csv", STOP, jacobi=True)
    jac = read(d / "jacobi.csv")
    tau0 = jac.rows[0][jac.names.index("controller.tau")]
    run_drape(SSD, d / "jacobi_tau0.csv", STOP, [f"vehicle.tau={tau0!r}"], jacobi=True)
    return {"ssp": ssp, "libcosim": read(d / "libcosim.csv"), "log": lc.stdout + lc.stderr,
            "jacobi": jac, "jacobi_tau0": read(d / "jacobi_tau0.csv"), "tau0": tau0}


def scaled_errors(ref, other):
    """Per column: max |other - ref| / max |ref| over rows 1..N (libcosim has no t_0 row)."""
    a = np.array(ref.rows[1:])
    b = np.array(other.rows)
    assert a.shape == b.shape
    err = np.abs(a - b).max(axis=0)
    scale = np.abs(a).max(axis=0)
    return {n: (e / s if s > 0 else e) for n, e, s in zip(ref.names, err, scale)}, a, b


def test_shipped_ssd_has_nothing_libcosim_refuses():
    root = ET.parse(SSD).getroot()
    tags = {el.tag.rsplit("}", 1)[-1] for el in root.iter()}
    assert "Enumeration" not in tags and "Enumerations" not in tags, tags
    assert root.find(".//{*}ParameterBindings") is None


def test_shipped_ssd_runs_unchanged_in_libcosim(runs):
    with zipfile.ZipFile(runs["ssp"]) as z:
        packed = z.read("SystemStructure.ssd").decode()
    # the archive is the shipped file with only the `source` paths rewritten
    assert SOURCE.sub(r"\1\3", packed) == SOURCE.sub(r"\1\3", SSD.read_text())
    assert "Internal error" not in runs["log"]
    lc = runs["libcosim"]
    assert len(lc.rows) == STOP * 10
    assert lc.rows[-1][0] == STOP


def test_bare_shipped_ssd_runs_in_libcosim_like_the_archive(runs, tmp_path):
    """The .ssd itself, with its relative sources, when they are the FMUs under test."""
    lc = runs["libcosim"]
    sources = [SSD.parent / m[1] for m in SOURCE.findall(SSD.read_text())]
    if not all(p.exists() and (FMU_DIR / p.name).exists() and os.path.samefile(p, FMU_DIR / p.name)
               for p in sources):
        pytest.skip(f"the .ssd's sources are not the FMUs in {FMU_DIR}: archive run only")
    r = run_libcosim(SSD, tmp_path / "bare.csv")
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    assert (tmp_path / "bare.csv").read_bytes() == lc.path.read_bytes()


def test_libcosim_ignores_enumeration_variables_so_the_planner_runs_its_start_value(runs):
    for var in ("mode", "envelope_source", "gravimeter_sampling"):
        assert (f"FMI 2.0 Enumeration variable type not supported, variable with name {var} "
                "will be ignored") in runs["log"]
    jac = runs["jacobi"]
    assert "# parameter planner.mode: 1 (constant_depth) [start value]" in jac.comments
    z_goal = runs["libcosim"].column("planner.z_goal")
    assert z_goal == jac.column("planner.z_goal")[1:]
    assert len(set(z_goal)) == 1  # constant depth


def test_libcosim_agrees_with_drape_jacobi_except_the_initial_tau(runs):
    lc, jac, tau0 = runs["libcosim"], runs["jacobi"], runs["tau0"]
    assert lc.names == jac.names and len(lc.rows) == STOP * 10
    assert tau0 != 0.0  # else the initializations would not differ
    errors, a, b = scaled_errors(jac, lc)
    assert np.array_equal(a[:, 0], b[:, 0])  # same communication points
    viga = jac.names.index("sensors.true_viga")
    # the one place the initialization shows: the first step's true_viga, by the t_0 tau
    # times the lever-arm factor (1.416 measured)
    first = abs(a[0, viga] - b[0, viga])
    assert abs(tau0) < first < 2 * abs(tau0), (first, tau0)
    assert np.abs(a[1:, viga] - b[1:, viga]).max() <= TOL * np.abs(a[:, viga]).max()
    del errors["sensors.true_viga"]
    worst = max(errors.items(), key=lambda kv: kv[1])
    assert worst[1] <= TOL, worst
    print("worst scaled |libcosim - drape --jacobi|:", worst, "true_viga at t_1:", first,
          "tau at t_0:", tau0)


def test_with_libcosims_initialization_drape_agrees_everywhere(runs):
    lc, jac0 = runs["libcosim"], runs["jacobi_tau0"]
    errors, a, b = scaled_errors(jac0, lc)
    worst = max(errors.items(), key=lambda kv: kv[1])
    assert worst[1] <= TOL, worst
    # the first two steps are bit-identical (step-size rounding needs a few steps to show)
    assert np.array_equal(a[:2], b[:2])
    # and the rounding does show: the two masters are not identical
    assert not np.array_equal(a, b)
    print("worst scaled |libcosim - drape --jacobi, libcosim's init|:", worst)


def test_libcosim_is_jacobi_with_its_own_step_sizes_bit_for_bit(runs):
    names, rows = fmpy_master.run(SSD, STOP, [f"vehicle.tau={runs['tau0']!r}"],
                                  jacobi=True, fmu_dirs=[FMU_DIR], step_sizes="difference")
    lc = runs["libcosim"]
    assert names == lc.names
    got = np.array(rows[1:])
    exp = np.array(lc.rows)
    bad = np.argwhere(got != exp)
    assert len(bad) == 0, (f"first difference at t = {exp[bad[0][0], 0]}, "
                           f"{names[bad[0][1]]}: fmpy {got[tuple(bad[0])]!r} vs libcosim "
                           f"{exp[tuple(bad[0])]!r}")
