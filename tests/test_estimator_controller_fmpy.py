"""EstimatorController FMU in fmpy: validation, standalone run with inputs from a CSV file."""
import numpy as np
import fmpy
from fmpy.util import read_csv
from fmpy.validation import validate_fmu

from conftest import fmu_path

# defaults of fmus/estimator_controller/src/model.rs
C1, C2, TAU_MAX = 0.04, -(2 * 0.7 * 0.2 - 0.1532), 0.25
H = 0.1


def write_inputs(path, seed=1):
    rng = np.random.default_rng(seed)
    t = np.round(np.arange(0.0, 120.0 + H / 2, H), 10)
    z = 1900.0 + 0.5 * np.sin(t / 15.0)
    v = 0.5 / 15.0 * np.cos(t / 15.0)
    depth = z + 9.6e-5 * rng.standard_normal(t.size)
    dvl = v + 2e-3 * rng.standard_normal(t.size)
    goal = np.where(t < 60.0, 1900.0, 1901.0)
    np.savetxt(path, np.column_stack([t, depth, dvl, goal]), delimiter=",",
               header="time,depth,dvl_velocity,z_goal", comments="", fmt="%.12g")
    return t, z, v


def test_validates():
    assert validate_fmu(fmu_path("EstimatorController")) == []


def simulate(csv, **start):
    return fmpy.simulate_fmu(fmu_path("EstimatorController"), stop_time=120.0, step_size=H,
                             output_interval=H, input=read_csv(str(csv)), start_values=start,
                             output=["tau", "z_est", "v_est"])


def test_raw_mode_is_eq_9_on_the_csv_inputs(tmp_path):
    csv = tmp_path / "ec_inputs.csv"
    write_inputs(csv)
    inp = read_csv(str(csv))
    r = simulate(csv, estimator_enabled=False)
    # fmpy applies the inputs at t before doStep(t, h): the output at t + h uses the row at t
    # (and the initial output the row at 0).
    tau = np.clip(C1 * (inp["z_goal"] - inp["depth"]) + C2 * inp["dvl_velocity"], -TAU_MAX, TAU_MAX)
    n = len(r)
    assert np.allclose(r["z_est"][1:], inp["depth"][: n - 1], rtol=0, atol=1e-12)
    assert np.allclose(r["v_est"][1:], inp["dvl_velocity"][: n - 1], rtol=0, atol=1e-12)
    assert np.allclose(r["tau"][1:], tau[: n - 1], rtol=0, atol=1e-12)


def test_estimator_smooths_the_dvl(tmp_path):
    # Standalone the CSV "vehicle" does not respond to tau, so the estimator's model and the data
    # disagree; what must still hold is the low-pass action on the DVL noise (eq 15, L2 = 1.406 1/s):
    # sample-to-sample changes of v_est are several times smaller than those of the raw DVL.
    csv = tmp_path / "ec_inputs.csv"
    write_inputs(csv)
    r = simulate(csv)
    raw = read_csv(str(csv))["dvl_velocity"]
    late = r["time"] > 20.0
    d_est = np.std(np.diff(r["v_est"][late]))
    d_raw = np.std(np.diff(raw[r["time"] > 20.0]))
    assert d_est < d_raw / 4, (d_est, d_raw)
    # with the estimator off the same statistic is the raw one
    r_off = simulate(csv, estimator_enabled=False)
    assert np.isclose(np.std(np.diff(r_off["v_est"][late])), d_raw, rtol=0.05)
