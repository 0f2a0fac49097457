"""Shared pytest fixtures: where `cargo xtask fmus` put the FMUs."""
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
FMU_DIR = pathlib.Path(os.environ.get("DRAPE_FMU_DIR", ROOT / "target" / "fmus"))
EXPECTED_FMUS = ["Vehicle", "SensorSuite", "EstimatorController", "Planner", "PassThrough"]


@pytest.fixture(scope="session")
def fmu_dir():
    if not (FMU_DIR / "Vehicle.fmu").exists():
        pytest.fail(f"no FMUs in {FMU_DIR}: run `cargo xtask fmus` first (cargo xtask test does)")
    return FMU_DIR


def fmu_path(name):
    return str(FMU_DIR / f"{name}.fmu")
