import os
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp/copper-runtime")
Path(os.environ["XDG_RUNTIME_DIR"]).mkdir(parents=True, exist_ok=True)

OUTPUT = Path(__file__).parent / "output"


def pytest_addoption(parser):
    parser.addoption("--regen-references", action="store_true",
                     help="rewrite the reference images in tests/references/ instead of comparing")


@pytest.fixture
def regen(request) -> bool:
    return request.config.getoption("--regen-references")


@pytest.fixture
def rng():
    return np.random.default_rng(1234)


@pytest.fixture(scope="session")
def output_dir() -> Path:
    OUTPUT.mkdir(exist_ok=True)
    return OUTPUT
