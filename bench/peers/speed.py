#!/usr/bin/env python3
"""Where SAC's time goes on this machine: the environment's steps per second with random
actions, SB3 SAC's gradient steps per second on one torch thread (the RL Zoo's Walker2d
settings: SB3's defaults, batch 256, a 256 x 256 MLP), and a 256 x 256 matrix product's rate.

    python bench/peers/speed.py

The numbers quoted in results/archive/README.md (the peers, 2026-12-21) came from this script.
"""

import time

import gymnasium as gym
import torch

import biped_gym


def main() -> None:
    env = gym.make(biped_gym.ENV_ID)
    env.reset(seed=1)
    n, t = 0, time.time()
    while n < 3000:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        n += 1
        if terminated or truncated:
            env.reset()
    print(f"environment: {n / (time.time() - t):.0f} steps/s (random actions)")

    torch.set_num_threads(1)
    a, b = torch.randn(256, 256), torch.randn(256, 256)
    t = time.time()
    for _ in range(200):
        a @ b
    print(f"256 x 256 matrix product: {200 / (time.time() - t):.0f} per second, one thread")

    from stable_baselines3 import SAC

    model = SAC("MlpPolicy", env, learning_starts=100, seed=1)
    model.learn(200)
    t = time.time()
    model.train(gradient_steps=200, batch_size=256)
    print(f"SB3 SAC: {200 / (time.time() - t):.1f} gradient steps/s, one torch thread")


if __name__ == "__main__":
    main()
