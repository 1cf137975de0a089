#!/usr/bin/env python3
"""Record Gymnasium CartPole-v1 / Acrobot-v1 / MountainCar-v0 / MountainCarContinuous-v0 / Pendulum-v1
transitions for `pgrad verify-env`.

Each row is the raw float64 physical state *before* `action` is taken at step `t`, followed by the
reward and the terminated flag that step returned. Floats are written with repr(), the shortest
string that round-trips, so pgrad reads back exactly the state Gymnasium held.

Actions mix a simple heuristic with uniform random choices (fixed seeds), so that episodes are
long, reach the terminal condition, and visit fast-moving states, not only the first few steps
of a falling pole.

    python3 -m venv .venv && .venv/bin/pip install gymnasium==1.2.2 numpy==2.4.6
    .venv/bin/python scripts/record_gym.py tests/data
"""
import csv
import math
import sys
from pathlib import Path

import gymnasium as gym  # pinned: gymnasium==1.2.2
import numpy as np  # pinned: numpy==2.4.6 (NumPy 2's promotion rules, NEP 50)

GYMNASIUM_VERSION = "1.2.2"
NUMPY_VERSION = "2.4.6"


def cartpole_heuristic(state):
    # Push towards the side the pole is falling to: a crude balancer that survives for a while.
    _, _, theta, theta_dot = state
    return 1 if theta + 0.5 * theta_dot > 0 else 0


def acrobot_heuristic(state):
    # Pump energy: torque in the direction of the second joint's velocity (reaches the goal).
    return 2 if state[3] > 0 else 0


def mountain_car_heuristic(state):
    # Push the way the car moves: pumps energy and reaches the flag in about 100-120 steps.
    return 2 if state[1] >= 0 else 0


def continuous_mountain_car_heuristic(state):
    # Full force the way the car moves, now and then beyond the bounds (the environment clips
    # the force; the action cost is on the action as given).
    return 1.3 if state[1] >= 0 else -1.0


def pendulum_heuristic(state):
    # Push with the swing, torques up to 2.5 (clipped to 2 by the environment).
    theta, theta_dot = state
    return float(np.clip(2.5 * np.sign(theta_dot) if theta_dot != 0 else 1.0, -2.5, 2.5))


def record(env_id, columns, heuristic, episodes, random_share, seed, path, box=None):
    """`box`: (low, high) to draw a random float32 action from (a continuous action space), with
    bounds wider than the environment's so that some actions are clipped."""
    env = gym.make(env_id)
    rng = np.random.default_rng(seed)
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["episode", "t"] + columns + ["action", "reward", "terminated"])
        for episode in range(episodes):
            env.reset(seed=seed + episode)
            t = 0
            while True:
                state = [float(v) for v in env.unwrapped.state]
                if box is not None:
                    if rng.random() < random_share[episode % len(random_share)]:
                        u = rng.uniform(box[0], box[1])
                    else:
                        u = heuristic(state)
                    action = np.array([u], dtype=np.float32)
                    written = repr(float(action[0]))
                elif rng.random() < random_share[episode % len(random_share)]:
                    action = int(rng.integers(env.action_space.n))
                    written = action
                else:
                    action = heuristic(state)
                    written = action
                _, reward, terminated, truncated, _ = env.step(action)
                w.writerow([episode, t] + [repr(v) for v in state]
                           + [written, repr(float(reward)), int(terminated)])
                t += 1
                if terminated or truncated:
                    break
    env.close()


def main():
    if gym.__version__ != GYMNASIUM_VERSION or np.__version__ != NUMPY_VERSION:
        sys.exit(f"expected gymnasium {GYMNASIUM_VERSION} and numpy {NUMPY_VERSION}, "
                 f"found {gym.__version__} and {np.__version__}")
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "tests/data")
    out.mkdir(parents=True, exist_ok=True)
    record("CartPole-v1", ["x", "x_dot", "theta", "theta_dot"], cartpole_heuristic,
           episodes=8, random_share=[1.0, 0.3, 0.1], seed=0,
           path=out / "gym_cartpole_v1.csv")
    record("Acrobot-v1", ["theta1", "theta2", "theta1_dot", "theta2_dot"], acrobot_heuristic,
           episodes=6, random_share=[0.1, 0.3, 1.0], seed=100,
           path=out / "gym_acrobot_v1.csv")
    # Episodes that reach the flag (mostly the heuristic) and that the 200-step limit cuts
    # (all random), some hitting the left wall.
    record("MountainCar-v0", ["position", "velocity"], mountain_car_heuristic,
           episodes=6, random_share=[0.0, 0.2, 1.0], seed=200,
           path=out / "gym_mountaincar_v0.csv")
    # Reaching the goal (the heuristic) and cut at 999 steps (random forces), actions in ±1.5.
    record("MountainCarContinuous-v0", ["position", "velocity"], continuous_mountain_car_heuristic,
           episodes=4, random_share=[0.0, 1.0], seed=300, box=(-1.5, 1.5),
           path=out / "gym_mountaincarcontinuous_v0.csv")
    # Never terminal: every episode is cut at 200 steps; torques in ±3.
    record("Pendulum-v1", ["theta", "theta_dot"], pendulum_heuristic,
           episodes=6, random_share=[0.0, 0.5, 1.0], seed=400, box=(-3.0, 3.0),
           path=out / "gym_pendulum_v1.csv")


if __name__ == "__main__":
    main()
