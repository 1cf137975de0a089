#!/usr/bin/env bash
# pgrad's A2C or PPO against Stable-Baselines3's own, on this machine, in one go: the zoo's
# CartPole-v1 run, pgrad on one core (ndarray and flex) and SB3 with one torch thread
# alternating, REPEATS rounds; medians of the training wall seconds.
#
#   scripts/bench_sb3.sh                   (WORKLOAD=a2c REPEATS=3 PYTHON=python3)
#   WORKLOAD=ppo scripts/bench_sb3.sh
#
# a2c: 8 envs, 5e5 steps, SB3's defaults. ppo: 8 envs, 1e5 steps, n_steps 32, batch 256, λ 0.8,
# γ 0.98, 20 epochs, lr and clip linear from 1e-3 and 0.2. TIMESTEPS overrides the budget.
# Needs stable-baselines3 (2.9.2 here), torch and gymnasium importable by $PYTHON; pgrad never
# uses them. The greedy scores (20 episodes) of both are printed beside the times.
set -euo pipefail
cd "$(dirname "$0")/.."
WORKLOAD=${WORKLOAD:-a2c}
REPEATS=${REPEATS:-3}
PYTHON=${PYTHON:-python3}
case "$WORKLOAD" in
  a2c) TIMESTEPS=${TIMESTEPS:-5e5}
       FLAGS=(--algo a2c --envs 8 --max-steps 500) ;;
  ppo) TIMESTEPS=${TIMESTEPS:-1e5}
       FLAGS=(--algo ppo --envs 8 --max-steps 500 --n-steps 32 --batch-size 256 --gae-lambda 0.8
              --gamma 0.98 --n-epochs 20 --learning-rate lin_0.001 --clip-range lin_0.2) ;;
  *) echo "WORKLOAD is a2c or ppo, not $WORKLOAD" >&2; exit 2 ;;
esac
"$PYTHON" -c "import stable_baselines3" 2>/dev/null || {
  echo "stable-baselines3 is not importable by $PYTHON: pip install stable-baselines3==2.9.2" >&2
  exit 1
}
cargo build --release --quiet
OUT=$(mktemp -d)
for r in $(seq "$REPEATS"); do
  echo "round $r/$REPEATS" >&2
  for b in ndarray flex; do
    taskset -c 0 target/release/pgrad train "${FLAGS[@]}" --timesteps "$TIMESTEPS" \
      --seed "$r" --backend "$b" --quiet --out "$OUT/pgrad_${b}_$r" > /dev/null
    target/release/pgrad evaluate "$OUT/pgrad_${b}_$r" --episodes 20 > "$OUT/pgrad_${b}_$r.eval"
  done
  taskset -c 0 "$PYTHON" scripts/sb3_reference.py "$WORKLOAD-cartpole" --seed "$r" --timesteps "$TIMESTEPS" >> "$OUT/sb3.jsonl"
done
"$PYTHON" - "$OUT" "$REPEATS" "$WORKLOAD" <<'PY'
import json, re, statistics, sys
out, repeats, workload = sys.argv[1], int(sys.argv[2]), sys.argv[3].upper()
sb3 = [json.loads(l) for l in open(f"{out}/sb3.jsonl")]
t_sb3 = statistics.median(r["seconds"] for r in sb3)
print(f"SB3 {workload}, {sb3[0]['steps']} steps: median {t_sb3:.1f} s over {repeats} rounds; "
      f"greedy means {[round(r['greedy_mean'], 1) for r in sb3]}")
print("| pgrad backend | median s | min–max s | SB3 s / pgrad s | greedy means (20 episodes) |")
print("|---|---|---|---|---|")
for b in ("ndarray", "flex"):
    secs, scores = [], []
    for r in range(1, repeats + 1):
        summary = json.load(open(f"{out}/pgrad_{b}_{r}/summary.json"))
        secs.append(summary["wall_seconds"])
        scores.append(float(re.search(r"return (-?[0-9.]+)", open(f"{out}/pgrad_{b}_{r}.eval").read()).group(1)))
    m = statistics.median(secs)
    print(f"| {b} | {m:.2f} | {min(secs):.2f}–{max(secs):.2f} | {t_sb3 / m:.1f}× | {scores} |")
PY
rm -rf "$OUT"
