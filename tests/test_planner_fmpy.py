"""Planner FMU in fmpy: validation, standalone runs with inputs from a CSV file."""
import numpy as np
import fmpy
from fmpy.util import read_csv
from fmpy.validation import validate_fmu

from conftest import fmu_path

H = 0.1


def write_ramp(path, slope=0.05, depth=1975.0, stop=300.0):
    t = np.round(np.arange(0.0, stop + H / 2, H), 10)
    seafloor = 2000.0 + slope * t  # 1 m/s along track
    np.savetxt(path, np.column_stack([t, np.full_like(t, depth), seafloor - depth]), delimiter=",",
               header="time,depth,altitude", comments="", fmt="%.12g")
    return t, seafloor


def simulate(csv, stop, **start):
    return fmpy.simulate_fmu(fmu_path("Planner"), stop_time=stop, step_size=H, output_interval=H,
                             input=read_csv(str(csv)), start_values=start, output=["z_goal", "v_goal"])


def test_validates():
    assert validate_fmu(fmu_path("Planner")) == []


def test_constant_altitude_follows_the_csv(tmp_path):
    csv = tmp_path / "planner_inputs.csv"
    t, seafloor = write_ramp(csv, stop=60.0)
    r = simulate(csv, 60.0, mode=2, altitude_target=20.0)
    n = len(r)
    # output at t + h uses the input row at t (fmpy sets inputs before doStep(t, h))
    assert np.allclose(r["z_goal"][1:], seafloor[: n - 1] - 20.0, rtol=0, atol=1e-9)


def test_constant_depth_holds_the_target(tmp_path):
    csv = tmp_path / "planner_inputs.csv"
    write_ramp(csv, stop=30.0)
    r = simulate(csv, 30.0, mode=1, use_depth_target=True, depth_target=1960.0)
    assert np.all(r["z_goal"] == 1960.0) and np.all(r["v_goal"] == 0.0)


def test_smoothed_setpoint_is_smooth_and_heads_for_the_envelope(tmp_path):
    csv = tmp_path / "planner_inputs.csv"
    write_ramp(csv, slope=0.0, depth=1960.0, stop=300.0)  # flat floor, 40 m below
    r = simulate(csv, 300.0, mode=3)
    z = r["z_goal"]
    # descends from 40 m altitude towards the deep edge of the envelope (15 m)...
    assert z[-1] > 1960.0 + 10.0 and 2000.0 - z.max() >= 15.0 - 1e-9
    # ...with a continuous acceleration: no spikes in the third difference at the 10 s updates
    acc = np.diff(z, 2) / H**2
    assert np.max(np.abs(np.diff(acc))) < 0.2 * np.max(np.abs(acc))
    # v_goal is the derivative of z_goal
    assert np.allclose(np.gradient(z, H)[5:-5], r["v_goal"][5:-5], atol=1e-3)
