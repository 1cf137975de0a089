#!/usr/bin/env python3
"""The same report computed by rliable (google-research/rliable), to check pgrad's numbers against
rliable's definitions and to time both.

    pip install rliable
    python3 scripts/rliable_reference.py REPORT_DIR [--reps 50000]

Reads REPORT_DIR/scores.csv (written by `pgrad report`), computes the four aggregates (IQM, median,
mean, optimality gap) of every method and P(X > Y) of every pair with rliable's stratified bootstrap,
prints them beside pgrad's aggregates.csv and probability_of_improvement.csv, and the seconds each took.
rliable draws from NumPy's global RNG, so its intervals match pgrad's in distribution, not digit for
digit; the point estimates must be equal.
"""
import argparse
import csv
import time
from collections import defaultdict

import numpy as np
from rliable import library as rly
from rliable import metrics


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("report")
    parser.add_argument("--reps", type=int, default=50000)
    args = parser.parse_args()
    rows = read(f"{args.report}/scores.csv")
    by = defaultdict(lambda: defaultdict(list))
    for r in rows:
        by[r["method"]][r["task"]].append(float(r["normalized"]))
    methods = list(dict.fromkeys(r["method"] for r in rows))
    tasks = list(dict.fromkeys(r["task"] for r in rows))
    # rliable's matrices are runs × tasks: every task needs the same run count.
    scores = {m: np.array([by[m][t] for t in tasks]).T for m in methods}

    def aggregates(x):
        return np.array([
            metrics.aggregate_iqm(x),
            metrics.aggregate_median(x),
            metrics.aggregate_mean(x),
            metrics.aggregate_optimality_gap(x),
        ])

    np.random.seed(0)
    start = time.perf_counter()
    point, interval = rly.get_interval_estimates(scores, aggregates, reps=args.reps)
    seconds_aggregates = time.perf_counter() - start
    pairs = {f"{x},{y}": (scores[x], scores[y]) for i, x in enumerate(methods) for y in methods[i + 1:]}
    start = time.perf_counter()
    poi_point, poi_interval = rly.get_interval_estimates(pairs, metrics.probability_of_improvement, reps=args.reps)
    seconds_poi = time.perf_counter() - start

    ours = {(r["method"], r["metric"]): r for r in read(f"{args.report}/aggregates.csv")}
    names = ["iqm", "median", "mean", "optimality_gap"]
    print("method,metric,rliable_estimate,rliable_lower,rliable_upper,pgrad_estimate,pgrad_lower,pgrad_upper")
    for m in methods:
        for k, name in enumerate(names):
            o = ours[(m, name)]
            print(f"{m},{name},{point[m][k]:.6f},{interval[m][0][k]:.6f},{interval[m][1][k]:.6f},"
                  f"{float(o['estimate']):.6f},{float(o['lower']):.6f},{float(o['upper']):.6f}")
    ours_poi = {(r["x"], r["y"]): r for r in read(f"{args.report}/probability_of_improvement.csv")}
    print("x,y,rliable_estimate,rliable_lower,rliable_upper,pgrad_estimate,pgrad_lower,pgrad_upper")
    for key in pairs:
        x, y = key.split(",")
        o = ours_poi[(x, y)]
        lo, hi = np.ravel(poi_interval[key])
        print(f"{x},{y},{float(np.ravel(poi_point[key])[0]):.6f},{lo:.6f},{hi:.6f},"
              f"{float(o['estimate']):.6f},{float(o['lower']):.6f},{float(o['upper']):.6f}")
    print(f"rliable seconds: aggregates {seconds_aggregates:.2f}, probability of improvement {seconds_poi:.2f}, "
          f"total {seconds_aggregates + seconds_poi:.2f} ({len(methods)} methods x {len(tasks)} tasks, {args.reps} replications)")


if __name__ == "__main__":
    main()
