"""The examples in examples/python run (at a few steps each) and print
what they promise."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "python"


@pytest.mark.parametrize(
    "script, args, expect",
    [
        ("michell_study.py", ["--steps", "40", "--twists", "2", "6", "--ratios", "1"], "cases agree with |p| > √3 a/a3"),
        ("custom_shape.py", ["--steps", "20"], "writhe"),
        ("pulled_rod.py", ["--steps", "50"], "end y"),
    ],
)
def test_example_runs(script, args, expect, tmp_path):
    p = subprocess.run([sys.executable, str(EXAMPLES / script), *args], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert expect in p.stdout, p.stdout
