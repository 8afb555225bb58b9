"""Scenes from Python: by name, file or text, keys by path validated as a
scene file is, TOML out, and rods given as numpy arrays."""

import math

import numpy as np
import pytest

import ibrod
from conftest import same_bits


def test_builtins_load_and_read_back_from_their_toml():
    names = ibrod.builtins()
    assert "quick" in names and len(names) > 20
    for name in names:
        s = ibrod.Scene.builtin(name)
        assert ibrod.Scene.from_toml(s.to_toml(), name=name) == s, name


def test_an_unknown_builtin_is_named_with_the_ones_there_are():
    with pytest.raises(ibrod.SceneError, match="no built-in scene named 'quik'.*quick"):
        ibrod.Scene.builtin("quik")
    assert issubclass(ibrod.SceneError, ValueError)


def test_a_key_set_from_python_equals_the_same_key_in_toml():
    s = ibrod.Scene.builtin("quick")
    assert s["rod.0.twists"] == 5
    s["rod.0.twists"] = 4
    s["fluid.viscosity"] = 0.02
    text = ibrod.Scene.builtin("quick").to_toml()
    assert "twists = 5" in text and "viscosity = 0.01" in text
    t = ibrod.Scene.from_toml(text.replace("twists = 5", "twists = 4").replace("viscosity = 0.01", "viscosity = 0.02"), name="quick")
    assert s == t
    assert s["rod.0.twists"] == 4 and s["fluid.viscosity"] == 0.02


def test_a_key_at_its_default_can_be_set_and_an_unknown_one_is_refused():
    s = ibrod.Scene.builtin("quick")
    s["rod.0.body_force"] = [0.0, 0.0, -0.5]
    assert s["rod.0.body_force"] == [0.0, 0.0, -0.5]
    with pytest.raises(ibrod.SceneError, match="body_forse"):
        s["rod.0.body_forse"] = [0.0, 0.0, -0.5]


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("fluid.viscosty", 1.0, "fluid.viscosty=1.0: unknown field `viscosty`, expected one of `density`, `viscosity`, `advection`"),
        ("fluid.viscosity", -1.0, "fluid.viscosity = -1: must be a finite number > 0"),
        ("fluid.viscosity", "thick", "fluid.viscosity: the value there is 0.01, a number"),
        ("rod.3.twists", 2, "rod.3.twists: \\[rod\\] has 1 entries, no index 3"),
        ("domain.cells", 7, "domain.cells"),
    ],
)
def test_a_wrong_value_names_the_key_and_leaves_the_scene_as_it_was(key, value, message):
    s = ibrod.Scene.builtin("quick")
    before = s.to_toml()
    with pytest.raises(ibrod.SceneError, match=message):
        s[key] = value
    assert s.to_toml() == before


def helix(n=64, radius=1.0, pitch=1.5, turns=2.0, centre=(5.0, 5.0, 5.0)):
    t = np.linspace(0.0, 2 * math.pi * turns, n)
    return np.stack([centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t), centre[2] + pitch * t / (2 * math.pi)], axis=1)


MODULI = dict(bend_modulus=0.3, twist_modulus=0.2, shear_modulus=54.0, stretch_modulus=54.0)


def rodless(cells=32):
    """quick's text up to its rod: name, box, fluid and time."""
    text = ibrod.Scene.builtin("quick").to_toml()
    return text[: text.index("[[rod]]")], cells


