"""The FMI 3.0 build (target/fmus/fmi3/<Id>.fmu, the same library and table as the FMI 2.0
FMU): fmpy validates it, and fmpy's simulation of it equals the FMI 2.0 one bit for bit."""
import numpy as np
import fmpy
from fmpy.validation import validate_fmu

from conftest import EXPECTED_FMUS, FMU_DIR, fmu_path

STEP = 0.1


def fmi3_path(name):
    return str(FMU_DIR / "fmi3" / f"{name}.fmu")


# (start values, input signal) per FMU: defaults, plus cases that leave the defaults
# (another planner mode, a non-zero thrust ramp, a pass-through value).
CASES = {
    "Vehicle": [({}, None), ({"tau": 0.05}, None), ({}, "ramp")],
    "SensorSuite": [({}, None), ({"z": 1850.0, "z_dot": 0.3}, None)],
    "EstimatorController": [({}, None), ({"z_goal": 1890.0}, None)],
    "Planner": [({}, None), ({"mode": 3}, None), ({"mode": 2}, None)],
    "PassThrough": [({"u": 1.5}, None)],
}


def test_every_fmi3_fmu_validates(fmu_dir):
    for name in EXPECTED_FMUS:
        md = fmpy.read_model_description(fmi3_path(name))
        assert md.fmiVersion == "3.0" and md.coSimulation.modelIdentifier == name
        assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
        problems = validate_fmu(fmi3_path(name))
        assert problems == [], f"{name}: {problems}"


# FMI 3.0's extras besides `time`: the array parameters and their lengths (tests/test_fmi3_arrays.py).
FMI3_ONLY = {
    "Planner": {"prior_map_n", "prior_map_x", "prior_map_depth"},
    "SensorSuite": {"seafloor_n", "seafloor_x", "seafloor_depth"},
}


def test_one_table_two_descriptions(fmu_dir):
    """Same variables (names, units, starts, causalities) in both; FMI 3.0 adds time and the
    arrays."""
    for name in EXPECTED_FMUS:
        v2 = {v.name: v for v in fmpy.read_model_description(fmu_path(name)).modelVariables}
        md3 = fmpy.read_model_description(fmi3_path(name))
        v3 = {v.name: v for v in md3.modelVariables}
        assert set(v3) - set(v2) == {"time"} | FMI3_ONLY.get(name, set())
        assert set(v2) <= set(v3) and v3["time"].causality == "independent"
        for n, a in v2.items():
            b = v3[n]
            assert (a.causality, a.variability, a.unit, a.description) == \
                   (b.causality, b.variability, b.unit, b.description), f"{name}.{n}"
            assert str(a.start) == str(b.start) or a.start in (None, "") and b.start in (None, ""), \
                f"{name}.{n}: {a.start!r} != {b.start!r}"
        assert md3.guid != fmpy.read_model_description(fmu_path(name)).guid


def ramp_input(md):
    t = np.arange(0.0, 20.0 + STEP / 2, STEP)
    return np.array(list(zip(t, 0.02 * np.sin(0.3 * t))), dtype=[("time", np.float64), ("tau", np.float64)])


def outputs_of(path):
    md = fmpy.read_model_description(path)
    return md, [v.name for v in md.modelVariables if v.causality == "output"]


def test_fmi3_simulation_equals_fmi2_bit_for_bit(fmu_dir):
    for name in EXPECTED_FMUS:
        md2, outs = outputs_of(fmu_path(name))
        _, outs3 = outputs_of(fmi3_path(name))
        assert outs == outs3, name
        moved = False
        for start, signal in CASES[name]:
            runs = []
            for path in (fmu_path(name), fmi3_path(name)):
                runs.append(fmpy.simulate_fmu(
                    path, stop_time=20.0, step_size=STEP, output_interval=STEP,
                    start_values=dict(start), output=outs,
                    input=ramp_input(md2) if signal else None))
            r2, r3 = runs
            assert len(r2) == len(r3) == 201, (name, start, len(r2), len(r3))
            assert np.array_equal(r2["time"], r3["time"]), name
            for o in outs:
                a, b = np.asarray(r2[o]), np.asarray(r3[o])
                if a.dtype.kind == "f":
                    a, b = a.view(np.uint64), b.view(np.uint64)
                assert np.array_equal(a.astype(np.int64), b.astype(np.int64)), \
                    f"{name} {start} {signal}: {o} differs"
            moved |= any(np.ptp(np.asarray(r2[o], dtype=float)) > 0 for o in outs)
        # the comparison is not of constants only (PassThrough holds its input)
        assert moved or name == "PassThrough", name
