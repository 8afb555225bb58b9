"""What `sim.step(n)` costs against the command line's steps: the same
scene and step count through `ibrod run` (its own steps/s from run.json;
its outputs cut to one row and one snapshot at the end, and no frames, so
both do the same work) and through the package, as one `step(n)` and as
n calls of `step(1)`; best of `--repeat`.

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
    scene = ibrod.Scene.builtin(args.scene)
    for key, value in (("output.diagnostics_every", args.steps), ("output.rod_every", args.steps),
                       ("output.frames_every", 0)):
        scene[key] = value
    cli, one, many = [], [], []
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "scene.toml")
        with open(path, "w") as f:
            f.write(scene.to_toml())
        for i in range(args.repeat):
            out = os.path.join(d, f"run{i}")
            subprocess.run([args.ibrod, "run", path, "--backend", args.backend, "--steps", str(args.steps),
                            "--out", out], check=True, capture_output=True)
            with open(os.path.join(out, "run.json")) as f:
                cli.append(json.load(f)["steps_per_second"])
            sim = ibrod.Simulation(scene, backend=args.backend)
            t = time.perf_counter()
            sim.step(args.steps)
            one.append(args.steps / (time.perf_counter() - t))
            sim = ibrod.Simulation(scene, backend=args.backend)
            t = time.perf_counter()
            for _ in range(args.steps):
                sim.step(1)
            many.append(args.steps / (time.perf_counter() - t))
    print(f"scene {args.scene}, {args.steps} steps, backend {sim.backend}")
    print(f"| path | steps/s (best of {args.repeat}) | ms/step | / CLI |")
    print("|---|---|---|---|")
    best = max(cli)
    for name, v in (("ibrod run (CLI)", best), ("sim.step(n)", max(one)), ("sim.step(1), n times", max(many))):
        print(f"| {name} | {v:.1f} | {1000 / v:.3f} | {v / best:.3f} |")


if __name__ == "__main__":
    main()
