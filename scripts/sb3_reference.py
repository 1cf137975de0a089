#!/usr/bin/env python3
"""Stable-Baselines3's own runs of what pgrad's rollout algorithms reproduce, for side-by-side
timing and scores (`scripts/bench_sb3.sh`). Needs stable-baselines3 (2.9.2 here) with torch and
gymnasium; pgrad never imports it.

  a2c-cartpole   the zoo's A2C CartPole-v1: 8 envs (DummyVecEnv), 5e5 steps, SB3's defaults
                 (MlpPolicy 64x64 tanh, RMSprop, lr 7e-4, n_steps 5, gamma 0.99, ent 0)

One torch thread, as pgrad's one core. Prints one JSON line: {"workload", "seed", "steps",
"seconds", "steps_per_second", "greedy_mean", "greedy_std"} (the greedy score over 20 episodes of
the trained policy, as `pgrad evaluate --episodes 20` reports it).
"""
import argparse
import json
import time

import numpy as np
import torch
from stable_baselines3 import A2C
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

WORKLOADS = {
    "a2c-cartpole": dict(algo=A2C, env="CartPole-v1", n_envs=8, steps=500_000, kwargs=dict(ent_coef=0.0)),
}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("workload", choices=sorted(WORKLOADS))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timesteps", type=float, help="override the workload's budget")
    args = parser.parse_args()
    torch.set_num_threads(1)
    w = WORKLOADS[args.workload]
    steps = int(args.timesteps or w["steps"])
    env = make_vec_env(w["env"], n_envs=w["n_envs"], seed=args.seed)
    model = w["algo"]("MlpPolicy", env, seed=args.seed, device="cpu", verbose=0, **w["kwargs"])
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    seconds = time.perf_counter() - start
    eval_env = make_vec_env(w["env"], n_envs=1, seed=10_000 + args.seed)
    mean, std = evaluate_policy(model, eval_env, n_eval_episodes=20, deterministic=True)
    print(json.dumps({
        "workload": args.workload,
        "seed": args.seed,
        "steps": steps,
        "seconds": round(seconds, 2),
        "steps_per_second": round(steps / seconds, 1),
        "greedy_mean": float(mean),
        "greedy_std": float(std),
    }))


if __name__ == "__main__":
    main()
