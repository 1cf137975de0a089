#!/usr/bin/env python3
"""Reference implementations of pgrad's benchmark workloads, for `scripts/bench.sh`.

The same algorithms, networks, step sizes and episode cap as `pgrad bench` (CartPole-v1 physics
with a 200-step cap, gamma 0.99, SGD):

  ac-mlp64            one-step actor-critic, MLP 64 policy and value, alpha 2^-12 / 2^-12
  reinforce-mlp128-episode   REINFORCE with baseline, MLP 128, one batched update per episode,
                      alpha_theta 2^-12, alpha_w 2^-9
  reinforce-mlp128-step      the same with per-step updates (Algorithm 1 literally)
  reinforce-linear-step      NumPy: linear softmax policy + uncoupled Fourier value (M = 15),
                      per-step updates, alpha_theta 0.01, alpha_w 0.001 (a notebook's implementation)

Each prints one JSON line: {"workload", "steps", "seconds", "steps_per_second"}. Pinned versions:
torch 2.5.1, gymnasium 1.2.2 (see scripts/bench.sh).
"""
import argparse
import json
import time

import gymnasium as gym
import numpy as np

GAMMA = 0.99
CAP = 200


def discounted_returns(rewards):
    """G_t = sum_k gamma^(k-t-1) R_k for every t of an episode."""
    g, returns = 0.0, []
    for r in reversed(rewards):
        g = r + GAMMA * g
        returns.append(g)
    return returns[::-1]


def make_env(seed):
    env = gym.make("CartPole-v1", max_episode_steps=CAP)
    env.reset(seed=seed)
    return env


def torch_workload(name, episodes, seed):
    import torch
    import torch.nn as nn

    torch.set_num_threads(1)
    torch.manual_seed(seed)
    hidden = 64 if name == "ac-mlp64" else 128

    def mlp(n_out):
        net = nn.Sequential(nn.Linear(4, hidden), nn.ReLU(), nn.Linear(hidden, n_out))
        for m in net:
            if isinstance(m, nn.Linear):
                nn.init.xavier_uniform_(m.weight)
                nn.init.zeros_(m.bias)
        return net

    policy, value = mlp(2), mlp(1)
    if name == "ac-mlp64":
        a_theta, a_w = 2.0 ** -12, 2.0 ** -12
    else:
        a_theta, a_w = 2.0 ** -12, 2.0 ** -9
    opt_pi = torch.optim.SGD(policy.parameters(), lr=a_theta)
    opt_v = torch.optim.SGD(value.parameters(), lr=a_w)
    env = make_env(seed)
    rng = np.random.default_rng(seed)
    steps = 0
    start = time.perf_counter()
    for _ in range(episodes):
        obs, _ = env.reset()
        if name == "ac-mlp64":
            i_factor = 1.0
            while True:
                s = torch.as_tensor(obs, dtype=torch.float32)
                logits = policy(s)
                probs = torch.softmax(logits, -1)
                a = int(rng.random() >= float(probs[0]))
                obs2, r, term, trunc, _ = env.step(a)
                steps += 1
                v = value(torch.stack([s, torch.as_tensor(obs2, dtype=torch.float32)]))
                v_next = 0.0 if term else float(v[1])
                delta = r + GAMMA * v_next - float(v[0])
                loss = -(i_factor * delta) * torch.log_softmax(logits, -1)[a] - delta * v[0, 0]
                opt_pi.zero_grad()
                opt_v.zero_grad()
                loss.backward()
                opt_pi.step()
                opt_v.step()
                i_factor *= GAMMA
                obs = obs2
                if term or trunc:
                    break
        else:
            states, actions, rewards = [], [], []
            while True:
                s = torch.as_tensor(obs, dtype=torch.float32)
                with torch.no_grad():
                    p0 = float(torch.softmax(policy(s), -1)[0])
                a = int(rng.random() >= p0)
                obs, r, term, trunc, _ = env.step(a)
                steps += 1
                states.append(s)
                actions.append(a)
                rewards.append(r)
                if term or trunc:
                    break
            returns = discounted_returns(rewards)
            if name == "reinforce-mlp128-episode":
                x = torch.stack(states)
                v = value(x)[:, 0]
                delta = torch.as_tensor(returns, dtype=torch.float32) - v.detach()
                gt = torch.as_tensor([GAMMA ** t for t in range(len(rewards))], dtype=torch.float32)
                logp = torch.log_softmax(policy(x), -1)[torch.arange(len(actions)), torch.as_tensor(actions)]
                loss = -(gt * delta * logp).sum() - (delta * v).sum()
                opt_pi.zero_grad()
                opt_v.zero_grad()
                loss.backward()
                opt_pi.step()
                opt_v.step()
            else:
                for t, (s, a) in enumerate(zip(states, actions)):
                    v = value(s)[0]
                    delta = returns[t] - float(v)
                    loss = -(GAMMA ** t * delta) * torch.log_softmax(policy(s), -1)[a] - delta * v
                    opt_pi.zero_grad()
                    opt_v.zero_grad()
                    loss.backward()
                    opt_pi.step()
                    opt_v.step()
    return steps, time.perf_counter() - start


def numpy_linear_reinforce(episodes, seed, order=15):
    lo = np.array([-2.4, -3.0, -0.2094395, -3.5])
    hi = -lo
    k = np.arange(1, order + 1)

    def phi(s):
        z = np.clip((s - lo) / (hi - lo), 0.0, 1.0)
        return np.concatenate([[1.0], np.cos(np.pi * np.outer(z, k)).ravel()])

    theta = np.zeros((2, 4))
    w = np.zeros(1 + 4 * order)
    env = make_env(seed)
    rng = np.random.default_rng(seed)
    steps = 0
    start = time.perf_counter()
    for _ in range(episodes):
        obs, _ = env.reset()
        states, actions, rewards = [], [], []
        while True:
            h = theta @ obs
            p = np.exp(h - h.max())
            p /= p.sum()
            a = int(rng.random() >= p[0])
            states.append(obs)
            actions.append(a)
            obs, r, term, trunc, _ = env.step(a)
            rewards.append(r)
            steps += 1
            if term or trunc:
                break
        returns = discounted_returns(rewards)
        for t, (s, a) in enumerate(zip(states, actions)):
            f = phi(s)
            delta = returns[t] - w @ f
            w += 0.001 * delta * f
            h = theta @ s
            p = np.exp(h - h.max())
            p /= p.sum()
            grad = -np.outer(p, s)
            grad[a] += s
            theta += 0.01 * GAMMA ** t * delta * grad
    return steps, time.perf_counter() - start


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("workload", choices=["ac-mlp64", "reinforce-mlp128-episode", "reinforce-mlp128-step", "reinforce-linear-step"])
    ap.add_argument("--episodes", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    if args.workload == "reinforce-linear-step":
        steps, secs = numpy_linear_reinforce(args.episodes, args.seed)
    else:
        steps, secs = torch_workload(args.workload, args.episodes, args.seed)
    print(json.dumps({"workload": args.workload, "steps": steps, "seconds": secs, "steps_per_second": steps / secs}))


if __name__ == "__main__":
    main()
