"""The foreign test FMUs (tests/foreign/README.md: C FMUs that behave as other tools' exports
do) in fmpy 0.3.32 and in drape, compared column by column; the two SSP systems of
tests/foreign/systems in drape against masters written with fmpy's FMU2Slave, and the feedback
loop in libcosim.

`cargo xtask fmus` builds the FMUs into <DRAPE_FMU_DIR or target/fmus>/foreign. Every
comparison allows 1e-12 of the column's scale (max |value| over the reference, at least 1):
fmpy's simulate_fmu computes its communication points as n*h and its step sizes as their
differences (3*0.2 - 2*0.2 = 0.20000000000000007), drape t_k as the double nearest k*h and
passes h itself, so the numbers differ by a few ulps where time enters.

These tests assert what fmpy does, which is what these FMUs' exporters expect of a master.
"""
import math
import re
import shutil
import subprocess
import sys
import tempfile

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave, fmi2LastSuccessfulTime, fmi2Terminated
from fmpy.validation import validate_fmu

from conftest import ROOT

sys.path.insert(0, str(ROOT / "tests" / "examples"))
sys.path.insert(0, str(ROOT / "tests" / "reference" / "interop"))
import fmpy_master  # noqa: E402
from common import FMU_DIR, DrapeCsv, drape_binary  # noqa: E402

FOREIGN = FMU_DIR / "foreign"
SYSTEMS = ROOT / "tests" / "foreign" / "systems"
NAMES = ["Rollback", "Aliases", "NoInitialUnknowns", "EmptyInitialUnknowns", "Gain", "Stair",
         "Source"]
TOL = 1e-12


@pytest.fixture(scope="module")
def foreign():
    missing = [n for n in NAMES if not (FOREIGN / f"{n}.fmu").exists()]
    if missing:
        pytest.fail(f"no {', '.join(missing)} in {FOREIGN}: run `cargo xtask fmus` first")
    return FOREIGN


def fmu(name):
    return str(FOREIGN / f"{name}.fmu")


def drape(*args, cwd=None):
    """`drape <args>` (the binary of tests/reference/interop/common.py); the CompletedProcess."""
    cmd = [str(drape_binary()), *map(str, args)]
    return subprocess.run(cmd, cwd=cwd or ROOT, capture_output=True, text=True, timeout=300)


def drape_run(target, out, *args):
    """`drape run target -o out -q --fmu-dir <foreign> args...`, which must succeed; its CSV."""
    r = drape("run", target, "-o", out, "-q", "--fmu-dir", FOREIGN, *args)
    assert r.returncode == 0, f"drape run {target} {' '.join(map(str, args))} exited with " \
        f"{r.returncode}:\n{r.stderr}"
    return DrapeCsv(out)


def assert_match(names, rows, got, what):
    """Every column of the reference (names, rows: rows[k] = [t_k, ...]) equals drape's CSV
    `got` column by column, to TOL of the column's scale; the same rows."""
    ref = np.array(rows, dtype=float)
    assert got.names == names, f"{what}: drape's columns {got.names} != {names}"
    val = np.array(got.rows, dtype=float)
    assert val.shape == ref.shape, (f"{what}: drape has {len(got.rows)} rows (last t = "
                                    f"{got.rows[-1][0] if got.rows else None}), the reference "
                                    f"{len(rows)} (last t = {rows[-1][0]}); drape's status: "
                                    f"{got.status}")
    for j, name in enumerate(names):
        scale = max(1.0, float(np.abs(ref[:, j]).max()))
        err = np.abs(val[:, j] - ref[:, j])
        k = int(err.argmax())
        assert err[k] <= TOL * scale, (f"{what}: {name} differs by {err[k]:.3g} at t = "
                                       f"{ref[k, 0]!r}: drape {val[k, j]!r}, reference "
                                       f"{ref[k, j]!r} (scale {scale:.3g})")


def fmpy_table(result, component, names=None):
    """A simulate_fmu result as (drape column names, rows), columns in `names` order (default:
    the result's own, time first)."""
    names = names or [n for n in result.dtype.names if n != "time"]
    rows = [[float(r["time"])] + [float(r[n]) for n in names] for r in result]
    return ["time"] + [f"{component}.{n}" for n in names], rows


# ---- the FMUs themselves, in fmpy ---------------------------------------------------------

