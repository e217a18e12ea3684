"""How fast MuJoCo steps Gymnasium's Walker2d-v5 model, for the real-time-factor comparison in
results/BENCHMARKS.md ("The 2 ms step against MuJoCo's Walker2d").

The model is Gymnasium's own `walker2d_v5.xml` (RK4 integrator, 2 ms timestep), loaded
directly: no Gymnasium environment, observation or reward code is timed, only `mujoco.mj_step`.
The walker is driven as an RL agent drives it, so that contacts and falls happen as in
training: a new uniformly random action every `frame_skip` = 4 steps (Walker2d-v5's default),
and a reset (to the initial pose plus the environment's 5e-3 noise) whenever the environment
would end the episode (torso height outside [0.8, 2] m or angle outside [-1, 1] rad).

Four loops, each run for `--seconds` of wall time after a warm-up:
- `python_loop`: one `mj_step(model, data)` call per physics step, from Python.
- `nstep_frame_skip`: `mj_step(model, data, nstep=4)` per action, as Gymnasium's
  `MujocoEnv.do_simulation` does it.
- `nstep_1000`: `mj_step(model, data, nstep=1000)`, the action held for 2 s of simulated time
  and no reset checks in between: a tight C loop.
- `nstep_50000`: `mj_step(model, data, nstep=50000)`, one call for 100 s of simulated time
  from a reset, one random action held: MuJoCo's tightest loop, Python's share of it nil. The
  walker falls within the first seconds and lies on the floor, its contacts resting, for the
  rest of the call.

The real-time factor is steps per second times the model's own timestep, over the loop's whole
run. Prints one JSON object (with the versions) on stdout.

    /work/venv/bin/python bench/mujoco/walker2d_rtf.py --seconds 5
    /work/venv/bin/python bench/mujoco/walker2d_rtf.py --seconds 5 --loops nstep_50000
"""

import argparse
import json
import os
import platform
import time

import gymnasium
import mujoco
import numpy as np

FRAME_SKIP = 4
HEALTHY_Z = (0.8, 2.0)
HEALTHY_ANGLE = (-1.0, 1.0)
RESET_NOISE = 5e-3


def load():
    path = os.path.join(
        os.path.dirname(gymnasium.__file__), "envs", "mujoco", "assets", "walker2d_v5.xml"
    )
    model = mujoco.MjModel.from_xml_path(path)
    return path, model, mujoco.MjData(model)


def reset(model, data, rng):
    mujoco.mj_resetData(model, data)
    data.qpos[:] = model.qpos0 + rng.uniform(-RESET_NOISE, RESET_NOISE, model.nq)
    data.qvel[:] = rng.uniform(-RESET_NOISE, RESET_NOISE, model.nv)
    mujoco.mj_forward(model, data)


def healthy(data):
    z, angle = data.qpos[1], data.qpos[2]
    return HEALTHY_Z[0] < z < HEALTHY_Z[1] and HEALTHY_ANGLE[0] < angle < HEALTHY_ANGLE[1]


TIGHT_NSTEP = 50000
LOOPS = ["python_loop", "nstep_frame_skip", "nstep_1000", "nstep_50000"]


def run(loop, model, data, rng, seconds):
    """Step with `loop` for about `seconds` of wall time; return (steps, wall s, resets)."""
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    steps, resets = 0, 0
    start = time.perf_counter()
    while True:
        block_steps = 0
        if loop == "nstep_50000":
            reset(model, data, rng)
            resets += 1
            data.ctrl[:] = rng.uniform(lo, hi)
            mujoco.mj_step(model, data, nstep=TIGHT_NSTEP)
            block_steps = TIGHT_NSTEP
        else:
            # Check the clock once per 1000 steps, so the check costs nothing measurable.
            for _ in range(1000 // (FRAME_SKIP if loop != "nstep_1000" else 1000)):
                data.ctrl[:] = rng.uniform(lo, hi)
                if loop == "python_loop":
                    for _ in range(FRAME_SKIP):
                        mujoco.mj_step(model, data)
                    block_steps += FRAME_SKIP
                elif loop == "nstep_frame_skip":
                    mujoco.mj_step(model, data, nstep=FRAME_SKIP)
                    block_steps += FRAME_SKIP
                else:
                    mujoco.mj_step(model, data, nstep=1000)
                    block_steps += 1000
                if not healthy(data):
                    reset(model, data, rng)
                    resets += 1
        steps += block_steps
        wall = time.perf_counter() - start
        if wall >= seconds:
            return steps, wall, resets


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="wall time per loop")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument(
        "--loops", default=",".join(LOOPS), help=f"comma-separated, of {', '.join(LOOPS)}"
    )
    args = ap.parse_args()
    path, model, data = load()
    dt = model.opt.timestep
    rng = np.random.default_rng(args.seed)
    out = {
        "model": path,
        "timestep_s": dt,
        "integrator": mujoco.mjtIntegrator(model.opt.integrator).name,
        "mujoco": mujoco.__version__,
        "gymnasium": gymnasium.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "loops": {},
    }
    for loop in args.loops.split(","):
        if loop not in LOOPS:
            ap.error(f"unknown loop {loop!r}: one of {', '.join(LOOPS)}")
        reset(model, data, rng)
        run(loop, model, data, rng, min(1.0, args.seconds))  # warm-up
        reset(model, data, rng)
        steps, wall, resets = run(loop, model, data, rng, args.seconds)
        out["loops"][loop] = {
            "steps": steps,
            "wall_s": wall,
            "steps_per_s": steps / wall,
            "real_time_factor": steps * dt / wall,
            "resets": resets,
        }
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
