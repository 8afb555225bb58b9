"""An external force from your own model: a straight open rod pulled at
one end by a force that follows the end (here a spring to a point that
moves at constant speed), the rest of the rod dragged through the fluid.

    python examples/python/pulled_rod.py [--steps 1000]
"""

import argparse

import numpy as np

import ibrod


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--every", type=int, default=10, help="steps between updates of the force")
    args = ap.parse_args()
    n = 41
    line = np.stack([np.linspace(3.0, 7.0, n), np.full(n, 5.0), np.full(n, 5.0)], axis=1)
    scene = ibrod.Scene.builtin("quick")
    scene.add_rod(line, name="line", replace=0,
                  bend_modulus=0.3, twist_modulus=0.2, shear_modulus=54.0, stretch_modulus=54.0)
    sim = ibrod.Simulation(scene, backend="cpu")
    rod = sim.rods["line"]
    k, speed = 0.5, 0.05  # dyne/cm, cm/s: a soft spring to a target moving in +y
    print(f"{'t (s)':>7} {'end y':>8} {'middle y':>9} {'force':>8}")
    while sim.steps < args.steps:
        x = rod.positions
        target = np.array([7.0, 5.0 + speed * sim.time, 5.0])
        f = np.zeros((n, 3))
        f[-1] = k * (target - x[-1])
        rod.external_force = f  # applied every step until changed
        sim.step(min(args.every, args.steps - sim.steps))
        if sim.steps % (args.steps // 5 or 1) == 0:
            x = rod.positions
            print(f"{sim.time:>7.2f} {x[-1, 1]:>8.4f} {x[n // 2, 1]:>9.4f} {np.linalg.norm(f[-1]):>8.4f}")


if __name__ == "__main__":
    main()
