"""The Vehicle FMU in fmpy: validation and the closed-form terminal velocity (eq 10)."""
import math

import fmpy
from fmpy.validation import validate_fmu

from conftest import EXPECTED_FMUS, fmu_path

# Table I defaults, as in fmus/vehicle/src/fmu.rs
ALPHA, BETA, GAMMA = -0.6118, -0.1532, -2.175e-3


def terminal_velocity(tau):
    """Root of alpha|v|v + beta v + gamma + tau = 0 (its sign is the sign of gamma + tau)."""
    c = GAMMA + tau
    s = 1.0 if c >= 0 else -1.0  # f(v) is decreasing and f(0) = c
    a = s * ALPHA  # on that branch: a v^2 + beta v + c = 0
    d = math.sqrt(BETA * BETA - 4 * a * c)
    roots = [(-BETA + d) / (2 * a), (-BETA - d) / (2 * a)]
    return next(v for v in roots if v * s >= 0)


def test_every_fmu_validates(fmu_dir):
    found = sorted(p.stem for p in fmu_dir.glob("*.fmu"))
    for name in EXPECTED_FMUS:
        assert name in found, f"{name}.fmu missing from {fmu_dir}"
    for name in found:
        problems = validate_fmu(str(fmu_dir / f"{name}.fmu"))
        assert problems == [], f"{name}: {problems}"


def test_closed_form_terminal_velocity(fmu_dir):
    for tau in (0.05, -0.03):
        r = fmpy.simulate_fmu(fmu_path("Vehicle"), stop_time=300.0, output_interval=0.1,
                              start_values={"tau": tau}, output=["z_dot", "z_ddot"])
        vt = terminal_velocity(tau)
        # residual of eq 10 at the computed root is ~1e-18
        assert abs(ALPHA * abs(vt) * vt + BETA * vt + GAMMA + tau) < 1e-15
        assert abs(r["z_dot"][-1] - vt) <= 1e-9 * abs(vt), (tau, r["z_dot"][-1], vt)
        assert abs(r["z_ddot"][-1]) < 1e-9


def test_units_and_display_units_in_model_description(fmu_dir):
    md = fmpy.read_model_description(fmu_path("Vehicle"))
    by_name = {v.name: v for v in md.modelVariables}
    assert by_name["z"].unit == "m"
    assert by_name["theta"].unit == "rad" and by_name["theta"].displayUnit == "deg"
    assert by_name["z_ddot"].unit == "m/s2" and by_name["z_ddot"].displayUnit == "mGal"
    assert by_name["tau"].causality == "input"
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
