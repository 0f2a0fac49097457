"""FMI 3.0 array parameters: a host hands the Planner its prior map and the SensorSuite its
seafloor profile as Float64 arrays (length: a UInt64 structural parameter, set in
Configuration Mode), with no CSV file. fmpy's simulate_fmu sets no structural parameter (it
takes an array's shape from the XML, length 0), so the test configures an FMU3Slave itself
and hands it to simulate_fmu. The run equals, bit for bit, the same FMU (and its FMI 2.0
build) given the same profile as a CSV, and a different profile gives a different run."""
import shutil

import numpy as np
import fmpy
from fmpy.fmi3 import FMU3Slave

from conftest import FMU_DIR, fmu_path

STEP = 0.1

# FMU -> (structural parameter, x array, depth array, CSV parameter, start values, stop time).
# The Planner in mode optimal (4) plans on the map (its first QP at t = 0, the next at
# replan_period = 60 s); the SensorSuite's default world takes the profile as its seafloor.
CASES = {
    "Planner": ("prior_map_n", "prior_map_x", "prior_map_depth", "prior_map_csv", {"mode": 4}, 130.0),
    "SensorSuite": ("seafloor_n", "seafloor_x", "seafloor_depth", "seafloor_csv",
                    {"z": 1850.0, "z_dot": 0.3}, 20.0),
}


def fmi3_path(name):
    return str(FMU_DIR / "fmi3" / f"{name}.fmu")


def profile(wiggle):
    """Nodes every 250 m over the track, a wavy floor near 2000 m (positive down)."""
    x = np.arange(-2000.0, 20000.0 + 1.0, 250.0)
    return x, 2000.0 + 30.0 * np.sin(x / 900.0) + wiggle * np.cos(x / 500.0)


def outputs_of(md):
    return [v.name for v in md.modelVariables if v.causality == "output"]


def run_csv(path, name, x, d, tmp_path):
    _, _, _, csv_param, start, stop = CASES[name]
    csv = tmp_path / f"{name}.csv"
    # repr: the shortest text that parses back to the same double.
    csv.write_text("x,depth\n" + "".join(f"{a!r},{b!r}\n" for a, b in zip(x.tolist(), d.tolist())))
    md = fmpy.read_model_description(path)
    return fmpy.simulate_fmu(path, stop_time=stop, step_size=STEP, output_interval=STEP,
                             start_values={**start, csv_param: str(csv)}, output=outputs_of(md))


def run_arrays(name, x, d):
    """Configuration Mode: the length; then both arrays in one fmi3SetFloat64 (nValues = 2n)."""
    n_param, x_param, d_param, _, start, stop = CASES[name]
    path = fmi3_path(name)
    md = fmpy.read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = fmpy.extract(path)
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzip,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="arrays")
    fmu.instantiate()
    try:
        fmu.enterConfigurationMode()
        fmu.setUInt64([vr[n_param]], [len(x)])
        fmu.exitConfigurationMode()
        fmu.setFloat64([vr[x_param], vr[d_param]], x.tolist() + d.tolist())
        res = fmpy.simulate_fmu(path, model_description=md, fmu_instance=fmu, stop_time=stop,
                                step_size=STEP, output_interval=STEP, start_values=dict(start),
                                output=outputs_of(md))
        back = fmu.getFloat64([vr[x_param], vr[d_param]], nValues=2 * len(x))
        assert fmu.getUInt64([vr[n_param]]) == [len(x)]
    finally:
        fmu.freeInstance()
        shutil.rmtree(unzip, ignore_errors=True)
    assert back == x.tolist() + d.tolist(), f"{name}: the arrays read back"
    return res


def bits(res, o):
    a = np.asarray(res[o])
    return a.view(np.uint64) if a.dtype.kind == "f" else a


def same(a, b, outs):
    return len(a) == len(b) and all(np.array_equal(bits(a, o), bits(b, o)) for o in outs)


def check(name, tmp_path):
    x, d = profile(0.0)
    outs = outputs_of(fmpy.read_model_description(fmi3_path(name)))
    arrays = run_arrays(name, x, d)
    stop = CASES[name][5]
    assert len(arrays) == round(stop / STEP) + 1, name
    for path in (fmi3_path(name), fmu_path(name)):
        csv = run_csv(path, name, x, d, tmp_path)
        for o in outs:
            assert np.array_equal(bits(arrays, o), bits(csv, o)), f"{name} {path}: {o} differs"
    # Not the same run whatever the arrays hold: another profile moves the outputs.
    other = run_arrays(name, *profile(25.0))
    assert not same(arrays, other, outs), f"{name}: the arrays are ignored"


def test_planner_prior_map_as_arrays_equals_prior_map_csv(fmu_dir, tmp_path):
    check("Planner", tmp_path)


def test_sensor_suite_seafloor_as_arrays_equals_seafloor_csv(fmu_dir, tmp_path):
    check("SensorSuite", tmp_path)


def test_arrays_are_fmi3_only_and_validate(fmu_dir):
    for name, (n_param, x_param, d_param, _, _, _) in CASES.items():
        v3 = {v.name: v for v in fmpy.read_model_description(fmi3_path(name)).modelVariables}
        v2 = {v.name for v in fmpy.read_model_description(fmu_path(name)).modelVariables}
        assert v3[n_param].causality == "structuralParameter" and v3[n_param].type == "UInt64"
        for a in (x_param, d_param):
            assert v3[a].dimensions[0].valueReference == v3[n_param].valueReference
            assert v3[a].shape == (0,) and v3[a].unit == "m"
        assert not {n_param, x_param, d_param} & v2, f"{name}: the FMI 2.0 build has no arrays"
        assert fmpy.validation.validate_fmu(fmi3_path(name)) == [], name
