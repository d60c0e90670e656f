from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def root() -> Path:
    return ROOT


@pytest.fixture
def samples() -> Path:
    return ROOT / "sample_recordings"


@pytest.fixture
def sample_calibration() -> Path:
    return ROOT / "calibration" / "sample.toml"
