#!/usr/bin/env python3
"""The frozen-walk test of `biped learn`, for any policy on biped/Biped-v1: N walks (3 by
default) of the scenario's target time (80 s), deterministic actions, no learning; a walk
passes as `learn --sim` counts a target walk (`EpisodeSummary::walked`): the whole target time
without failure and at least half the commanded distance by encoder odometry.

    python bench/peers/confirm.py --model bench/peers/runs/ppo-seed1   # a trained SB3 model
    python bench/peers/confirm.py --stand                               # the standing pose

Exit 0 when every walk passed, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
from typing import Callable

import numpy as np


def frozen_walks(policy: Callable[[np.ndarray], np.ndarray], walks: int, seed: int, make_kwargs: dict | None = None) -> list[dict]:
    """Run `walks` episodes from `reset(seed=seed)` on, actions from `policy(obs)`."""
    import gymnasium as gym

    import biped_gym

    env = gym.make(biped_gym.ENV_ID, **(make_kwargs or {}))
    results = []
    obs, _ = env.reset(seed=seed)
    for n in range(walks):
        if n > 0:
            obs, _ = env.reset()
        while True:
            action = np.asarray(policy(obs[None, :] if obs.ndim == 1 else obs)).reshape(-1)
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                results.append(info["episode_summary"])
                break
    env.close()
    return results


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--model", help="a train.py output directory (model.zip, vecnormalize.pkl)")
    g.add_argument("--stand", action="store_true", help="hold the standing pose (action 0)")
    ap.add_argument("--walks", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1_000_001)
    ap.add_argument("--scenario", default=None)
    args = ap.parse_args()
    kwargs = {} if args.scenario is None else {"scenario": args.scenario}
    if args.stand:
        def policy(obs):
            return np.zeros(6)
    else:
        d = pathlib.Path(args.model)
        summary = json.loads((d / "summary.json").read_text())
        from stable_baselines3 import PPO, SAC

        model = (PPO if summary["algo"] == "ppo" else SAC).load(d / "model.zip", device="cpu")
        norm = None
        if (d / "vecnormalize.pkl").exists():
            import pickle

            with open(d / "vecnormalize.pkl", "rb") as f:
                norm = pickle.load(f)
            norm.training = False

        def policy(obs):
            if norm is not None:
                obs = norm.normalize_obs(obs)
            return model.predict(obs, deterministic=True)[0]
    walks = frozen_walks(policy, args.walks, args.seed, kwargs)
    for w in walks:
        print(json.dumps(w))
    return 0 if all(w["target_walk"] for w in walks) else 1


if __name__ == "__main__":
    sys.exit(main())