# What fmpy.validate_fmu reports: nothing, except for the two FMUs written without the
# InitialUnknowns FMI 2.0 section 2.2.8 requires (y, an output with initial="calculated").
# The empty element is also invalid against the FMI 2.0 schema (an InitialUnknowns element
# needs at least one Unknown), and that is what fmpy reports for it.
EXPECTED_PROBLEMS = {
    "NoInitialUnknowns": [re.escape("ModelStructure/InitialUnknowns does not contain the "
                                    "expected set of variables. Expected {y} but was {}.")],
    "EmptyInitialUnknowns": [r"ERROR \(line \d+, column \d+\): Element 'InitialUnknowns': "
                             r"Missing child element\(s\)\. Expected is \( Unknown \)\."],
}


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_validate_fmu(foreign, name):
    problems = validate_fmu(fmu(name))
    print(name, problems)
    expected = EXPECTED_PROBLEMS.get(name, [])
    assert len(problems) == len(expected), problems
    for p, e in zip(problems, expected):
        assert re.fullmatch(e, p), p


@pytest.mark.parametrize("name", NAMES)
def test_drape_check_accepts_each(foreign, name):
    r = drape("check", fmu(name))
    assert r.returncode == 0, r.stdout + r.stderr


def slave(name, instance="i"):
    md = fmpy.read_model_description(fmu(name), validate=False)
    unzip = fmpy.extract(fmu(name))
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=name,
                  instanceName=instance)
    return md, s, unzip


def initialized(name, start=0.0, values=()):
    md, s, unzip = slave(name)
    s.instantiate()
    s.setupExperiment(startTime=start)
    for vr, x in values:
        s.setReal([vr], [x])
    s.enterInitializationMode()
    s.exitInitializationMode()
    return s, unzip


def release(s, unzip):
    s.terminate()
    s.freeInstance()
    shutil.rmtree(unzip, ignore_errors=True)


@pytest.mark.parametrize("no_set_prior", [True, False])
def test_rollback_answers_the_rollback_flag(foreign, no_set_prior):
    """fmi2True: exact update, no state kept; fmi2False: explicit Euler, one more state kept
    per step, and no warning: a master passing fmi2False silently gets other numbers."""
    s, unzip = initialized("Rollback")
    x, u, h, t = 0.0, 1.0, 0.1, 0.0
    for k in range(1, 11):
        s.doStep(currentCommunicationPoint=t, communicationStepSize=h,
                 noSetFMUStatePriorToCurrentPoint=no_set_prior)
        t += h
        x = u + (x - u) * math.exp(-h) if no_set_prior else x + h * (u - x)
        assert s.getReal([1]) == [x]
        assert s.getInteger([0]) == [0 if no_set_prior else k]
    release(s, unzip)


def test_rollback_state_is_a_copy_and_instances_are_independent(foreign):
    s, unzip = initialized("Rollback")
    other, unzip2 = initialized("Rollback", values=[(0, -3.0)])
    s.doStep(0.0, 0.5, noSetFMUStatePriorToCurrentPoint=False)
    state = s.getFMUstate()
    before = (s.getReal([1]), s.getInteger([0]))
    s.doStep(0.5, 0.5, noSetFMUStatePriorToCurrentPoint=False)
    assert s.getInteger([0]) == [2]
    s.setFMUstate(state)
    assert (s.getReal([1]), s.getInteger([0])) == before
    s.freeFMUstate(state)
    other.doStep(0.0, 0.5)
    assert other.getReal([1]) == [-3.0 + 3.0 * math.exp(-0.5)]
    release(s, unzip)
    release(other, unzip2)


def test_a_wrong_guid_is_refused_with_a_log_message(foreign):
    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
    md = fmpy.read_model_description(fmu("Gain"))
    unzip = fmpy.extract(fmu("Gain"))
    messages = []
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda env, name, status, category, message:
                                       messages.append((status, message.decode())))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    wrong = "{00000000-0000-0000-0000-000000000000}"
    s = FMU2Slave(guid=wrong, unzipDirectory=unzip, modelIdentifier="Gain", instanceName="g")
    with pytest.raises(Exception, match="Failed to instantiate"):
        s.instantiate(callbacks=cb)
    assert messages == [(3, f"fmi2Instantiate: wrong GUID {wrong}, this binary of Gain is "
                            f"{md.guid}")], messages
    s.freeLibrary()
    shutil.rmtree(unzip, ignore_errors=True)


