"""Stepping from Python: checkpoints, external loads, Ctrl-C, the GIL,
copies, the fluid's axes, and logging."""

import logging
import os
import signal
import threading
import time

import numpy as np
import pytest

import ibrod
from conftest import read_rod_csv, same_bits


def quick():
    return ibrod.Scene.builtin("quick")


def test_checkpoint_then_resume_is_bitwise_the_uninterrupted_run(tmp_path):
    whole = ibrod.Simulation(quick(), backend="cpu")
    whole.step(60)
    first = ibrod.Simulation(quick(), backend="cpu")
    first.step(30)
    first.checkpoint(tmp_path / "at30.ckpt")
    rest = ibrod.Simulation.resume(tmp_path / "at30.ckpt", backend="cpu")
    assert rest.steps == 30 and rest.time == 0.3
    rest.step(30)
    assert same_bits(rest.rods[0].positions, whole.rods[0].positions)
    assert same_bits(rest.rods[0].triads, whole.rods[0].triads)
    assert same_bits(rest.fluid_velocity(), whole.fluid_velocity())
    assert rest.diagnostics() == whole.diagnostics()


def test_resume_takes_a_command_line_run_s_newest_checkpoint(cli, tmp_path):
    scene = quick()
    scene["output.checkpoint_every"] = 50
    path = tmp_path / "ck.toml"
    path.write_text(scene.to_toml())
    cli("run", path, "--backend", "cpu", "--steps", 100, "--out", tmp_path / "run")
    sim = ibrod.Simulation.resume(tmp_path / "run", backend="cpu")
    assert sim.steps == 100
    x, d = read_rod_csv(tmp_path / "run" / "rod" / "00000100.csv")
    assert same_bits(sim.rods[0].positions, x)


def test_a_bad_checkpoint_is_an_error_not_a_crash(tmp_path):
    (tmp_path / "junk.ckpt").write_bytes(b"not a checkpoint")
    with pytest.raises(ibrod.SimulationError, match="junk.ckpt"):
        ibrod.Simulation.resume(tmp_path / "junk.ckpt")
    with pytest.raises(ibrod.SimulationError, match="no checkpoints"):
        ibrod.Simulation.resume(tmp_path)


def test_a_constant_external_force_is_the_same_body_force_bit_for_bit():
    # b a power of two: F = b·Δs per point and back to b·Δs/Δs = b exactly.
    b = np.array([0.25, 0.0, -0.5])
    heavy = quick()
    heavy["rod.0.body_force"] = b.tolist()
    a = ibrod.Simulation(heavy, backend="cpu")
    c = ibrod.Simulation(quick(), backend="cpu")
    rod = c.rods[0]
    f = np.tile(b * rod.ds, (len(rod), 1))
    rod.external_force = f
    assert same_bits(rod.external_force, f)
    a.step(40)
    c.step(40)
    assert same_bits(a.rods[0].positions, c.rods[0].positions)
    assert same_bits(a.rods[0].triads, c.rods[0].triads)
    rod.external_force = None
    assert rod.external_force is None


def test_a_rod_pulled_at_one_end_moves_that_way():
    scene = quick()
    x = np.stack([np.linspace(3.0, 7.0, 41), np.full(41, 5.0), np.full(41, 5.0)], axis=1)
    scene.add_rod(x, name="line", replace=0, bend_modulus=0.3, twist_modulus=0.2, shear_modulus=54.0, stretch_modulus=54.0)
    sim = ibrod.Simulation(scene, backend="cpu")
    rod = sim.rods["line"]
    f = np.zeros((41, 3))
    f[-1] = [0.0, 0.05, 0.0]
    rod.external_force = f
    sim.step(50)
    p = rod.positions
    assert p[-1, 1] - 5.0 > 1e-3, p[-1]
    assert abs(p[0, 1] - 5.0) < p[-1, 1] - 5.0
    assert np.all(rod.velocities[-1, 1] > 0)
    with pytest.raises(ValueError, match=r"external_force: an array of shape \(41, 3\) is needed"):
        rod.external_force = np.zeros((40, 3))
    with pytest.raises(ValueError, match="must be finite"):
        rod.external_force = np.full((41, 3), np.inf)
    t = np.zeros((41, 3))
    t[:, 0] = 1e-3
    rod.external_torque = t
    before = sim.diagnostics()["twist"]
    sim.step(20)
    assert sim.diagnostics()["twist"] != before


def test_ctrl_c_raises_keyboard_interrupt_between_steps():
    sim = ibrod.Simulation(quick(), backend="cpu")
    timer = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            sim.step(10**8)
    finally:
        timer.cancel()
    n = sim.steps
    assert 0 < n < 10**8
    # The state is that of n whole steps: the same as n steps taken plainly.
    again = ibrod.Simulation(quick(), backend="cpu")
    again.step(n)
    assert same_bits(sim.rods[0].positions, again.rods[0].positions)
    sim.step(1)
    assert sim.steps == n + 1


