#!/usr/bin/env python3
"""Train PPO or SAC (Stable-Baselines3) on biped/Biped-v1 with the RL Zoo's Walker2d settings,
and test the policy with the frozen-walk test of `biped learn` (bench/peers/confirm.py).

    python bench/peers/train.py --algo ppo --seed 1 --sim-hours 1 --out bench/peers/runs/ppo-seed1

Hyperparameters: rl-baselines3-zoo, `hyperparams/ppo.yml` and `hyperparams/sac.yml`, entries
`Walker2d-v4`, at commit 22e3ff2450fd92033f7f032915e1f64894a09584 of
https://github.com/DLR-RM/rl-baselines3-zoo (the same values as the PyPI package rl_zoo3 2.9.2).
PPO's entry is its tuned one; SAC's is `*mujoco-defaults` (learning_starts 10000, the rest
SB3's defaults). The zoo's `n_timesteps` (1e6) is replaced by the budget in simulated time.

The budget counts simulated time of training episodes: `--sim-hours 1` is 360,000 control
periods of 10 ms. A frozen-walk test (3 walks of the scenario's target time, deterministic
actions, learning off) runs after every training episode that was itself a target walk (as
`learn --sim` confirms one) and every `--check-every-sim-min` simulated minutes; the first one
passed ends training. Its own walks are not counted in the training time; they are reported.

Writes OUT/summary.json (the figures), OUT/checks.csv (every frozen-walk test) and
OUT/episodes.csv (every training episode). The model itself (OUT/model.zip) is not committed.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import pathlib
import platform
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import confirm  # noqa: E402

ZOO = {
    "source": "https://github.com/DLR-RM/rl-baselines3-zoo, hyperparams/{algo}.yml, Walker2d-v4",
    "commit": "22e3ff2450fd92033f7f032915e1f64894a09584",
    "ppo": {
        "normalize": True,
        "n_envs": 1,
        "policy": "MlpPolicy",
        "batch_size": 32,
        "n_steps": 512,
        "gamma": 0.99,
        "learning_rate": 5.05041e-05,
        "ent_coef": 0.000585045,
        "clip_range": 0.1,
        "n_epochs": 20,
        "gae_lambda": 0.95,
        "max_grad_norm": 1,
        "vf_coef": 0.871923,
    },
    "sac": {
        "policy": "MlpPolicy",
        "learning_starts": 10000,
    },
}


def versions() -> dict[str, str]:
    import gymnasium
    import stable_baselines3
    import torch

    import biped_gym  # noqa: F401

    try:
        from importlib.metadata import version

        biped = version("biped-gym")
    except Exception:  # pragma: no cover - only for the record
        biped = "unknown"
    return {
        "python": platform.python_version(),
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "gymnasium": gymnasium.__version__,
        "numpy": np.__version__,
        "biped_gym": biped,
        "torch_threads": str(torch.get_num_threads()),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--algo", choices=["ppo", "sac"], required=True)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--sim-hours", type=float, default=1.0, help="training budget in simulated hours")
    ap.add_argument("--scenario", default=None, help="scenario file (default: the embedded paper scenario)")
    ap.add_argument("--check-every-sim-min", type=float, default=10.0)
    ap.add_argument("--walks", type=int, default=3, help="frozen walks in a test")
    ap.add_argument("--threads", type=int, default=1, help="torch threads")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()

    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    import biped_gym

    torch.set_num_threads(args.threads)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    make_kwargs = {} if args.scenario is None else {"scenario": args.scenario}

    def make():
        return Monitor(gym.make(biped_gym.ENV_ID, **make_kwargs))

    venv = DummyVecEnv([make])
    venv.seed(args.seed)
    hp = dict(ZOO[args.algo])
    policy = hp.pop("policy")
    if args.algo == "ppo":
        normalize = hp.pop("normalize")
        hp.pop("n_envs")
        if normalize:
            venv = VecNormalize(venv, gamma=hp["gamma"])
        model = PPO(policy, venv, seed=args.seed, verbose=0, device="cpu", **hp)
    else:
        model = SAC(policy, venv, seed=args.seed, verbose=0, device="cpu", **hp)

    probe = gym.make(biped_gym.ENV_ID, **make_kwargs).unwrapped
    dt = probe.control_period_s
    target_s = probe.duration_s
    budget_steps = int(round(args.sim_hours * 3600.0 / dt))
    check_every = int(round(args.check_every_sim_min * 60.0 / dt))
    started = time.monotonic()
    eval_seed = 1_000_000 + args.seed

    def policy_fn(obs: np.ndarray) -> np.ndarray:
        if isinstance(model.get_env(), VecNormalize):
            obs = model.get_env().normalize_obs(obs)
        action, _ = model.predict(obs, deterministic=True)
        return action

    state = {
        "checks": [],
        "episodes": [],
        "confirmed": None,
        "longest_frozen_s": 0.0,
        "longest_frozen_walking_s": 0.0,
        "longest_training_walk_s": 0.0,
        "eval_sim_s": 0.0,
        "eval_wall_s": 0.0,
        "next_check": check_every,
    }

    def write_summary(steps_done: int, finished: bool) -> dict:
        summary = {
            "algo": args.algo,
            "seed": args.seed,
            "scenario": probe.scenario_name,
            "finished": finished,
            "budget_sim_h": args.sim_hours,
            "trained_sim_h": steps_done * dt / 3600.0,
            "trained_steps": steps_done,
            "target_walk_s": target_s,
            "frozen_walks_per_test": args.walks,
            "confirmed": state["confirmed"] is not None,
            "sim_h_to_confirmed_walk": state["confirmed"]["training_sim_h"] if state["confirmed"] else None,
            "wall_s_to_confirmed_walk": state["confirmed"]["training_wall_s"] if state["confirmed"] else None,
            "longest_frozen_walk_s": state["longest_frozen_s"],
            # The longest frozen walk that also covered half its commanded distance (a
            # standing robot can last the 80 s without walking).
            "longest_frozen_walking_s": state["longest_frozen_walking_s"],
            "longest_training_walk_s": state["longest_training_walk_s"],
            "training_episodes": len(state["episodes"]),
            "frozen_tests": len(state["checks"]),
            "frozen_test_sim_s": state["eval_sim_s"],
            "frozen_test_wall_s": state["eval_wall_s"],
            "wall_s_total": time.monotonic() - started,
            "hyperparameters": {"source": ZOO["source"].format(algo=args.algo), "commit": ZOO["commit"], **ZOO[args.algo]},
            "reward_weights": probe.reward_weights,
            "versions": versions(),
            "command": " ".join([os.path.relpath(sys.argv[0])] + sys.argv[1:]),
        }
        (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        for name, rows in (("checks.csv", state["checks"]), ("episodes.csv", state["episodes"])):
            if rows:
                with open(out / name, "w", newline="") as f:
                    w = csv.DictWriter(f, fieldnames=list(rows[0]))
                    w.writeheader()
                    w.writerows(rows)
        return summary

    def frozen_test(steps_done: int, why: str) -> bool:
        t0 = time.monotonic()
        walks = confirm.frozen_walks(policy_fn, args.walks, eval_seed, make_kwargs)
        wall = time.monotonic() - t0
        state["eval_wall_s"] += wall
        state["eval_sim_s"] += sum(w["walk_s"] for w in walks)
        passed = all(w["target_walk"] for w in walks)
        longest = max(w["walk_s"] for w in walks)
        state["longest_frozen_s"] = max(state["longest_frozen_s"], longest)
        moving = [w["walk_s"] for w in walks if w["walked"]]
        state["longest_frozen_walking_s"] = max([state["longest_frozen_walking_s"], *moving])
        row = {
            "training_sim_h": steps_done * dt / 3600.0,
            "training_wall_s": time.monotonic() - started - state["eval_wall_s"],
            "why": why,
            "walks_s": " ".join(f"{w['walk_s']:.2f}" for w in walks),
            "walked": " ".join(str(int(w["walked"])) for w in walks),
            "failures": " ".join(str(w["failure"]) for w in walks),
            "odometry_m": " ".join(f"{w['odometry_m']:.2f}" for w in walks),
            "passed": passed,
        }
        state["checks"].append(row)
        print(f"[{args.algo} seed {args.seed}] frozen test at {row['training_sim_h']:.3f} sim h ({why}): {row['walks_s']} s, walked {row['walked']}", flush=True)
        if passed and state["confirmed"] is None:
            state["confirmed"] = row
        write_summary(steps_done, finished=False)
        return passed

    class Watch(BaseCallback):
        def _on_step(self) -> bool:
            steps = self.num_timesteps
            for info, done in zip(self.locals["infos"], self.locals["dones"]):
                if not done:
                    continue
                ep = info.get("episode")  # Monitor's
                summary = info.get("episode_summary") or {}
                walk_s = float(ep["l"]) * dt if ep else 0.0
                state["longest_training_walk_s"] = max(state["longest_training_walk_s"], walk_s)
                state["episodes"].append({"end_sim_h": steps * dt / 3600.0, "walk_s": walk_s, "return": float(ep["r"]) if ep else 0.0,
                                          "failure": info.get("failure"), "target_walk": bool(summary.get("target_walk", False))})
                if summary.get("target_walk") and frozen_test(steps, "training walk reached the target"):
                    return False
            if steps >= state["next_check"]:
                state["next_check"] += check_every
                if frozen_test(steps, "periodic"):
                    return False
            return True

    model.learn(total_timesteps=budget_steps, callback=Watch(), progress_bar=False)
    steps_done = model.num_timesteps
    if state["confirmed"] is None and (not state["checks"] or state["checks"][-1]["training_sim_h"] < steps_done * dt / 3600.0):
        frozen_test(steps_done, "end of budget")
    model.save(out / "model.zip")
    if isinstance(model.get_env(), VecNormalize):
        model.get_env().save(str(out / "vecnormalize.pkl"))
    summary = write_summary(steps_done, finished=True)
    print(json.dumps({k: summary[k] for k in ("algo", "seed", "confirmed", "sim_h_to_confirmed_walk", "longest_frozen_walk_s", "trained_sim_h", "wall_s_total")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