def test_a_rod_from_numpy_equals_the_same_points_in_a_rod_file(tmp_path):
    x = helix()
    csv = "x,y,z\n" + "\n".join(",".join(repr(float(v)) for v in row) for row in x) + "\n"
    (tmp_path / "helix.csv").write_text(csv)
    head, _ = rodless()
    rod = "[[rod]]\nshape = \"file\"\npath = \"helix.csv\"\nname = \"h\"\n" + "".join(f"{k} = {v}\n" for k, v in MODULI.items())
    from_file = ibrod.Scene.from_toml(head + rod, name="helix", base=tmp_path)
    s = ibrod.Scene.from_toml(ibrod.Scene.builtin("quick").to_toml(), name="helix")
    s.add_rod(x, name="h", **MODULI)
    a = ibrod.Simulation(from_file, backend="cpu")
    b = ibrod.Simulation(s, backend="cpu")
    # The second scene still has quick's ring first; its added rod is rods["h"].
    assert len(b.rods) == 2 and b.rods.names() == ["rod0", "h"]
    assert same_bits(a.rods["h"].positions, b.rods["h"].positions)
    assert same_bits(a.rods["h"].triads, b.rods["h"].triads)
    with pytest.raises(ibrod.SceneError, match="given as points in memory"):
        s.to_toml()


def test_a_numpy_rod_can_replace_a_scene_s_rod_and_runs_as_its_file_twin(tmp_path):
    x = helix()
    (tmp_path / "h.csv").write_text("x,y,z\n" + "\n".join(",".join(repr(float(v)) for v in r) for r in x) + "\n")
    head, _ = rodless()
    rod = "[[rod]]\nshape = \"file\"\npath = \"h.csv\"\nname = \"h\"\n" + "".join(f"{k} = {v}\n" for k, v in MODULI.items())
    twin = ibrod.Scene.from_toml(head + rod, name="h", base=tmp_path)
    s = ibrod.Scene.builtin("quick")
    s.add_rod(x, name="h", replace=0, **MODULI)
    assert len(ibrod.Simulation(s, backend="cpu").rods) == 1
    a, b = ibrod.Simulation(twin, backend="cpu"), ibrod.Simulation(s, backend="cpu")
    a.step(20)
    b.step(20)
    assert same_bits(a.rods[0].positions, b.rods[0].positions)
    assert same_bits(a.rods[0].triads, b.rods[0].triads)
    with pytest.raises(IndexError):
        s.add_rod(x, replace=4, **MODULI)


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda x: (x[:, :2], {}), "positions: an array of shape \\(n, 3\\) is needed, got \\[64, 2\\]"),
        (lambda x: (np.vstack([x[:3], x[2:3], x[3:]]), {}), "row 3: the same point as the row before"),
        (lambda x: (np.where(np.arange(64)[:, None] == 5, np.nan, x), {}), "row 5 .*every value must be finite"),
        (lambda x: (x, {"triads": np.ones((64, 3, 3))}), "row 0: D1, D2, D3 must be orthonormal"),
        (lambda x: (x, {"closed": True}), None),
    ],
)
def test_numpy_rods_are_checked_as_rod_files_are(change, message):
    s = ibrod.Scene.builtin("quick")
    x, extra = change(helix())
    before = s.to_toml()
    if message is None:
        # A closed helix jumps from its top back to its bottom: refused too.
        with pytest.raises(ibrod.SceneError):
            s.add_rod(x, **extra, **MODULI)
    else:
        with pytest.raises((ibrod.SceneError, ValueError), match=message):
            s.add_rod(x, **extra, **MODULI)
    assert s.to_toml() == before


def test_a_numpy_rod_needs_its_moduli_and_names_the_missing_one():
    s = ibrod.Scene.builtin("quick")
    with pytest.raises(ibrod.SceneError, match="bend_modulus"):
        s.add_rod(helix(), twist_modulus=0.2, shear_modulus=54.0, stretch_modulus=54.0)
    with pytest.raises(ibrod.SceneError, match="`points` comes from the points given"):
        s.add_rod(helix(), points=3, **MODULI)


def test_triads_given_are_kept():
    x = helix()
    s = ibrod.Scene.builtin("quick")
    s.add_rod(x, name="h", **MODULI)
    d = ibrod.Simulation(s, backend="cpu").rods["h"].triads
    s2 = ibrod.Scene.builtin("quick")
    s2.add_rod(x, triads=d, name="h", **MODULI)
    assert same_bits(ibrod.Simulation(s2, backend="cpu").rods["h"].triads, d)
