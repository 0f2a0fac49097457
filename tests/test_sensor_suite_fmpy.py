"""The SensorSuite FMU in fmpy: validation, and a simulation driven by inputs from a CSV.

fmpy applies the CSV row of time t_k before the step t_k -> t_k+1, so the FMU sees the
vehicle state of row k as its end-of-step state; the checks below do not depend on that.
"""
import numpy as np
import fmpy
from fmpy.util import read_csv, write_csv
from fmpy.validation import validate_fmu

from conftest import fmu_path

INPUTS = ["x", "z", "z_dot", "z_ddot", "z_ddot_start", "theta", "theta_dot", "theta_ddot"]
# Defaults of fmus/sensor_suite/src/fmu.rs (docs/sensor-suite.md).
NORMAL_GRADIENT = 2.22464e-6
LEVER_X, LEVER_Z = 0.5, 0.2
MGAL = 1e-5


def test_sensor_suite_validates(fmu_dir):
    assert validate_fmu(fmu_path("SensorSuite")) == []
    md = fmpy.read_model_description(fmu_path("SensorSuite"))
    by_name = {v.name: v for v in md.modelVariables}
    for name in INPUTS:
        assert by_name[name].causality == "input", name
    for name in ["gravimeter", "depth", "dvl_velocity", "altitude", "pitch", "pitch_rate", "roll",
                 "roll_rate", "true_anomaly", "true_seafloor_depth", "true_altitude", "true_viga"]:
        assert by_name[name].causality == "output", name
    assert by_name["gravimeter"].unit == "m/s2" and by_name["gravimeter"].displayUnit == "mGal"
    assert by_name["pitch"].unit == "rad" and by_name["pitch"].displayUnit == "deg"
    assert by_name["gravimeter_sampling"].causality == "parameter"


def test_simulates_with_inputs_from_csv(fmu_dir, tmp_path):
    n = 3001
    t = np.arange(n) * 0.1
    rows = np.zeros(n, dtype=[("time", float)] + [(k, float) for k in INPUTS])
    rows["time"] = t
    rows["x"] = t  # 1 m/s along track
    rows["z"] = 1950.0  # constant depth, level flight at 0.1 rad nose down
    rows["theta"] = -0.1
    csv = tmp_path / "inputs.csv"
    write_csv(str(csv), rows)
    inputs = read_csv(str(csv))
    out = ["gravimeter", "depth", "dvl_velocity", "altitude", "pitch", "true_anomaly",
           "true_seafloor_depth", "true_altitude", "gravimeter_time"]
    r = fmpy.simulate_fmu(fmu_path("SensorSuite"), stop_time=300.0, output_interval=0.1,
                          step_size=0.1, input=inputs, output=out, start_values={"seed": 7})
    assert len(r) == n
    # Depth noise: 24 ppb of 4000 m = 0.096 mm (1 sigma), within 5 % over 3000 samples.
    assert abs(np.std(r["depth"] - 1950.0) / 9.6e-5 - 1) < 0.05
    # DVL: 0.2 cm/s + 0.4 % of the 1 m/s speed.
    assert abs(np.std(r["dvl_velocity"]) / 0.006 - 1) < 0.05
    # Gravimeter at rest: normal gradient at the gravimeter depth + anomaly + 0.1 mGal noise.
    zg = 1950.0 - LEVER_X * np.sin(-0.1) + LEVER_Z * np.cos(-0.1)
    resid = r["gravimeter"] - r["true_anomaly"] - NORMAL_GRADIENT * zg
    assert abs(np.mean(resid)) < 4 * 0.1 * MGAL / np.sqrt(n)
    assert abs(np.std(resid) / (0.1 * MGAL) - 1) < 0.05
    # The magma chamber (negative density contrast) gives a negative anomaly.
    assert np.all(r["true_anomaly"] < 0)
    # Altitude is seafloor minus depth; the gravimeter samples at the communication points.
    assert np.allclose(r["true_altitude"], r["true_seafloor_depth"] - 1950.0)
    assert abs(np.std(r["altitude"] - r["true_altitude"]) / 0.02 - 1) < 0.05
    assert np.allclose(r["gravimeter_time"], r["time"])
