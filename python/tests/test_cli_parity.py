"""The package against the command line: the same scene for the same steps
gives the same bits, on the CPU backend and (where an adapter exists) on
the GPU backend, and `ibrod.run` writes the files `ibrod run` writes."""

from pathlib import Path

import numpy as np

import ibrod
from conftest import read_diagnostics, read_rod_csv, same_bits


def test_positions_triads_and_diagnostics_are_the_cli_s_bit_for_bit(cli, tmp_path):
    cli("run", "quick", "--backend", "cpu", "--steps", 200, "--out", tmp_path / "cli")
    rows = read_diagnostics(tmp_path / "cli" / "diagnostics.csv")
    sim = ibrod.Simulation(ibrod.Scene.builtin("quick"), backend="cpu")
    for step in (100, 200):
        sim.step(100)
        assert sim.steps == step
        x, d = read_rod_csv(tmp_path / "cli" / "rod" / f"{step:08}.csv")
        rod = sim.rods[0]
        assert same_bits(rod.positions, x)
        assert same_bits(rod.triads, d)
    assert sim.time == 2.0
    diag = sim.diagnostics()
    assert list(diag) == list(rows[-1])
    for k, v in rows[-1].items():
        assert diag[k] == v or (v is None and diag[k] is None), k
        if isinstance(v, float):
            assert np.float64(diag[k]).tobytes() == np.float64(v).tobytes(), k


def test_ibrod_run_writes_what_the_command_line_writes(cli, tmp_path):
    cli("run", "quick", "--backend", "cpu", "--steps", 200, "--out", tmp_path / "cli")
    info = ibrod.run(ibrod.Scene.builtin("quick"), out=tmp_path / "py", backend="cpu", steps=200)
    assert info["steps_done"] == 200 and info["scene_key"] == "quick"
    files = lambda d: sorted(p.relative_to(d) for p in d.rglob("*") if p.is_file())
    a, b = tmp_path / "cli", tmp_path / "py"
    assert files(a) == files(b)
    for f in files(a):
        if f.name == "run.json":
            continue  # its clock times differ
        assert (a / f).read_bytes() == (b / f).read_bytes(), f


def test_ibrod_run_refuses_a_non_empty_folder_and_keeps_it(tmp_path):
    keep = tmp_path / "out" / "notes.txt"
    keep.parent.mkdir()
    keep.write_text("mine")
    try:
        ibrod.run(ibrod.Scene.builtin("quick"), out=tmp_path / "out", backend="cpu", steps=1)
    except ibrod.SimulationError as e:
        assert "is not empty" in str(e), str(e)
    else:
        raise AssertionError("a non-empty output folder was written into")
    assert keep.read_text() == "mine"


def test_the_gpu_backend_matches_the_cli_on_the_same_adapter(cli, gpu, tmp_path):
    # One FFT named: "auto" picks by timing, and two FFTs round differently.
    cli("run", "quick", "--backend", "gpu", "--fft", "stockham", "--steps", 100, "--out", tmp_path / "cli")
    sim = ibrod.Simulation(ibrod.Scene.builtin("quick"), backend="gpu", fft="stockham")
    sim.step(100)
    x, d = read_rod_csv(tmp_path / "cli" / "rod" / "00000100.csv")
    assert same_bits(sim.rods[0].positions, x)
    assert same_bits(sim.rods[0].triads, d)


def test_render_gives_the_cli_s_frame(cli, gpu, tmp_path):
    scene = ibrod.Scene.builtin("quick")
    scene["output.frames_every"] = 50
    path = tmp_path / "quick50.toml"
    path.write_text(scene.to_toml())
    cli("run", path, "--backend", "cpu", "--steps", 50, "--out", tmp_path / "cli")
    sim = ibrod.Simulation(scene, backend="cpu")
    sim.step(50)
    png = sim._repr_png_()
    assert png == (tmp_path / "cli" / "frames" / "00000050.png").read_bytes()
    img = sim.render()
    assert img.shape == (640, 1280, 4) and img.dtype == np.uint8
    # Not a blank frame: the rod and the label are drawn on the background.
    assert len(np.unique(img.reshape(-1, 4), axis=0)) > 10
    small = sim.render(size=(320, 160))
    assert small.shape == (160, 320, 4)