def test_unknown_value_references_and_calls_out_of_place_are_errors(foreign):
    s, unzip = initialized("Gain")
    for call in (lambda: s.getReal([6]), lambda: s.setReal([42], [1.0]),
                 lambda: s.getInteger([0]), lambda: s.getString([0]),
                 lambda: s.setReal([3], [1.0]),          # y is calculated: not settable
                 lambda: s.setReal([1], [2.0]),          # k is fixed: not while stepping
                 lambda: s.doStep(1.0, 0.1),             # not the FMU's time (0)
                 lambda: s.getFMUstate(),                # canGetAndSetFMUstate="false"
                 lambda: s.enterInitializationMode()):
        with pytest.raises(Exception, match="status 3"):
            call()
    assert s.getReal([3]) == [1.0]  # still usable: y = 0.5 * 0 + 1
    release(s, unzip)


def test_stair_terminates_at_9_and_answers_the_status_queries(foreign):
    s, unzip = initialized("Stair")
    t = 0.0
    for k in range(8):  # 0 -> 8: counter 9
        s.doStep(t, 1.0)
        t += 1.0
        assert s.getRealStatus(fmi2LastSuccessfulTime) == t
        assert s.getBooleanStatus(fmi2Terminated) is False
    assert s.getInteger([0]) == [9]
    with pytest.raises(Exception, match="status 2"):  # fmi2Discard
        s.doStep(8.0, 1.5)
    assert s.getBooleanStatus(fmi2Terminated) is True
    assert s.getRealStatus(fmi2LastSuccessfulTime) == 9.0
    assert s.getInteger([0]) == [10]  # getters work in state stepFailed
    release(s, unzip)


# ---- single FMUs: fmpy.simulate_fmu against drape run --------------------------------------

# (FMU, step, stop time, start values). simulate_fmu passes noSetFMUStatePriorToCurrentPoint
# = fmi2True, so Rollback's x is exact and kept stays 0 there.
CASES = [
    ("Rollback", 0.1, 5.0, {}),
    ("Rollback", 0.25, 5.0, {"u": -2.5, "x": 1.0}),
    ("Aliases", 0.1, 1.0, {"k": 3.0, "u": 1.5}),
    ("NoInitialUnknowns", 0.1, 10.0, {"u": 2.0, "b": -1.0}),
    ("EmptyInitialUnknowns", 0.1, 10.0, {"u": 2.0, "b": -1.0}),
    ("Stair", 0.2, 10.0, {}),
    ("Stair", 1.0, 10.0, {}),
    ("Gain", 0.1, 1.0, {"u": 2.0, "k": 3.0, "u_km": 4.0}),
    ("Source", 0.1, 10.0, {"amplitude": 1.5}),
]


def simulate(name, step, stop, start_values, output=None):
    # simulate_fmu's validate=True reads the model description against the FMI 2.0 schema,
    # which EmptyInitialUnknowns fails (see EXPECTED_PROBLEMS); it does not check the
    # ModelStructure, so NoInitialUnknowns runs validated.
    return fmpy.simulate_fmu(fmu(name), fmi_type="CoSimulation", stop_time=stop,
                             output_interval=step, start_values=dict(start_values),
                             output=output, validate=name != "EmptyInitialUnknowns")


@pytest.mark.parametrize("name,step,stop,start_values", CASES,
                         ids=[f"{c[0]}-h{c[1]}" + ("-set" if c[3] else "") for c in CASES])
def test_single_fmu_drape_equals_fmpy(foreign, tmp_path, name, step, stop, start_values):
    result = simulate(name, step, stop, start_values)
    names, rows = fmpy_table(result, name)
    sets = [a for k, v in start_values.items() for a in ("--set", f"{name}.{k}={v!r}")]
    got = drape_run(fmu(name), tmp_path / "out.csv", "--step", step, "--stop-time", stop,
                    "--columns", ",".join(names[1:]), *sets)
    assert_match(names, rows, got, f"{name}, step {step}")
    assert got.rows[-1][0] == rows[-1][0]  # the same end time, exactly


def test_simulate_fmu_refuses_empty_initial_unknowns_when_validating(foreign):
    with pytest.raises(Exception, match="Element 'InitialUnknowns': Missing child element"):
        fmpy.simulate_fmu(fmu("EmptyInitialUnknowns"), fmi_type="CoSimulation", stop_time=1,
                          output_interval=0.1)


