#!/usr/bin/env bash
# The report benchmark of BENCHMARKS.md: 4 methods (REINFORCE and actor-critic, linear and MLP)
# × 5 tasks × 10 seeds of short runs, then `pgrad report` with 50,000 replications, timed; then
# the same aggregates and probabilities of improvement by rliable (scripts/rliable_reference.py),
# timed, where rliable is installed.
#
#   PGRAD=target/release/pgrad WORK_DIR=/tmp/report-bench bash scripts/bench_report.sh
set -euo pipefail
PGRAD=${PGRAD:-target/release/pgrad}
WORK=${WORK_DIR:-/tmp/report-bench}
mkdir -p "$WORK"
methods=()
for algo in reinforce actor-critic; do
  for param in linear mlp; do
    name="$algo-$param"
    dirs=()
    for env in cartpole acrobot short-corridor mountain-car pendulum; do
      out="$WORK/$name/$env"
      [ -d "$out/runs" ] || "$PGRAD" sweep --quiet --env "$env" --algo "$algo" --param "$param" \
        --alpha-theta 2^-10 --alpha-w 2^-8 --fourier-order 3 --episodes 10 --seeds 0..10 --out "$out" > /dev/null
      dirs+=("$out")
    done
    methods+=(--method "$name=$(IFS=,; echo "${dirs[*]}")")
  done
done
start=$(date +%s.%N)
"$PGRAD" report "${methods[@]}" --reps 50000 --out "$WORK/report" > /dev/null
end=$(date +%s.%N)
echo "pgrad report: $(echo "$end - $start" | bc) s (4 methods x 5 tasks x 10 runs, 50000 replications)"
if python3 -c "import rliable" 2> /dev/null; then
  python3 "$(dirname "$0")/rliable_reference.py" "$WORK/report" --reps 50000 | tail -1
fi