def test_stepping_releases_the_gil():
    sim = ibrod.Simulation(quick(), backend="cpu")
    count = [0]
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            count[0] += 1

    t = threading.Thread(target=spin)
    t.start()
    time.sleep(0.05)
    before = count[0]
    sim.step(100)
    during = count[0] - before
    stop.set()
    t.join()
    assert during > 1000, during


def test_arrays_are_copies_of_the_state_at_that_moment():
    sim = ibrod.Simulation(quick(), backend="cpu")
    rod = sim.rods[0]
    p = rod.positions
    assert p.shape == (100, 3) and p.dtype == np.float64 and p.nbytes == 100 * 24
    assert rod.triads.shape == (100, 3, 3)
    assert not np.any(rod.velocities) and not np.any(rod.angular_velocities)
    kept = p.copy()
    p[:] = 0.0
    assert same_bits(rod.positions, kept)
    sim.step(1)
    assert not same_bits(rod.positions, kept)
    # X ← X + Δt U: the step moved the points by Δt times the velocity given.
    np.testing.assert_allclose(rod.positions - kept, 0.01 * rod.velocities, rtol=1e-9, atol=1e-15)
    # D³ is a unit vector along the ring: triads[k, 2] is D³ of point k.
    d = rod.triads
    np.testing.assert_allclose(np.linalg.norm(d, axis=2), 1.0, rtol=1e-12)
    tangent = np.roll(rod.positions, -1, axis=0) - np.roll(rod.positions, 1, axis=0)
    cos = np.sum(d[:, 2] * tangent, axis=1) / np.linalg.norm(tangent, axis=1)
    assert np.all(cos > 0.99)


def test_fluid_velocity_is_indexed_x_y_z_then_component():
    scene = ibrod.Scene.builtin("quick")
    scene["domain.cells"] = 16
    # A short rod along z at x = 3, y = 5 (off the box's centre in x only),
    # pulled along +y: the flow is fastest along y, at i ≈ 3/h, j ≈ k ≈ 5/h.
    z = np.linspace(4.0, 6.0, 17)
    x = np.stack([np.full(17, 3.0), np.full(17, 5.0), z], axis=1)
    scene.add_rod(x, name="z", replace=0, bend_modulus=0.3, twist_modulus=0.2, shear_modulus=54.0, stretch_modulus=54.0)
    sim = ibrod.Simulation(scene, backend="cpu")
    sim.rods[0].external_force = np.tile([0.0, 0.01, 0.0], (17, 1))
    sim.step(2)
    u = sim.fluid_velocity()
    h = 10.0 / 16
    assert u.shape == (16, 16, 16, 3)
    speed = np.abs(u).max(axis=(0, 1, 2))
    assert speed[1] > 2 * max(speed[0], speed[2])
    i, j, k = np.unravel_index(np.argmax(u[..., 1]), u.shape[:3])
    assert abs(i * h - 3.0) <= h and abs(j * h - 5.0) <= h and abs(k * h - 5.0) <= 1.5, (i, j, k)


def test_library_messages_reach_python_logging(caplog):
    scene = quick()
    scene["rod.0.points"] = 40
    assert scene.warnings()
    with caplog.at_level(logging.WARNING, logger="ibrod"):
        ibrod.Simulation(scene, backend="cpu")
    assert any("exceeds the δ width" in r.getMessage() and r.name.startswith("ibrod") for r in caplog.records), caplog.records


def test_a_run_that_blows_up_raises_simulation_error_and_keeps_the_last_finite_state():
    scene = quick()
    scene["time.dt"] = 5.0
    sim = ibrod.Simulation(scene, backend="cpu")
    with pytest.raises(ibrod.SimulationError):
        sim.step(1000)
    assert np.all(np.isfinite(sim.rods[0].positions))


def test_rods_by_index_and_name():
    sim = ibrod.Simulation(ibrod.Scene.builtin("two-rings"), backend="cpu")
    names = sim.rods.names()
    assert len(sim.rods) == len(names) == 2
    assert sim.rods[names[1]].name == names[1] == sim.rods[-1].name
    with pytest.raises(KeyError, match="no rod named 'nope'"):
        sim.rods["nope"]
    with pytest.raises(IndexError):
        sim.rods[2]
    assert [r.name for r in sim.rods] == names


def test_a_wrong_backend_name_is_refused():
    with pytest.raises(ValueError, match="backend = 'tpu'"):
        ibrod.Simulation(quick(), backend="tpu")
