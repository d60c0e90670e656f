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


@pytest.fixture(scope="session", autouse=True)
def model_cache(tmp_path_factory):
    """De-quantised GGUF weights go to a cache of this test session, not the user's."""
    import os

    old = os.environ.get("HIDDENPROPS_CACHE")
    os.environ["HIDDENPROPS_CACHE"] = str(tmp_path_factory.mktemp("hiddenprops-cache"))
    yield
    if old is None:
        os.environ.pop("HIDDENPROPS_CACHE", None)
    else:
        os.environ["HIDDENPROPS_CACHE"] = old
