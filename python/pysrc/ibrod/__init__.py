"""ibrod: elastic rods with twist and bend in a viscous incompressible fluid.

The generalized immersed boundary method (Lim, Ferent, Wang & Peskin 2008):
Kirchhoff rods that apply force and torque to the fluid, move with the
interpolated fluid velocity and turn with its angular velocity, in a
periodic box solved by FFT, on a GPU (f32) or the CPU (f64).

    import ibrod
    scene = ibrod.Scene.builtin("quick")
    sim = ibrod.Simulation(scene, backend="cpu")
    sim.step(100)
    x = sim.rods[0].positions          # (n, 3) float64, a copy

Library messages go to the standard `logging` module, logger "ibrod".
"""

from ._ibrod import (
    Rod,
    Rods,
    Scene,
    SceneError,
    Simulation,
    SimulationError,
    __version__,
    adapters,
    builtins,
    run,
)

__all__ = [
    "Rod",
    "Rods",
    "Scene",
    "SceneError",
    "Simulation",
    "SimulationError",
    "__version__",
    "adapters",
    "builtins",
    "run",
]