def test_rollback_default_run_is_exact_with_nothing_kept(foreign, tmp_path):
    got = drape_run(fmu("Rollback"), tmp_path / "out.csv", "--step", 0.1, "--stop-time", 5)
    assert got.names == ["time", "Rollback.x", "Rollback.kept"]
    x = got.column("Rollback.x")
    assert set(got.column("Rollback.kept")) == {0.0}
    assert x[-1] == pytest.approx(1 - math.exp(-5), rel=1e-12, abs=0)
    assert got.status == "# status: completed (50 steps)"


@pytest.mark.parametrize("step,rows", [(0.2, 46), (1.0, 10)])
def test_stair_ends_at_9_with_counter_10_in_fmpy_and_drape(foreign, tmp_path, step, rows):
    """fmpy's simulate_fmu (0.3.32, simulateCS): on fmi2Discard it asks
    fmi2GetBooleanStatus(fmi2Terminated); when true it records one more row at
    fmi2GetRealStatus(fmi2LastSuccessfulTime) and stops. So its last row is t = 9,
    counter = 10, also with step 0.2, where the refused step 8.8 -> 9 ends at the event."""
    result = simulate("Stair", step, 10.0, {})
    assert len(result) == rows
    assert (float(result["time"][-1]), int(result["counter"][-1])) == (9.0, 10)
    assert int(result["counter"][-2]) == 9
    got = drape_run(fmu("Stair"), tmp_path / "out.csv", "--step", step, "--stop-time", 10)
    assert got.rows[-1] == [9.0, 10.0], (got.rows[-3:], got.status)
    assert len(got.rows) == rows
    assert got.status.startswith("# status: terminated by Stair at t = 9"), got.status


def test_aliases_columns_by_alias_name(foreign, tmp_path):
    """A local alias can be recorded by name (fmpy's output=[...]) and equals its output."""
    result = simulate("Aliases", 0.1, 1.0, {"k": 3.0, "u": 1.5}, output=["gain.y", "y", "n"])
    names, rows = fmpy_table(result, "Aliases", ["gain.y", "y", "n"])
    got = drape_run(fmu("Aliases"), tmp_path / "out.csv", "--step", 0.1, "--stop-time", 1,
                    "--set", "Aliases.k=3", "--set", "Aliases.u=1.5",
                    "--columns", "Aliases.gain.y,Aliases.y,Aliases.n")
    assert_match(names, rows, got, "Aliases by alias name")
    assert got.column("Aliases.gain.y") == got.column("Aliases.y") == [4.5] * 11
    assert got.column("Aliases.n") == list(map(float, range(11)))


def test_aliases_default_columns_are_the_outputs_once(foreign, tmp_path):
    result = simulate("Aliases", 0.1, 1.0, {"k": 3.0, "u": 1.5})
    assert list(result.dtype.names) == ["time", "y", "n"]  # aliases (locals) not recorded
    got = drape_run(fmu("Aliases"), tmp_path / "out.csv", "--step", 0.1, "--stop-time", 1,
                    "--set", "Aliases.k=3", "--set", "Aliases.u=1.5")
    assert got.names == ["time", "Aliases.y", "Aliases.n"]


def test_fmpy_cannot_set_an_alias_with_initial_calculated(foreign):
    """gain.k shares k's value reference, but has initial="calculated": fmpy's simulate_fmu
    does not set it (settable_in_instantiated) and its validation refuses the start value."""
    with pytest.raises(Exception, match="could not be set: gain.k"):
        simulate("Aliases", 0.1, 1.0, {"gain.k": 3.0})


def test_initial_unknowns_variants_run_alike_in_drape(foreign, tmp_path):
    a = drape_run(fmu("NoInitialUnknowns"), tmp_path / "no.csv", "--stop-time", 10,
                  "--set", "NoInitialUnknowns.u=2")
    b = drape_run(fmu("EmptyInitialUnknowns"), tmp_path / "empty.csv", "--stop-time", 10,
                  "--set", "EmptyInitialUnknowns.u=2")
    assert a.rows == b.rows and len(a.rows) == 101
    assert a.rows[0] == [0.0, 7.0, 0.0]  # y = 3 u + b at t_0


# ---- systems --------------------------------------------------------------------------------


