# pytest configuration of tests/python (docs/python.md): the module is imported from the build
# (PYTHONPATH=build/python, set by scripts/test.sh), the repository root is ROOT.
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture
def root():
    return ROOT


@pytest.fixture
def flapkit_binary():
    """The flapkit program of the same build (FLAPKIT_BINARY, else build/bin/flapkit)."""
    path = os.environ.get("FLAPKIT_BINARY", str(ROOT / "build" / "bin" / "flapkit"))
    if not os.access(path, os.X_OK):
        pytest.skip(f"no flapkit program at {path} (set FLAPKIT_BINARY)")
    return path
