#!/usr/bin/env python3
"""Stable-Baselines3's own runs of what pgrad's rollout algorithms reproduce, for side-by-side
timing and scores (`scripts/bench_sb3.sh`). Needs stable-baselines3 (2.9.2 here) with torch and
gymnasium; pgrad never imports it.

  a2c-cartpole    the zoo's A2C CartPole-v1: 8 envs (DummyVecEnv), 5e5 steps, SB3's defaults
                  (MlpPolicy 64x64 tanh, RMSprop, lr 7e-4, n_steps 5, gamma 0.99, ent 0)
  ppo-cartpole    the zoo's PPO CartPole-v1: 8 envs, 1e5 steps, n_steps 32, batch 256, λ 0.8,
                  γ 0.98, 20 epochs, lr and clip linear from 1e-3 and 0.2
  ppo-acrobot     the zoo's PPO Acrobot-v1: VecNormalize, 16 envs, 1e6 steps, n_steps 256,
                  λ 0.94, 4 epochs
  ppo-mountaincar the zoo's PPO MountainCar-v0: VecNormalize, 16 envs, 1e6 steps, n_steps 16,
                  λ 0.98, 4 epochs
  ppo-pendulum    the zoo's PPO Pendulum-v1 without gSDE: 4 envs, 1e5 steps, n_steps 1024,
                  λ 0.95, γ 0.9, 10 epochs, lr 1e-3, a plain Gaussian (state-independent log σ)

One torch thread, as pgrad's one core. Prints one JSON line: {"workload", "seed", "steps",
"seconds", "steps_per_second", "greedy_mean", "greedy_std", "last100_mean"} (the greedy score over 20
episodes of the trained policy, as `pgrad evaluate --episodes 20` reports it, and the mean training
return of the last 100 episodes; with VecNormalize the evaluation uses the frozen observation
statistics and raw rewards).
"""
import argparse
import json
import time

import numpy as np
import torch
from stable_baselines3 import A2C, PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import VecNormalize


def linear(initial):
    """The zoo's lin_X: X times the fraction of the budget that remains."""
    return lambda progress_remaining: progress_remaining * initial


WORKLOADS = {
    "a2c-cartpole": dict(algo=A2C, env="CartPole-v1", n_envs=8, steps=500_000, kwargs=dict(ent_coef=0.0)),
    "ppo-cartpole": dict(algo=PPO, env="CartPole-v1", n_envs=8, steps=100_000, kwargs=dict(
        n_steps=32, batch_size=256, gae_lambda=0.8, gamma=0.98, n_epochs=20, ent_coef=0.0,
        learning_rate=linear(1e-3), clip_range=linear(0.2))),
    "ppo-acrobot": dict(algo=PPO, env="Acrobot-v1", n_envs=16, steps=1_000_000, normalize=True, kwargs=dict(
        n_steps=256, gae_lambda=0.94, gamma=0.99, n_epochs=4, ent_coef=0.0)),
    "ppo-mountaincar": dict(algo=PPO, env="MountainCar-v0", n_envs=16, steps=1_000_000, normalize=True, kwargs=dict(
        n_steps=16, gae_lambda=0.98, gamma=0.99, n_epochs=4, ent_coef=0.0)),
    "ppo-pendulum": dict(algo=PPO, env="Pendulum-v1", n_envs=4, steps=100_000, kwargs=dict(
        n_steps=1024, gae_lambda=0.95, gamma=0.9, n_epochs=10, ent_coef=0.0, learning_rate=1e-3,
        clip_range=0.2)),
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
    if w.get("normalize"):
        env = VecNormalize(env, gamma=w["kwargs"]["gamma"])
    model = w["algo"]("MlpPolicy", env, seed=args.seed, device="cpu", verbose=0, **w["kwargs"])
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    seconds = time.perf_counter() - start
    last100 = float(np.mean([e["r"] for e in model.ep_info_buffer]))
    eval_env = make_vec_env(w["env"], n_envs=1, seed=10_000 + args.seed)
    if w.get("normalize"):
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False, gamma=w["kwargs"]["gamma"])
        eval_env.obs_rms = env.obs_rms
    mean, std = evaluate_policy(model, eval_env, n_eval_episodes=20, deterministic=True)
    print(json.dumps({
        "workload": args.workload,
        "seed": args.seed,
        "steps": steps,
        "seconds": round(seconds, 2),
        "steps_per_second": round(steps / seconds, 1),
        "greedy_mean": float(mean),
        "greedy_std": float(std),
        "last100_mean": last100,
    }))


if __name__ == "__main__":
    main()