def jacobi_loop(ssd, init="sequential", step_sizes="exact"):
    """A Jacobi master over fmpy's FMU2Slave for the systems of tests/foreign/systems (inline
    parameter sets, Real connections); returns (column names, rows), rows[k] = [t_k, outputs].

    init="sequential" is drape's documented initialization: one component at a time in its
    order, its connected inputs from the components already initialized; the order is the
    topological one with a cycle entered at its first-declared component (in feedback_loop:
    a with u at its start value, then b with u = a's initial y). init="libcosim" is libcosim
    0.11.2's, measured on feedback_loop: all components in initialization mode with their start
    values, then as many passes as there are components, each setting every connected input
    from the outputs of the previous pass. step_sizes as in fmpy_master.run.
    """
    system = fmpy_master.SystemFile(ssd, [FOREIGN])
    clock = fmpy_master.Clock(system.start, system.step)
    ticks = round((system.stop - system.start) / system.step)
    work = tempfile.mkdtemp(prefix="foreign_jacobi_")
    try:
        comps = {n: fmpy_master.Component(n, p, work) for n, p in system.components}
        for a, av, b, bv, _ in system.connections:
            comps[b].inputs.append((bv, a, av, False))
        declared = [comps[n] for n, _ in system.components]
        names = ["time"] + [f"{c.name}.{v.name}" for c in declared for v in c.outputs]

        def row(k):
            return [clock.time(k)] + [c.values[v.name] for c in declared for v in c.outputs]

        def inputs(c, ready=lambda src: True):
            return [(iv, comps[src].values[sv]) for iv, src, sv, _ in c.inputs if ready(src)]

        for c in declared:
            c.fmu.instantiate()
        for c in declared:
            c.fmu.setupExperiment(startTime=system.start, stopTime=system.stop)
        for c in declared:
            c.set([(n, c.parse(n, text)) for n, _, text in system.bindings[c.name]])
        if init == "sequential":
            done = set()
            for c in declared_order(system, comps):
                c.fmu.enterInitializationMode()
                c.set(inputs(c, lambda src: src in done))
                c.fmu.exitInitializationMode()
                c.read_outputs()
                done.add(c.name)
        else:
            for c in declared:
                c.fmu.enterInitializationMode()
                c.read_outputs()
            for _ in declared:
                frozen = {c.name: inputs(c) for c in declared}
                for c in declared:
                    c.set(frozen[c.name])
                for c in declared:
                    c.read_outputs()
            for c in declared:
                c.fmu.exitInitializationMode()
                c.read_outputs()
        rows = [row(0)]
        for k in range(ticks):
            t = clock.time(k)
            h = clock.time(k + 1) - t if step_sizes == "difference" else clock.span(1)
            frozen = {c.name: inputs(c) for c in declared}
            for c in declared:
                c.set(frozen[c.name])
                c.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            for c in declared:
                c.read_outputs()
            rows.append(row(k + 1))
        for c in declared:
            c.fmu.terminate()
            c.fmu.freeInstance()
        return names, rows
    finally:
        shutil.rmtree(work, ignore_errors=True)


def declared_order(system, comps):
    """Topological order of the connections, ties by declaration order, a cycle entered at
    its first-declared component."""
    names = [n for n, _ in system.components]
    preds = {n: {a for a, _, b, _, _ in system.connections if b == n} for n in names}
    order, done = [], set()
    while len(order) < len(names):
        left = [n for n in names if n not in done]
        ready = [n for n in left if preds[n] <= done]
        n = (ready or left)[0]
        order.append(comps[n])
        done.add(n)
    return order


FEEDBACK = SYSTEMS / "feedback_loop.ssd"
INITIAL = SYSTEMS / "initial_unknowns.ssd"


def test_feedback_loop_drape_jacobi_equals_fmpy_jacobi(foreign, tmp_path):
    names, rows = jacobi_loop(FEEDBACK)
    assert len(rows) == 101 and rows[-1][0] == 10.0
    # the loop's fixed point, reached at 1e-12 long before t = 10 (gain 0.4 every two steps)
    j = names.index
    assert rows[-1][j("a.y")] == pytest.approx(10 / 7, rel=1e-14)
    assert rows[-1][j("b.y")] == pytest.approx(6 / 7, rel=1e-14)
    got = drape_run(FEEDBACK, tmp_path / "jacobi.csv", "--jacobi")
    assert_match(names, rows, got, "feedback_loop --jacobi")
    assert got.rows[:3] == [[0.0, 1.0, 0.0, 1.2, 0.0], [0.1, 1.6, 0.0, 1.2, 0.0],
                            [0.2, 1.6, 0.0, 0.7199999999999998, 0.0]]


def test_feedback_loop_is_an_algebraic_loop_under_gauss_seidel(foreign, tmp_path):
    r = drape("run", FEEDBACK, "-o", tmp_path / "gs.csv", "-q", "--fmu-dir", FOREIGN)
    assert r.returncode == 1, r.stderr
    assert "algebraic loop" in r.stderr, r.stderr


