"""Types of the extension module ibrod._ibrod (re-exported by ibrod)."""

from os import PathLike
from typing import Any, Iterator, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, PathLike]
_F64 = npt.NDArray[np.float64]

class SceneError(ValueError):
    """A scene, or a value given for one, is invalid; the message names
    every problem and the key (the same text `ibrod run` prints)."""

class SimulationError(RuntimeError):
    """A run could not go on: the state stopped being finite, the CFL bound
    was passed, a backend failed, or an output could not be written."""

def builtins() -> list[str]:
    """The names of the scenes shipped with ibrod."""

def adapters() -> list[dict[str, Any]]:
    """The GPU adapters wgpu finds (software ones included), as dicts."""

class Scene:
    """A scene, always valid: a change that would make it invalid raises
    SceneError and leaves it as it was."""

    @staticmethod
    def builtin(name: str) -> "Scene":
        """A scene shipped with ibrod, by name."""
    @staticmethod
    def load(path: _Path) -> "Scene":
        """A scene file (TOML); rod files are read relative to its folder."""
    @staticmethod
    def from_toml(text: str, name: str = "scene", base: Optional[_Path] = None) -> "Scene":
        """A scene from TOML text; `name` is the key its runs record, rod
        files are read relative to `base`."""
    def to_toml(self) -> str:
        """TOML that Scene.from_toml reads back to this scene."""
    def __getitem__(self, key: str) -> Any:
        """The value at a key path: "fluid.viscosity", "rod.0.twists"."""
    def __setitem__(self, key: str, value: Any) -> None:
        """Set a key path; validated as a scene file is."""
    def add_rod(
        self,
        positions: _F64,
        triads: Optional[_F64] = None,
        closed: bool = False,
        replace: Union[int, str, None] = None,
        **keys: Any,
    ) -> None:
        """Add a rod whose centreline is `positions` (n, 3) and, optionally,
        triads (n, 3, 3) with triads[k, a] = D^(a+1); the other keys of a
        rod table (bend_modulus, twist_modulus, shear_modulus,
        stretch_modulus, name, ...) by name. `replace` puts it in the place
        of a rod (index or name)."""
    @property
    def name(self) -> str: ...
    @property
    def key(self) -> str: ...
    @property
    def steps(self) -> int:
        """Steps to the scene's time.end."""
    def warnings(self) -> list[str]: ...
    def copy(self) -> "Scene": ...
    def __eq__(self, other: object) -> bool: ...

class Rod:
    """One rod of a simulation. Every array is a copy of the state when read."""

    @property
    def name(self) -> str: ...
    @property
    def closed(self) -> bool: ...
    @property
    def ds(self) -> float:
        """Unstressed length per segment, cm."""
    def __len__(self) -> int: ...
    @property
    def positions(self) -> _F64:
        """X_k, cm, shape (n, 3)."""
    @property
    def triads(self) -> _F64:
        """Shape (n, 3, 3): triads[k, a] is D^(a+1) at point k."""
    @property
    def velocities(self) -> _F64:
        """U_k, cm/s, (n, 3), of the last step (zeros before the first)."""
    @property
    def angular_velocities(self) -> _F64:
        """W_k, rad/s, (n, 3), of the last step (zeros before the first)."""
    external_force: Optional[_F64]
    """Point forces, dyne, (n, 3), applied every step until changed."""
    external_torque: Optional[_F64]
    """Point torques, dyne·cm, (n, 3), applied every step until changed."""

class Rods:
    def __len__(self) -> int: ...
    def __getitem__(self, key: Union[int, str]) -> Rod: ...
    def __iter__(self) -> Iterator[Rod]: ...
    def names(self) -> list[str]: ...

class Simulation:
    """A scene stepped from Python: the step and checks of `ibrod run`,
    without its files."""

    def __init__(
        self,
        scene: Scene,
        backend: str = "auto",
        adapter: Optional[str] = None,
        fft: Optional[str] = None,
    ) -> None:
        """backend: "auto" | "cpu" (f64) | "gpu" (f32); adapter: part of a
        GPU's name; fft: "auto" | "stockham" | "vkfft"."""
    @staticmethod
    def resume(
        path: _Path,
        backend: str = "auto",
        adapter: Optional[str] = None,
        fft: Optional[str] = None,
    ) -> "Simulation":
        """From a checkpoint file, or a run directory's newest checkpoint."""
    def step(self, n: int = 1) -> None:
        """Take n steps with the GIL released; Ctrl-C raises
        KeyboardInterrupt between steps."""
    @property
    def time(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def scene(self) -> Scene: ...
    @property
    def backend(self) -> str: ...
    @property
    def rods(self) -> Rods: ...
    def fluid_velocity(self) -> _F64:
        """u, cm/s, (N, N, N, 3): u[i, j, k] at (i h, j h, k h). A copy."""
    def diagnostics(self) -> dict[str, Union[int, float, None]]:
        """The diagnostics.csv row of the present state."""
    def checkpoint(self, path: _Path) -> None:
        """Write the state to `path` (whole or not at all)."""
    def render(self, size: Optional[Tuple[int, int]] = None) -> npt.NDArray[np.uint8]:
        """The frame `ibrod run` writes, (H, W, 4) RGBA; size = (W, H)."""
    def _repr_png_(self) -> bytes: ...

def run(
    scene: Scene,
    out: _Path,
    backend: str = "auto",
    adapter: Optional[str] = None,
    fft: Optional[str] = None,
    steps: Optional[int] = None,
    end: Optional[float] = None,
    force: bool = False,
) -> dict[str, Any]:
    """Exactly `ibrod run`: the same files in `out`; returns run.json."""
