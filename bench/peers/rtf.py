#!/usr/bin/env python3
"""Real-time factor of biped/Biped-v1 beside `biped sim` (issue 14: within 20 %).

Both hold the standing pose for the same simulated time on the same scenario: `biped sim
--controller stand --duration D` (its summary.json's `real_time_factor`: simulated seconds over
the wall time of its control loop, which also records a trajectory row per period), and the
Gymnasium environment made with `gymnasium.make` (its checker and order wrappers included), fed
the action 0 (= the standing pose) from Python, timed over `reset` and every `step`. Runs are
interleaved, `--repeats` of each; medians are reported.

    python bench/peers/rtf.py --biped target/release/biped --out bench/peers/rtf.json
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np


def biped_sim_rtf(binary: str, duration: float, scenario: str | None) -> float:
    with tempfile.TemporaryDirectory() as d:
        cmd = [binary, "--quiet", "sim", "--controller", "stand", "--duration", str(duration), "--out", d]
        if scenario:
            cmd += ["--scenario", scenario]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        return json.loads((pathlib.Path(d) / "summary.json").read_text())["real_time_factor"]


def env_rtf(duration: float, scenario: str | None) -> tuple[float, float]:
    import gymnasium as gym

    import biped_gym

    env = gym.make(biped_gym.ENV_ID, **({} if scenario is None else {"scenario": scenario}))
    dt = env.unwrapped.control_period_s
    steps = int(round(duration / dt))
    action = np.zeros(6, dtype=np.float32)
    t0 = time.perf_counter()
    env.reset(seed=1)
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            raise SystemExit("the standing pose fell or the episode ended during the benchmark")
    wall = time.perf_counter() - t0
    env.close()
    return steps * dt / wall, wall / steps * 1e6


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--biped", default="target/release/biped")
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scenario", default=None)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    sim, env, us = [], [], []
    for _ in range(args.repeats):
        sim.append(biped_sim_rtf(args.biped, args.duration, args.scenario))
        r, u = env_rtf(args.duration, args.scenario)
        env.append(r)
        us.append(u)
    result = {
        "duration_s": args.duration,
        "repeats": args.repeats,
        "biped_sim_rtf": sim,
        "env_rtf": env,
        "env_us_per_step": us,
        "biped_sim_rtf_median": statistics.median(sim),
        "env_rtf_median": statistics.median(env),
        "ratio_env_to_sim": statistics.median(env) / statistics.median(sim),
        "load": os.getloadavg(),
    }
    print(json.dumps(result, indent=2))
    if args.out:
        pathlib.Path(args.out).write_text(json.dumps(result, indent=2) + "\n")
    return 0 if result["ratio_env_to_sim"] >= 0.8 else 1


if __name__ == "__main__":
    sys.exit(main())
