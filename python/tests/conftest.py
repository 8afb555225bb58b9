"""Shared fixtures: the `ibrod` binary to compare with, GPU availability,
and readers for the files `ibrod run` writes (parsed with Python's float,
which is correctly rounded, so a value read back is the value written)."""

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import ibrod


def required(var):
    return os.environ.get(var, "").strip() == "1"


@pytest.fixture(scope="session")
def cli():
    """Run the `ibrod` command line (IBROD_BIN, else `ibrod` on PATH)."""
    path = os.environ.get("IBROD_BIN") or shutil.which("ibrod")
    if not path:
        pytest.skip("no ibrod binary to compare with: set IBROD_BIN or put ibrod on PATH")

    def run(*args, cwd=None):
        p = subprocess.run([path, *map(str, args)], cwd=cwd, capture_output=True, text=True)
        assert p.returncode == 0, f"ibrod {' '.join(map(str, args))} failed:\n{p.stdout}\n{p.stderr}"
        return p

    return run


@pytest.fixture(scope="session")
def gpu():
    """A GPU adapter (a software one will do), or a loud skip; a failure
    under IBROD_REQUIRE_GPU=1."""
    if ibrod.adapters():
        return
    why = "no GPU adapter: wgpu finds no Vulkan, GL, Metal or DX12 adapter"
    if required("IBROD_REQUIRE_GPU"):
        pytest.fail(why + ", and IBROD_REQUIRE_GPU=1")
    pytest.skip(why + " (install mesa-vulkan-drivers for lavapipe)")


def read_rod_csv(path):
    """A rod snapshot: (positions (n, 3), triads (n, 3, 3))."""
    lines = Path(path).read_text().splitlines()
    assert lines[0] == "x,y,z,d1x,d1y,d1z,d2x,d2y,d2z,d3x,d3y,d3z"
    rows = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    return rows[:, :3], rows[:, 3:].reshape(-1, 3, 3)


def read_diagnostics(path):
    """diagnostics.csv as a list of dicts (None for an empty field)."""
    lines = Path(path).read_text().splitlines()
    names = lines[0].split(",")
    out = []
    for line in lines[1:]:
        vals = [None if v == "" else (int(v) if k == "step" else float(v)) for k, v in zip(names, line.split(","))]
        out.append(dict(zip(names, vals)))
    return out


def same_bits(a, b):
    """Arrays equal bit for bit (and of one shape)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and a.tobytes() == b.tobytes()
