#!/usr/bin/env python3
"""Read pgrad run folders' TensorBoard logs with TensorBoard's own reader (EventAccumulator) and
compare them with the runs' episodes.csv and updates.csv.

    python3 scripts/check_tensorboard.py RUN_DIR [RUN_DIR ...]

Needs the `tensorboard` package (pip install tensorboard); pgrad itself never runs Python. Exits
1 if a log differs from its records, 2 if tensorboard is missing or a folder holds no log.
"""

import csv
import math
import os
import sys


def close(a, b):
    """A record (f64) against TensorBoard's f32 copy of it."""
    if math.isnan(a):
        return math.isnan(b)
    return abs(a - b) <= 1e-6 * max(1.0, abs(a))


def rows(path):
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def compare(events, records, tag, what, step_column, value_column):
    """Each record logged once, in order, at its step, with its value: the problems found."""
    if len(events) != len(records):
        return [f"{len(events)} {tag} events for {len(records)} {what}s"]
    for ev, row in zip(events, records):
        if ev.step != int(row[step_column]) or not close(float(row[value_column]), ev.value):
            return [f"{what} {row[what]}: step {ev.step} value {ev.value} vs {row}"]
    return []


def check(run):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    tb = os.path.join(run, "tb")
    files = sorted(f for f in os.listdir(tb) if f.startswith("events.out.tfevents.")) if os.path.isdir(tb) else []
    if not files:
        print(f"{run}: no TensorBoard log in tb/", file=sys.stderr)
        sys.exit(2)
    acc = EventAccumulator(tb, size_guidance={"scalars": 0, "tensors": 0})
    acc.Reload()
    tags = acc.Tags()
    problems = []

    episodes = rows(os.path.join(run, "episodes.csv"))
    returns = acc.Scalars("episode/return") if "episode/return" in tags["scalars"] else []
    problems += compare(returns, episodes, "episode/return", "episode", "cumulative_steps", "return")

    updates = rows(os.path.join(run, "updates.csv"))
    loss_tag = next((t for t in ("train/policy_loss", "train/policy_gradient_loss") if t in tags["scalars"]), None)
    logged = acc.Scalars(loss_tag) if loss_tag else []
    problems += compare(logged, updates, loss_tag, "update", "timesteps", "policy_loss")

    steps = [e.step for tag in tags["scalars"] for e in acc.Scalars(tag)]
    config = acc.Tensors("config") if "config" in tags["tensors"] else []
    if len(config) != 1:
        problems.append(f"{len(config)} config text summaries")

    mean = acc.Scalars("rollout/ep_rew_mean")[-1].value if "rollout/ep_rew_mean" in tags["scalars"] else float("nan")
    print(
        f"{run}: {len(files)} event file(s), {len(tags['scalars'])} scalar tags, "
        f"{len(returns)} episodes (last rollout/ep_rew_mean {mean:.2f}), {len(logged)} updates, "
        f"steps {min(steps, default=0)}..{max(steps, default=0)}, config text {len(config)}: "
        + ("OK" if not problems else "DIFFERS")
    )
    for p in problems:
        print(f"  {p}")
    return not problems


def main():
    if len(sys.argv) < 2:
        print(__doc__.strip(), file=sys.stderr)
        sys.exit(2)
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        print("check_tensorboard.py needs the tensorboard package: pip install tensorboard", file=sys.stderr)
        sys.exit(2)
    ok = all([check(run) for run in sys.argv[1:]])
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