def test_initial_unknowns_system_drape_equals_fmpy_master(foreign, tmp_path):
    """sink (NoInitialUnknowns) declares no InitialUnknowns; its t_0 row must still be computed
    from source's initial y (2 sin(0.5) at the start time 0.5), as fmpy_master.py does."""
    for jacobi in (False, True):
        names, rows = fmpy_master.run(INITIAL, jacobi=jacobi, fmu_dirs=[FOREIGN])
        t0, y0, sink_y0, s0 = rows[0]
        assert names == ["time", "source.y", "sink.y", "sink.s"]
        assert (t0, y0, sink_y0, s0) == (0.5, 2 * math.sin(0.5), 3 * (2 * math.sin(0.5)) + 1, 0)
        assert len(rows) == 101 and rows[-1][0] == 5.5  # the 0.05 s step of the annotation
        args = ["--jacobi"] if jacobi else []
        got = drape_run(INITIAL, tmp_path / f"iu{jacobi}.csv", *args)
        assert_match(names, rows, got, f"initial_unknowns.ssd (jacobi={jacobi})")


# ---- libcosim -------------------------------------------------------------------------------

RUNNER = ROOT / "tests" / "examples" / "libcosim_run.py"


@pytest.fixture(scope="module")
def libcosim(foreign, tmp_path_factory):
    pytest.importorskip("libcosimpy", reason="libcosimpy (pinned in tests/requirements.txt) "
                        "is not installed")
    import make_ssp
    d = tmp_path_factory.mktemp("foreign_libcosim")
    ssp = make_ssp.pack(FEEDBACK, d / "feedback_loop.ssp", [FOREIGN])
    r = subprocess.run([sys.executable, str(RUNNER), str(ssp), str(d / "lc.csv"),
                        "--stop-time", "10", "--order", "a,b"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    return DrapeCsv(d / "lc.csv")


def test_libcosim_runs_the_feedback_loop_as_a_jacobi_master(libcosim):
    """libcosim (no t_0 row) = the fmpy Jacobi loop with libcosim's initialization and step
    sizes t_k+1 - t_k (its time is whole nanoseconds), to TOL."""
    names, rows = jacobi_loop(FEEDBACK, init="libcosim", step_sizes="difference")
    assert libcosim.names == names
    assert_match(names, rows[1:], libcosim, "libcosim feedback_loop")


def test_libcosim_agrees_with_drape_jacobi_once_the_initializations_are_forgotten(
        libcosim, tmp_path):
    """drape --jacobi and libcosim are both Jacobi masters, but they initialize an algebraic
    loop differently: drape a, then b from a (a.y, b.y at t_0: 1, 1.2); libcosim two passes
    over both (1.6, 0.4). The difference d = drape - libcosim then follows the loop exactly,
    d(a.y)_k+1 = 0.5 d(b.y)_k and d(b.y)_k+1 = -0.8 d(a.y)_k (k and the crosswise gains of
    feedback_loop.ssd), shrinking by 0.4 every two steps: the rows agree to TOL of scale from
    about t = 6 on, and before that differ by exactly what the two initializations give."""
    drape_csv = drape_run(FEEDBACK, tmp_path / "jacobi.csv", "--jacobi")
    names = drape_csv.names
    assert libcosim.names == names == ["time", "a.y", "a.y_km", "b.y", "b.y_km"]
    a = np.array(drape_csv.rows[1:])
    b = np.array(libcosim.rows)
    assert a.shape == b.shape and np.array_equal(a[:, 0], b[:, 0])
    ay, by = names.index("a.y"), names.index("b.y")
    scale = np.maximum(1.0, np.abs(b).max(axis=0))
    d = a - b
    assert abs(d[0, ay]) > 0.1 and abs(d[0, by]) > 0.1  # the initializations differ
    for k in range(len(d) - 1):
        assert abs(d[k + 1, ay] - 0.5 * d[k, by]) <= TOL * scale[ay], k
        assert abs(d[k + 1, by] + 0.8 * d[k, ay]) <= TOL * scale[by], k
    within = np.all(np.abs(d) <= TOL * scale, axis=1)
    agree = next(k for k in range(len(d)) if within[k:].all())
    assert a[agree, 0] <= 7.0, a[agree, 0]
    print("drape --jacobi and libcosim agree to TOL of scale from t =", a[agree, 0],
          "; first row difference:", d[0].tolist())
