"""What the Python module's tests share: the granite command and the source tree (CTest passes
them through GRANITE_BINARY and GRANITE_SOURCE_DIR, and the module through PYTHONPATH), and a
command runner."""
import os
import pathlib
import subprocess

import pytest

SOURCE = pathlib.Path(os.environ.get("GRANITE_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BINARY = os.environ.get("GRANITE_BINARY", str(SOURCE / "build" / "granite"))


@pytest.fixture
def source():
    return SOURCE


def granite_cli(*args, check=True, cwd=None):
    """Runs the granite command; returns the completed process (stdout and stderr as text)."""
    done = subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True, cwd=cwd)
    if check and done.returncode != 0:
        raise AssertionError(f"granite {' '.join(map(str, args))} exited {done.returncode}: {done.stderr}")
    return done


def example(name):
    return SOURCE / "examples" / name
