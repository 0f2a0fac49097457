"""The user-facing example scripts run and produce what they promise."""
import subprocess
import sys

import numpy as np

from conftest import ROOT, fmu_path

sys.path.insert(0, str(ROOT / "tests" / "examples"))
import vehicle_step  # noqa: E402


def test_vehicle_step_example_runs_and_plots(fmu_dir, tmp_path):
    out = tmp_path / "step.png"
    subprocess.run([sys.executable, str(ROOT / "tests/examples/vehicle_step.py"),
                    fmu_path("Vehicle"), str(out)], check=True)
    assert out.stat().st_size > 10_000


def test_vehicle_step_response_is_physical(fmu_dir):
    r = vehicle_step.simulate_step(fmu_path("Vehicle"))
    before = r["time"] < 10.0
    # before the step the positively buoyant vehicle rises (z decreases)
    assert r["z_dot"][before][-1] < 0
    # after the step it sinks and pitches nose up (k4 > 0, k1 < 0)
    assert r["z_dot"][-1] > 0
    assert np.degrees(r["theta"][-1]) > -6.0
