"""Michell's instability of a twisted ring, as a parameter study in a loop.

A closed rod with p turns of twist buckles out of its plane when
|p| > √3 a/a3 (Michell 1889; Goriely 2006): for each p and twist-to-bend
ratio a3/a this runs the `quick` ring from its small perturbation, measures
the growth rate σ of its distance from a circle (a fit of log(deviation)
over the run's second half), and prints the table against the criterion.

    python examples/python/michell_study.py            # 12 cases, ~2 min on 2 cores
    python examples/python/michell_study.py --steps 50 --twists 3 6 --ratios 0.5 1
"""

import argparse
import math

import numpy as np

import ibrod


def deviation(x):
    """RMS distance of the points from the best-fit circle, over its radius."""
    c = x.mean(axis=0)
    d = x - c
    normal = np.linalg.svd(d, full_matrices=False)[2][2]
    height = d @ normal
    r = np.linalg.norm(d - np.outer(height, normal), axis=1)
    return math.sqrt(np.mean((r - r.mean()) ** 2 + height**2)) / r.mean()


def growth_rate(twists, ratio, steps, samples=20):
    scene = ibrod.Scene.builtin("quick")
    scene["rod.0.twists"] = twists
    scene["rod.0.twist_modulus"] = ratio * scene["rod.0.bend_modulus"]
    sim = ibrod.Simulation(scene, backend="cpu")
    t, amp = [], []
    every = max(1, steps // samples)
    while sim.steps < steps:
        sim.step(min(every, steps - sim.steps))
        t.append(sim.time)
        amp.append(deviation(sim.rods[0].positions))
    half = len(t) // 2
    slope = np.polyfit(t[half:], np.log(amp[half:]), 1)[0] if len(t) - half >= 2 else float("nan")
    return slope, amp[-1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--twists", type=int, nargs="+", default=[2, 3, 4, 5])
    ap.add_argument("--ratios", type=float, nargs="+", default=[0.5, 2 / 3, 1.0])
    ap.add_argument("--steps", type=int, default=1500)
    args = ap.parse_args()
    bend = ibrod.Scene.builtin("quick")["rod.0.bend_modulus"]
    rows = []
    print(f"{'p':>3} {'a3/a':>6} {'σ (1/s)':>10} {'deviation':>10}  Michell   measured")
    for p in args.twists:
        for ratio in args.ratios:
            sigma, amp = growth_rate(p, ratio, args.steps)
            theory = abs(p) > math.sqrt(3) * bend / (ratio * bend)
            rows.append((p, ratio, sigma, theory))
            print(f"{p:>3} {ratio:>6.3f} {sigma:>10.4f} {amp:>10.2e}  {'unstable' if theory else 'stable':8}  "
                  f"{'grows' if sigma > 0 else 'decays'}")
    table = np.array([(p, r, s) for p, r, s, _ in rows])
    agree = sum((s > 0) == th for _, _, s, th in rows)
    print(f"\n{agree} of {len(rows)} cases agree with |p| > √3 a/a3; σ from {table[:, 2].min():.4f} to {table[:, 2].max():.4f} 1/s")


if __name__ == "__main__":
    main()
