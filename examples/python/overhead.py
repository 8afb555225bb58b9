"""What `sim.step(n)` costs against the command line's steps: the same
scene and step count through `ibrod run` (its own steps/s from run.json,
outputs on) and through the package (no outputs), best of `--repeat`.

    python examples/python/overhead.py [--scene quick] [--steps 2000] [--backend cpu]
"""

import argparse
import json
import os
import shutil
import subprocess
import tempfile
import time

import ibrod


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="quick")
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--backend", default="cpu")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--ibrod", default=os.environ.get("IBROD_BIN") or shutil.which("ibrod") or "target/release/ibrod")
    args = ap.parse_args()
    cli, py = [], []
    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory() as d:
            subprocess.run([args.ibrod, "run", args.scene, "--backend", args.backend, "--steps", str(args.steps),
                            "--out", os.path.join(d, "run")], check=True, capture_output=True)
            with open(os.path.join(d, "run", "run.json")) as f:
                cli.append(json.load(f)["steps_per_second"])
        sim = ibrod.Simulation(ibrod.Scene.builtin(args.scene), backend=args.backend)
        t = time.perf_counter()
        sim.step(args.steps)
        py.append(args.steps / (time.perf_counter() - t))
    print(f"scene {args.scene}, {args.steps} steps, backend {sim.backend}")
    print(f"| path | steps/s (best of {args.repeat}) | ms/step |")
    print("|---|---|---|")
    for name, v in (("ibrod run (CLI)", max(cli)), ("Simulation.step (Python)", max(py))):
        print(f"| {name} | {v:.1f} | {1000 / v:.3f} |")
    print(f"Python / CLI: {max(py) / max(cli):.3f}")


if __name__ == "__main__":
    main()
