"""A rod of any initial shape, from numpy: a trefoil knot relaxing in the
fluid, its writhe and elastic energy as it goes, and the last frame.

    python examples/python/custom_shape.py [--steps 2000] [--png trefoil.png]
"""

import argparse

import numpy as np

import ibrod


def trefoil(n=160, scale=0.9, centre=5.0):
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    x = np.sin(t) + 2 * np.sin(2 * t)
    y = np.cos(t) - 2 * np.cos(2 * t)
    z = -np.sin(3 * t)
    return centre + scale * np.stack([x, y, z], axis=1)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--png", default=None, help="write the last frame here (needs a GPU adapter; a software one will do)")
    args = ap.parse_args()
    scene = ibrod.Scene.builtin("quick")
    # The trefoil takes the ring's place: a closed rod, the same moduli.
    scene.add_rod(trefoil(), closed=True, name="trefoil", replace=0,
                  bend_modulus=0.3, twist_modulus=0.2, shear_modulus=54.0, stretch_modulus=54.0)
    sim = ibrod.Simulation(scene, backend="cpu")
    print(f"{'t (s)':>7} {'writhe':>8} {'energy':>10}")
    for _ in range(5):
        sim.step(args.steps // 5)
        d = sim.diagnostics()
        print(f"{sim.time:>7.2f} {d['writhe']:>8.4f} {d['elastic_energy']:>10.4f}")
    if args.png:
        with open(args.png, "wb") as f:
            f.write(sim._repr_png_())
        print(f"frame written to {args.png}")


if __name__ == "__main__":
    main()
