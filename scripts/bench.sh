#!/usr/bin/env bash
# pgrad against PyTorch and NumPy implementations of the same workloads, on this machine, in one
# go: pgrad and the references alternate, REPEATS rounds, and the medians are compared.
#
#   scripts/bench.sh                  (EPISODES=300 REPEATS=3 BACKENDS=ndarray,flex VENV=.venv-bench)
#
# Installs torch 2.5.1, gymnasium 1.2.2 and numpy into $VENV on first use (PyPI).
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${VENV:-.venv-bench}
EPISODES=${EPISODES:-300}
REPEATS=${REPEATS:-3}
BACKENDS=${BACKENDS:-ndarray,flex}
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q torch==2.5.1 gymnasium==1.2.2 numpy
fi
cargo build --release --quiet
OUT=$(mktemp -d)
for r in $(seq "$REPEATS"); do
  echo "round $r/$REPEATS" >&2
  target/release/pgrad bench --episodes "$EPISODES" --repeats 1 --backend "$BACKENDS" --suite solo --json > "$OUT/pgrad_$r.json"
  for w in ac-mlp64 reinforce-mlp128-episode reinforce-mlp128-step reinforce-linear-step; do
    "$VENV/bin/python" scripts/bench_reference.py "$w" --episodes "$EPISODES"
  done > "$OUT/reference_$r.jsonl"
done
"$VENV/bin/python" - "$OUT" "$REPEATS" "$EPISODES" <<'PY'
import json, statistics, sys, platform, subprocess
out, repeats, episodes = sys.argv[1], int(sys.argv[2]), sys.argv[3]
pg, ref = {}, {}
for r in range(1, repeats + 1):
    for row in json.load(open(f"{out}/pgrad_{r}.json"))["solo"]:
        pg.setdefault((row["workload"], row["backend"]), []).append(row["steps_per_second"])
    for line in open(f"{out}/reference_{r}.jsonl"):
        row = json.loads(line)
        ref.setdefault(row["workload"], []).append(row["steps_per_second"])
pairs = {
    "actor-critic, MLP 64": ("ac-mlp64", "PyTorch"),
    "REINFORCE, MLP 128, --update episode": ("reinforce-mlp128-episode", "PyTorch"),
    "REINFORCE, MLP 128, --update step": ("reinforce-mlp128-step", "PyTorch per-step"),
    "REINFORCE, linear M=15, --update step": ("reinforce-linear-step", "NumPy per-step"),
    "REINFORCE, linear M=15, --update episode": ("reinforce-linear-step", "NumPy per-step"),
}
import torch, numpy, gymnasium
print(f"Measured {subprocess.run(['date', '-u', '+%Y-%m-%d %H:%M UTC'], capture_output=True, text=True).stdout.strip()} on {platform.processor() or platform.machine()}, "
      f"{subprocess.run(['nproc'], capture_output=True, text=True).stdout.strip()} cores; torch {torch.__version__}, numpy {numpy.__version__}, gymnasium {gymnasium.__version__}; "
      f"{repeats} alternating rounds of {episodes} episodes per workload; medians.\n")
print("| workload | pgrad backend | pgrad steps/s | reference | reference steps/s | ratio |")
print("|---|---|---|---|---|---|")
for (w, b), v in pg.items():
    if w not in pairs:
        continue  # the rollout workloads' reference is Stable-Baselines3: scripts/bench_sb3.sh
    rw, rname = pairs[w]
    p, q = statistics.median(v), statistics.median(ref[rw])
    print(f"| {w} | {b} | {p:.0f} | {rname} | {q:.0f} | {p / q:.1f}× |")
PY
rm -rf "$OUT"
