#!/usr/bin/env bash
# Regenerate every table and figure of the study's section 6 twice, and pgrad's additions:
#   results/book/    Sutton & Barto's boxes (pgrad's defaults) on the study's grids, episode counts
#                    and step sizes, 5 seeds where the study ran one;
#   results/study/   the same experiments as the study's code ran them (`--profile study`), Tables 1
#                    and 2 with 10 seeds beside the study's own numbers, the figures with 5 seeds, and
#                    an ablation: each of the study's choices off alone;
#   results/rollouts/ the methods researchers compare against, as Stable-Baselines3 and the zoo run
#                    them: A2C on CartPole-v1 and Acrobot-v1, PPO on CartPole-v1, Acrobot-v1,
#                    MountainCar-v0 and Pendulum-v1, 5 seeds, greedy evaluations;
#   results/family/  REINFORCE, actor-critic with traces, A2C and PPO on one budget of environment
#                    steps per task (CartPole-v1, Acrobot-v1, MountainCar-v0), 10 seeds, with the
#                    statistics of `pgrad report`.
#
#   scripts/reproduce.sh            everything
#   scripts/reproduce.sh --quick    the same pipeline with a few episodes and one or two seeds
#
# Environment: PGRAD (the binary; default: build target/release/pgrad), RESULTS_DIR (default
# results; for --quick, runs/reproduce-quick/results), WORK_DIR (run folders, default runs/reproduce; not committed), JOBS (default: all cores).
set -euo pipefail
cd "$(dirname "$0")/.."

QUICK=0
if [ "${1:-}" = "--quick" ]; then QUICK=1; elif [ -n "${1:-}" ]; then echo "usage: $0 [--quick]" >&2; exit 2; fi
if [ -z "${PGRAD:-}" ]; then
  cargo build --release --quiet
  PGRAD=target/release/pgrad
fi
WORK_ROOT=${WORK_DIR:-runs/reproduce}
RESULTS_ROOT=${RESULTS_DIR:-results}
# A quick run never overwrites the committed results.
if [ "$QUICK" = 1 ]; then WORK_ROOT="$WORK_ROOT-quick"; RESULTS_ROOT=${RESULTS_DIR:-$WORK_ROOT/results}; fi
JOBS=${JOBS:-$(nproc 2>/dev/null || echo 2)}
START=$(date +%s)

# Episode counts and seeds: the study's, or tiny ones for --quick. SEEDS10: the study's tables.
if [ "$QUICK" = 1 ]; then
  E200=6; E300=8; E600=9; E1000=10; E1500=12; E5000=15; SEEDS=0..2; SEEDS3=0..2; SEEDS10=0..2; SEEDS100=0..2; SMOOTH=3; CONFIRM=2
  T5E5=10000; T1E5=4096; T1E6=8192; TF5E5=4096; TF1E6=6144
else
  E200=200; E300=300; E600=600; E1000=1000; E1500=1500; E5000=5000; SEEDS=0..5; SEEDS3=0..3; SEEDS10=0..10; SEEDS100=0..100; SMOOTH=20; CONFIRM=10
  T5E5=500000; T1E5=100000; T1E6=1000000; TF5E5=500000; TF1E6=1000000
fi

# Which reproduction the functions below write: `part book` or `part study`.
part() {
  PART=$1
  WORK="$WORK_ROOT/$PART"; RESULTS="$RESULTS_ROOT/$PART"
  if [ "$PART" = study ]; then PROFILE=(--profile study); else PROFILE=(); fi
  mkdir -p "$RESULTS" "$WORK"
}

# The parts run in two passes. MODE=sweeps: every sweep, JOBS at a time, each on one core with its
# runs of one parameter shape as one batch (a batch's records are the same as its runs alone; one
# batch per core costs less CPU than a sweep's runs dealt over the cores). MODE=outputs: the
# tables and figures, from the finished sweeps.
MODE=sweeps
PIDS=()
log() { echo "[$(( $(date +%s) - START ))s] $*" >&2; }
sweep() { # sweep NAME ARGS...: a pgrad sweep into $WORK/NAME (5 seeds unless SWEEP_SEEDS says otherwise)
  local name=$1; shift
  [ "$MODE" = sweeps ] || return 0
  while [ "$(jobs -rp | wc -l)" -ge "$JOBS" ]; do wait -n; done
  log "$PART: sweep $name: $*"
  "$PGRAD" sweep --quiet --jobs 1 --vectorise auto --seeds "${SWEEP_SEEDS:-$SEEDS}" ${PROFILE[@]+"${PROFILE[@]}"} \
    --out "$WORK/$name" "$@" > "$WORK/$name.table.txt" &
  PIDS+=($!)
}
outputs() { [ "$MODE" = outputs ]; }
pgrad_table() { # pgrad_table ARGS...: `pgrad table` in the outputs pass
  if outputs; then "$PGRAD" table "$@" > /dev/null; fi
}
plot() { # plot OUTFILE ARGS...
  outputs || return 0
  local out=$1; shift
  "$PGRAD" plot --out "$RESULTS/$out" "$@" > /dev/null
  log "$PART: figure $out"
}
table() { # table NAME: copy a sweep's table into the results
  outputs || return 0
  cp "$WORK/$1/table.md" "$RESULTS/$1.md"
  cp "$WORK/$1/table.csv" "$RESULTS/$1.csv"
}
report() { # report NAME ARGS...: `pgrad report` into $RESULTS/NAME/, its folders given relative to $WORK
  outputs || return 0
  local name=$1; shift
  local out; out="$(cd "$RESULTS" && pwd)/$name"
  local bin; bin="$(cd "$(dirname "$PGRAD")" && pwd)/$(basename "$PGRAD")"
  (cd "$WORK" && "$bin" report --out "$out" "$@" > /dev/null)
  log "$PART: report $name"
}
best_rows() { # best_rows SWEEP K: a --method per configuration of the sweep's K best table rows
  outputs || return 0
  local prefix
  for prefix in $(awk -F, -v k="$2" 'NR > 1 && NR <= k + 1 { printf "M%s__at%s__aw%s\n", $5, $7, $8 }' "$WORK/$1/table.csv"); do
    printf -- "--method\n%s=%s\n" "$prefix" "$(cd "$WORK" && ls -d "$1/runs/${prefix}__s"* | paste -sd, -)"
  done
}
evaluation() { # evaluation: the study's conclusions by the statistics of pgrad report (#28)
  local rows=()
  if outputs; then mapfile -t rows < <(best_rows table1 3); fi
  # Table 1's three best rows with their tolerance intervals, and its best-of-sweep bias: the
  # selected row was re-run on fresh seeds by `sweep --confirm`.
  report report_table1_best_rows "${rows[@]}" --sweep table1
  # Linear against network, REINFORCE with baseline on CartPole (Fig. 5) and Acrobot (Fig. 13).
  report report_linear_vs_network --method linear=fig05_linear,fig13_linear --method network=fig05_mlp,fig13_mlp
  # REINFORCE against actor-critic, networks, by each run's last 100 episodes (their runs differ in
  # length): Figures 5 and 13 against the long actor-critic runs of Figures 9 and 15.
  report report_reinforce_vs_actor_critic --score last100 --method reinforce=fig05_mlp,fig13_mlp \
    --method actor-critic=fig09_cartpole_ac_long,fig15_acrobot_ac_long
}

merge() { # merge NAME DIRS...: one table of several sweeps, into the results
  local name=$1; shift
  pgrad_table "$@" --out "$WORK/$name"
  table "$name"
}
against_study() { # against_study NAME REFERENCE.csv: the sweep's table beside the study's numbers
  pgrad_table "$WORK/$1" --reference "$2" --out "$WORK/$1"
  table "$1"
  outputs || return 0
  cp "$WORK/$1/comparison.md" "$RESULTS/$1_vs_study.md"
  cp "$WORK/$1/comparison.csv" "$RESULTS/$1_vs_study.csv"
}
ablation() { # ablation NAME BASE-ARGS -- CHOICE...: the profile, then each CHOICE off alone, then the book
  local name=$1; shift
  local args=()
  while [ "$1" != -- ]; do args+=("$1"); shift; done
  shift
  local dirs=("$WORK/${name}_profile")
  sweep "${name}_profile" "${args[@]}"
  for c in "$@"; do
    if [ "$c" = adam ]; then
      sweep "${name}_without_adam" "${args[@]}" --optimizer sgd
      dirs+=("$WORK/${name}_without_adam")
    else
      sweep "${name}_without_$c" "${args[@]}" --without "$c"
      dirs+=("$WORK/${name}_without_$c")
    fi
  done
  local profile=("${PROFILE[@]}")
  PROFILE=()
  sweep "${name}_book" "${args[@]}"
  PROFILE=("${profile[@]}")
  dirs+=("$WORK/${name}_book")
  pgrad_table "${dirs[@]}" --baseline "$WORK/${name}_profile" --out "$WORK/$name"
  if outputs; then cp "$WORK/$name/ablation.md" "$RESULTS/$name.md"; fi
}

linear_vs_mlp() { # linear_vs_mlp TITLE: Figure 5, the study's best linear and neural REINFORCE
  sweep fig05_linear --env cartpole --algo reinforce --param linear --fourier-order 15 --alpha-theta 0.01 --alpha-w 0.001 --episodes $E1000
  sweep fig05_mlp --env cartpole --algo reinforce --param mlp --alpha-theta 2^-12 --alpha-w 2^-9 --episodes $E1000
  plot fig05_cartpole_linear_vs_mlp.png "$WORK/fig05_linear" "$WORK/fig05_mlp" --smooth $SMOOTH --band std --title "$1"
}
exploration() { # exploration THRESHOLD TITLE-SUFFIX: Figures 6 and 7
  local args=(--env cartpole --algo reinforce --param linear --fourier-order 15 --alpha-theta 0.01 --alpha-w 0.001 --episodes $E1500)
  sweep fig06_exploration "${args[@]}"
  sweep fig07_exploration_threshold "${args[@]}" --confidence-threshold "$1"
  plot fig06_exploration.png "$WORK/fig06_exploration" --kind exploration --smooth $SMOOTH \
    --title "Fig. 6: exploration without a confidence threshold$2 (mean of seeds)"
  plot fig07_exploration_threshold.png "$WORK/fig07_exploration_threshold" --kind exploration --smooth $SMOOTH \
    --title "Fig. 7: exploration with confidence threshold $1$2 (mean of seeds)"
  plot fig06_07_exploration_returns.png "$WORK/fig06_exploration" "$WORK/fig07_exploration_threshold" --smooth $SMOOTH --band std \
    --title "Figs. 6, 7: return with and without the confidence threshold$2"
}

book() {
# 6.1.1 CartPole, REINFORCE with baseline: Table 1 (linear) and Figures 3, 4 (neural).
sweep table1 --env cartpole --algo reinforce --param linear --fourier-order 5,15,30 \
  --alpha-theta 0.0001,0.001,0.01 --alpha-w 0.001,0.01,0.02 --episodes $E300 --confirm $CONFIRM
table table1
sweep fig03_cartpole_reinforce_mlp --env cartpole --algo reinforce --param mlp \
  --alpha-theta 2^-8,2^-10,2^-12,2^-14 --alpha-w 2^-6,2^-9 --episodes $E300
table fig03_cartpole_reinforce_mlp
plot fig03_cartpole_reinforce_mlp_smoothed.png "$WORK/fig03_cartpole_reinforce_mlp" --smooth $SMOOTH --band none \
  --title "Fig. 3: CartPole, REINFORCE with baseline, MLP 128: step sizes (smoothed, mean of seeds)"
plot fig04_cartpole_reinforce_mlp_raw.png "$WORK/fig03_cartpole_reinforce_mlp" --smooth 1 --band none \
  --title "Fig. 4: CartPole, REINFORCE with baseline, MLP 128: step sizes (raw, mean of seeds)"

# 6.1.2 Linear vs neural (Figure 5).
linear_vs_mlp "Fig. 5: CartPole, REINFORCE with baseline: linear vs neural"

# 6.1.3 Exploration (Figures 6, 7).
exploration 0.9 ""

# 6.2 CartPole, one-step actor-critic (Figures 8, 9, 10).
sweep fig08_cartpole_ac --env cartpole --algo actor-critic --param mlp \
  --alpha-theta 2^-10,2^-12,2^-14,2^-16 --alpha-w 2^-10,2^-13 --episodes $E300
table fig08_cartpole_ac
plot fig08_cartpole_ac.png "$WORK/fig08_cartpole_ac" --smooth $SMOOTH --band none \
  --title "Fig. 8: CartPole, one-step actor-critic, MLP 64: step sizes (smoothed, mean of seeds)"
for pair in "09 2^-12 2^-12" "10 2^-16 2^-13"; do
  set -- $pair
  sweep fig$1_cartpole_ac_long --env cartpole --algo actor-critic --param mlp --alpha-theta $2 --alpha-w $3 --episodes $E5000
  plot fig$1_cartpole_ac_long.png "$WORK/fig$1_cartpole_ac_long" --smooth $SMOOTH --band std \
    --title "Fig. $1: CartPole, actor-critic, α_θ=$2, α_w=$3, $E5000 episodes"
  plot fig$1_cartpole_ac_long_losses.png "$WORK/fig$1_cartpole_ac_long" --kind losses --smooth $SMOOTH --band std \
    --title "Fig. $1: CartPole, actor-critic, α_θ=$2, α_w=$3: losses"
done

# 6.3 Acrobot, REINFORCE with baseline (Figures 11, 12, Table 2, Figure 13).
sweep fig11_acrobot_reinforce_mlp --env acrobot --algo reinforce --param mlp \
  --alpha-theta 2^-12,2^-14 --alpha-w 2^-9,2^-11 --episodes $E300
table fig11_acrobot_reinforce_mlp
plot fig11_acrobot_reinforce_mlp_smoothed.png "$WORK/fig11_acrobot_reinforce_mlp" --smooth $SMOOTH --band none \
  --title "Fig. 11: Acrobot, REINFORCE with baseline, MLP 128: step sizes (smoothed, mean of seeds)"
plot fig12_acrobot_reinforce_mlp_raw.png "$WORK/fig11_acrobot_reinforce_mlp" --smooth 1 --band none \
  --title "Fig. 12: Acrobot, REINFORCE with baseline, MLP 128: step sizes (raw, mean of seeds)"
sweep table2 --env acrobot --algo reinforce --param linear --fourier-order 10,15 \
  --alpha-theta 0.1,0.3 --alpha-w 0.01,0.02 --episodes $E300
table table2
sweep fig13_linear --env acrobot --algo reinforce --param linear --fourier-order 15 --alpha-theta 0.1 --alpha-w 0.01 --episodes $E1500
sweep fig13_mlp --env acrobot --algo reinforce --param mlp --alpha-theta 2^-14 --alpha-w 2^-11 --episodes $E1500
plot fig13_acrobot_linear_vs_mlp.png "$WORK/fig13_linear" "$WORK/fig13_mlp" --smooth $SMOOTH --band std \
  --title "Fig. 13: Acrobot, REINFORCE with baseline: linear vs neural (the study's settings)"

# 6.4 Acrobot, one-step actor-critic (Figures 14, 15, 16); MLP 100.
sweep fig14_acrobot_ac --env acrobot --algo actor-critic --param mlp \
  --alpha-theta 2^-10,2^-12,2^-14,2^-16 --alpha-w 2^-12 --episodes $E300
table fig14_acrobot_ac
plot fig14_acrobot_ac.png "$WORK/fig14_acrobot_ac" --smooth $SMOOTH --band none \
  --title "Fig. 14: Acrobot, one-step actor-critic, MLP 100: step sizes (smoothed, mean of seeds)"
for pair in "15 2^-12 2^-12" "16 2^-16 2^-13"; do
  set -- $pair
  sweep fig$1_acrobot_ac_long --env acrobot --algo actor-critic --param mlp --alpha-theta $2 --alpha-w $3 --episodes $E1000
  plot fig$1_acrobot_ac_long.png "$WORK/fig$1_acrobot_ac_long" --smooth $SMOOTH --band std \
    --title "Fig. $1: Acrobot, actor-critic, α_θ=$2, α_w=$3, $E1000 episodes"
  plot fig$1_acrobot_ac_long_losses.png "$WORK/fig$1_acrobot_ac_long" --kind losses --smooth $SMOOTH --band std \
    --title "Fig. $1: Acrobot, actor-critic, α_θ=$2, α_w=$3: losses"
done

# 6.4.2 as the study ran it: the same long runs with its initialisation filter, side by side.
for pair in "15 2^-12 2^-12" "16 2^-16 2^-13"; do
  set -- $pair
  sweep fig$1_acrobot_ac_long_filtered --env acrobot --algo actor-critic --param mlp --alpha-theta $2 --alpha-w $3 \
    --init-filter 5 --episodes $E1000
  plot fig$1_acrobot_ac_long_filter.png "$WORK/fig$1_acrobot_ac_long" "$WORK/fig$1_acrobot_ac_long_filtered" --smooth $SMOOTH \
    --band std --title "Fig. $1: Acrobot, actor-critic, α_θ=$2, α_w=$3: without and with the initialisation filter"
done
pgrad_table "$WORK/fig15_acrobot_ac_long" "$WORK/fig15_acrobot_ac_long_filtered" "$WORK/fig16_acrobot_ac_long" \
  "$WORK/fig16_acrobot_ac_long_filtered" --out "$WORK/acrobot_init_filter"
table acrobot_init_filter

# Beyond the study: Acrobot presets that learn (time limits done right), each on every seed.
if [ "$QUICK" = 1 ]; then E500=10; else E500=500; fi
sweep acrobot_preset_linear_reinforce --env acrobot --algo reinforce --param linear --fourier-order 10 \
  --truncation bootstrap --no-gamma-t --alpha-theta 1e-5 --alpha-w 1e-3 --episodes $E1500
sweep acrobot_preset_linear_ac --env acrobot --algo actor-critic --param linear --fourier-order 10 \
  --alpha-theta 3e-3 --alpha-w 3e-3 --episodes $E500
sweep acrobot_preset_mlp_reinforce --env acrobot --algo reinforce --param mlp --update episode --optimizer adam \
  --truncation bootstrap --no-gamma-t --alpha-theta 1e-3 --alpha-w 1e-2 --episodes $E1500
sweep acrobot_coupled_ac --env acrobot --algo actor-critic --param linear --fourier-basis coupled --value-input state \
  --fourier-order 3 --alpha-theta 3e-3 --alpha-w 3e-3 --episodes $E500
pgrad_table "$WORK/acrobot_preset_linear_reinforce" "$WORK/acrobot_preset_linear_ac" "$WORK/acrobot_preset_mlp_reinforce" \
  "$WORK/acrobot_coupled_ac" "$WORK/fig13_linear" --out "$WORK/acrobot_presets"
table acrobot_presets
plot acrobot_presets.png "$WORK/acrobot_preset_linear_reinforce" "$WORK/acrobot_preset_linear_ac" \
  "$WORK/acrobot_preset_mlp_reinforce" "$WORK/fig13_linear" --smooth $SMOOTH --band std \
  --title "Acrobot: pgrad's presets against the study's linear REINFORCE"

# Beyond the study: MountainCar-v0 by linear actor-critic with eligibility traces, the policy and
# the value on one coupled Fourier basis (M = 7) of the state, the value zero-initialised (which
# is optimistic: every return is negative, so unvisited states look best), γ = 1.
sweep mountaincar_preset_ac_traces --env mountain-car --algo actor-critic --param linear --policy-features fourier \
  --fourier-basis coupled --fourier-order 7 --alpha-theta 0.003 --alpha-w 0.01 --lambda-theta 0.9 --lambda-w 0.9 \
  --gamma 1 --episodes $E500
table mountaincar_preset_ac_traces
plot mountaincar_preset_ac_traces.png "$WORK/mountaincar_preset_ac_traces" --smooth $SMOOTH --band std \
  --title "MountainCar-v0: linear actor-critic with traces, Fourier policy and value (mean ± std of seeds)"

# MountainCarContinuous-v0 by the Gaussian policy of S&B 13.7 (μ and ln σ linear in one coupled
# Fourier basis of the state, M = 3), actor-critic with traces, γ = 0.999: the preset on 5 seeds,
# and the search around it on 3 (M × α_θ × α_w).
MCC=(--env mountain-car-continuous --algo actor-critic --param linear --distribution gaussian --policy-features fourier
  --fourier-basis coupled --lambda-theta 0.9 --lambda-w 0.9 --gamma 0.999 --episodes $E200)
sweep mountaincarcontinuous_preset_gaussian "${MCC[@]}" --fourier-order 3 --alpha-theta 0.0003 --alpha-w 0.03
SWEEP_SEEDS=$SEEDS3 sweep mountaincarcontinuous_search "${MCC[@]}" --fourier-order 2,3,4 \
  --alpha-theta 0.0003,0.001,0.003 --alpha-w 0.01,0.03,0.1
table mountaincarcontinuous_preset_gaussian
table mountaincarcontinuous_search
plot mountaincarcontinuous_preset_gaussian.png "$WORK/mountaincarcontinuous_preset_gaussian" --smooth $SMOOTH --band std \
  --hline "90=Gymnasium's threshold" \
  --title "MountainCarContinuous-v0: Gaussian actor-critic with traces, Fourier features (mean ± std of seeds)"

# Pendulum-v1 by the Gaussian policy and one-step actor-critic, μ and ln σ linear in one coupled
# Fourier basis of (θ, θ̇) (M = 7), γ = 0.95: the preset on 5 seeds, the same for 1000 episodes
# and with traces (λ = 0.8) beside it, and the search on 3 seeds (M × α_θ × α_w, 45 settings).
PEN=(--env pendulum --algo actor-critic --param linear --distribution gaussian --policy-features fourier
  --fourier-basis coupled --value-input state --gamma 0.95)
sweep pendulum_preset_gaussian "${PEN[@]}" --fourier-order 7 --alpha-theta 0.001 --alpha-w 0.03 --episodes $E600
sweep pendulum_preset_long "${PEN[@]}" --fourier-order 7 --alpha-theta 0.001 --alpha-w 0.03 --episodes $E1000
sweep pendulum_preset_traces "${PEN[@]}" --fourier-order 7 --alpha-theta 0.001 --alpha-w 0.03 --episodes $E600 \
  --lambda-theta 0.8 --lambda-w 0.8
SWEEP_SEEDS=$SEEDS3 sweep pendulum_search "${PEN[@]}" --fourier-order 3,4,5,6,7 --alpha-theta 0.0005,0.001,0.002 \
  --alpha-w 0.01,0.03,0.1 --episodes $E600
merge pendulum_presets "$WORK/pendulum_preset_gaussian" "$WORK/pendulum_preset_long" "$WORK/pendulum_preset_traces"
table pendulum_search
# (The preset's 600 episodes are the first 600 of the 1000-episode runs: one curve shows both.)
plot pendulum_presets.png "$WORK/pendulum_preset_long" "$WORK/pendulum_preset_traces" \
  --smooth $SMOOTH --band std --hline "-200=solved (pgrad's threshold)" \
  --title "Pendulum-v1: Gaussian actor-critic, Fourier features; the preset stops at 600 (mean ± std of seeds)"

# Sutton & Barto's own Figures 13.1 and 13.2: the short corridor (Example 13.1), 100 runs of 1000
# episodes, θ started at π(right) ≈ 0.05 and π floored at 0.05, as the book's authors' code does;
# beside the reference numbers of scripts/book/short_corridor_reference.py (that code's procedure
# with the book's rewards and step sizes, 1000 runs).
SC=(--env short-corridor --algo reinforce --initial-theta 1.47,-1.47 --pi-floor 0.05 --episodes $E1000)
for a in 12 13 14; do
  SWEEP_SEEDS=$SEEDS100 sweep fig13_1_short_corridor_a$a "${SC[@]}" --baseline none --alpha-theta 2^-$a
done
SWEEP_SEEDS=$SEEDS100 sweep fig13_2_short_corridor_baseline "${SC[@]}" --alpha-theta 2^-9 --alpha-w 2^-6
plot fig13_1_short_corridor.png "$WORK/fig13_1_short_corridor_a12" "$WORK/fig13_1_short_corridor_a13" \
  "$WORK/fig13_1_short_corridor_a14" --smooth 1 --band none --hline "-11.6=v*(s0) = -11.6" \
  --title "Sutton & Barto Fig. 13.1: REINFORCE on the short corridor (mean of 100 runs)"
plot fig13_2_short_corridor_baseline.png "$WORK/fig13_2_short_corridor_baseline" "$WORK/fig13_1_short_corridor_a13" \
  --smooth 1 --band none --hline "-11.6=v*(s0) = -11.6" \
  --title "Sutton & Barto Fig. 13.2: REINFORCE with and without baseline (mean of 100 runs)"
short_corridor_md() { # each curve's last-100 and first-200 means beside the reference
  outputs || return 0
  local ref=scripts/book/short_corridor_reference.csv i=1
  {
    echo "# Sutton & Barto, Figures 13.1 and 13.2: pgrad beside the reference"
    echo
    echo "Reference: the book's authors' short-corridor procedure with the book's rewards and step sizes ($(sed -n 2p $ref | cut -d, -f5) runs, \`scripts/book/short_corridor_reference.py\`). pgrad: $(ls -d "$WORK"/fig13_2_short_corridor_baseline/runs/*/ | wc -l) runs, $E1000 episodes. Means over runs of each run's mean return over its last 100 (first 200) episodes; ± the standard error over runs."
    echo
    echo "| figure | curve | pgrad last-100 | reference last-100 | pgrad − reference | within 0.5 | pgrad first-200 | reference first-200 |"
    echo "|---|---|---|---|---|---|---|---|"
    for dir in fig13_1_short_corridor_a12 fig13_1_short_corridor_a13 fig13_1_short_corridor_a14 fig13_2_short_corridor_baseline; do
      i=$((i + 1))
      # The last-100 means from the sweep's table (their mean and std over runs).
      local row; row=$(sed -n 2p "$WORK/$dir/table.csv")
      awk -F, -v ref="$(sed -n ${i}p $ref)" -v row="$row" -v first="$(first_mean "$WORK/$dir" 200)" 'BEGIN {
        split(ref, r, ","); split(row, t, ",")
        se = t[14] / sqrt(t[9]); d = t[13] - r[6]
        printf "| %s | %s | %.2f ± %.2f | %.2f ± %.2f | %+.2f | %s | %.2f | %.2f |\n", r[1], r[2], t[13], se, r[6], r[7], d, (d <= 0.5 && d >= -0.5) ? "yes" : "no", first, r[8]
      }'
    done
  } > "$RESULTS/fig13_short_corridor_vs_reference.md"
}
first_mean() { # first_mean DIR N: the mean return of the first N episodes, over every run in DIR
  awk -F, -v n="$2" 'FNR > 1 && FNR <= n + 1 { s += $2; c++ } END { printf "%.2f", c ? s / c : 0 }' "$1"/runs/*/episodes.csv
}
short_corridor_md
merge fig13_short_corridor "$WORK/fig13_1_short_corridor_a12" "$WORK/fig13_1_short_corridor_a13" \
  "$WORK/fig13_1_short_corridor_a14" "$WORK/fig13_2_short_corridor_baseline"

# Chapter 13's other boxes on the study's environments, 5 seeds. Actor-critic with eligibility
# traces, linear (λ^θ = λ^w = λ; λ = 0 is one-step actor-critic), at three policy step sizes:
for env in cartpole acrobot; do
  if [ $env = cartpole ]; then m=5 at=0.003,0.01,0.03 aw=0.01 name=CartPole; else m=10 at=0.001,0.003,0.01 aw=0.003 name=Acrobot; fi
  dirs=()
  for lambda in 0 0.5 0.9; do
    sweep traces_${env}_lambda$lambda --env $env --algo actor-critic --param linear --fourier-order $m \
      --alpha-theta $at --alpha-w $aw --lambda-theta $lambda --lambda-w $lambda --episodes $E300
    dirs+=("$WORK/traces_${env}_lambda$lambda")
  done
  merge traces_${env} "${dirs[@]}"
  plot traces_${env}.png "${dirs[@]}" --smooth $SMOOTH --band none \
    --title "$name, actor-critic with eligibility traces, linear (M=$m): λ and α_θ (smoothed, mean of seeds)"
done
# REINFORCE with against without baseline on CartPole, linear and MLP, 1000 episodes: the with-
# baseline runs are Figure 5's; without, at the same α_θ and a tenth of it.
sweep reinforce_nobaseline_linear --env cartpole --algo reinforce --param linear --baseline none \
  --alpha-theta 0.001,0.01 --episodes $E1000
sweep reinforce_nobaseline_mlp --env cartpole --algo reinforce --param mlp --baseline none \
  --alpha-theta 2^-15,2^-12 --episodes $E1000
for param in linear mlp; do
  merge reinforce_baseline_${param} "$WORK/fig05_$param" "$WORK/reinforce_nobaseline_$param"
  plot reinforce_baseline_${param}.png "$WORK/fig05_$param" "$WORK/reinforce_nobaseline_$param" --smooth $SMOOTH \
    --band std --title "CartPole, REINFORCE with and without baseline, $param (smoothed, mean ± std of seeds)"
done

# Watch the shipped policies: one greedy episode of each models/ checkpoint.
for m in models/*.pgrad; do
  outputs || break
  "$PGRAD" render "$m" --out "$RESULTS/render_$(basename "$m" .pgrad).gif" > /dev/null
  log "render $m"
done

evaluation
}

study() {
# The study's code as it ran: every --profile study choice that applies (the shifted return, the
# logit-ascent linear policy, its Fourier basis, PyTorch's initialisation for REINFORCE's
# networks, the cosine cycle and the flipped critic for actor-critic's, the fraction over T − 1),
# Adam for networks, actor-critic hidden 64, M = 5 / 3 where a table does not set it.

# Figure 13: Acrobot, linear against neural (first: its network's sweep is the longest).
sweep fig13_linear --env acrobot --algo reinforce --param linear --fourier-order 15 --alpha-theta 0.1 --alpha-w 0.01 --episodes $E1500
sweep fig13_mlp --env acrobot --algo reinforce --param mlp --alpha-theta 2^-14 --alpha-w 2^-11 --episodes $E1500
plot fig13_acrobot_linear_vs_mlp.png "$WORK/fig13_linear" "$WORK/fig13_mlp" --smooth $SMOOTH --band std \
  --title "Fig. 13: Acrobot, REINFORCE, the study's code: linear vs neural"

# Tables 1 and 2 with 10 seeds, each of the study's numbers beside pgrad's spread.
SWEEP_SEEDS=$SEEDS10 sweep table1 --env cartpole --algo reinforce --param linear --fourier-order 5,15,30 \
  --alpha-theta 0.0001,0.001,0.01 --alpha-w 0.001,0.01,0.02 --episodes $E300 --confirm $CONFIRM
against_study table1 scripts/study/table1.csv
SWEEP_SEEDS=$SEEDS10 sweep table2 --env acrobot --algo reinforce --param linear --fourier-order 10,15 \
  --alpha-theta 0.1,0.3 --alpha-w 0.01,0.02 --episodes $E300
against_study table2 scripts/study/table2.csv

# Figures 3, 4 (CartPole) and 11, 12 (Acrobot): the study's REINFORCE networks ran six (α_θ, α_w)
# pairs, not a grid.
for env in cartpole acrobot; do
  if [ $env = cartpole ]; then n=(03 04) title=(3 4 CartPole); else n=(11 12) title=(11 12 Acrobot); fi
  name="fig${n[0]}_${env}_reinforce_mlp"
  sweep "$name" --env $env --algo reinforce --param mlp --paired --episodes $E300 \
    --alpha-theta 2^-8,2^-10,2^-12,2^-14,2^-16,2^-18 --alpha-w 2^-6,2^-7,2^-9,2^-11,2^-13,2^-15
  table "$name"
  plot "fig${n[0]}_${env}_reinforce_mlp_smoothed.png" "$WORK/$name" --smooth $SMOOTH --band none \
    --title "Fig. ${title[0]}: ${title[2]}, REINFORCE, MLP 128, the study's code: step sizes (smoothed, mean of seeds)"
  plot "fig${n[1]}_${env}_reinforce_mlp_raw.png" "$WORK/$name" --smooth 1 --band none \
    --title "Fig. ${title[1]}: ${title[2]}, REINFORCE, MLP 128, the study's code: step sizes (raw, mean of seeds)"
done

# Figure 5: linear against neural.
linear_vs_mlp "Fig. 5: CartPole, REINFORCE, the study's code: linear vs neural"

# Figures 6, 7: exploration, with the study code's confidence threshold of 0.8 (its text says 0.9).
exploration 0.8 ", the study's code"

# Figures 8, 9, 10 (CartPole) and 14, 15, 16 (Acrobot): actor-critic, hidden 64 on both.
sweep fig08_cartpole_ac --env cartpole --algo actor-critic --param mlp \
  --alpha-theta 2^-10,2^-12,2^-14,2^-16 --alpha-w 2^-10,2^-13 --episodes $E300
table fig08_cartpole_ac
plot fig08_cartpole_ac.png "$WORK/fig08_cartpole_ac" --smooth $SMOOTH --band none \
  --title "Fig. 8: CartPole, actor-critic, MLP 64, the study's code (smoothed, mean of seeds)"
sweep fig14_acrobot_ac --env acrobot --algo actor-critic --param mlp \
  --alpha-theta 2^-10,2^-12,2^-14,2^-16 --alpha-w 2^-12 --episodes $E300
table fig14_acrobot_ac
plot fig14_acrobot_ac.png "$WORK/fig14_acrobot_ac" --smooth $SMOOTH --band none \
  --title "Fig. 14: Acrobot, actor-critic, MLP 64, the study's code (smoothed, mean of seeds)"
# The long runs: Figure 10's code had α_θ 2^-13, α_w 2^-16 (its caption the reverse, as the
# book's reproduction uses); Acrobot's with the study's filter of -500 initial episodes.
for long in "09 cartpole CartPole 2^-12 2^-12 $E5000" "10 cartpole CartPole 2^-13 2^-16 $E5000" \
  "15 acrobot Acrobot 2^-12 2^-12 $E1000 --init-filter 5" "16 acrobot Acrobot 2^-16 2^-13 $E1000 --init-filter 5"; do
  set -- $long
  n=$1 env=$2 name=$3 at=$4 aw=$5 episodes=$6; shift 6
  sweep "fig${n}_${env}_ac_long" --env $env --algo actor-critic --param mlp --alpha-theta $at --alpha-w $aw \
    --episodes $episodes "$@"
  plot "fig${n}_${env}_ac_long.png" "$WORK/fig${n}_${env}_ac_long" --smooth $SMOOTH --band std \
    --title "Fig. $((10#$n)): $name, actor-critic, the study's code, α_θ=$at, α_w=$aw, $episodes episodes"
  plot "fig${n}_${env}_ac_long_losses.png" "$WORK/fig${n}_${env}_ac_long" --kind losses --smooth $SMOOTH --band std \
    --title "Fig. $((10#$n)): $name, actor-critic, the study's code, α_θ=$at, α_w=$aw: losses"
done

# The ablation: each of the study's choices off alone on top of the profile (and the book, all
# off), for Table 1's best rows (10 seeds) and the CartPole networks (5 seeds).
SWEEP_SEEDS=$SEEDS10 ablation ablation_table1_m5 --env cartpole --algo reinforce --param linear --fourier-order 5 \
  --alpha-theta 0.01 --alpha-w 0.02 --episodes $E300 -- shifted-return logit-ascent study-fourier
SWEEP_SEEDS=$SEEDS10 ablation ablation_table1_m15 --env cartpole --algo reinforce --param linear --fourier-order 15 \
  --alpha-theta 0.01 --alpha-w 0.001 --episodes $E300 -- shifted-return logit-ascent study-fourier
ablation ablation_cartpole_reinforce_mlp --env cartpole --algo reinforce --param mlp \
  --alpha-theta 2^-12 --alpha-w 2^-9 --episodes $E300 -- adam shifted-return torch-init
ablation ablation_cartpole_ac_mlp --env cartpole --algo actor-critic --param mlp \
  --alpha-theta 2^-12 --alpha-w 2^-12 --episodes $E300 -- adam cosine-lr flipped-critic

evaluation
}

greedy() { # greedy SWEEP TITLE: each run's greedy evaluation (20 episodes) after training, as a table
  outputs || return 0
  {
    echo "# $2"
    echo
    echo "Greedy evaluation of each run's final parameters: \`pgrad evaluate RUN --episodes 20\`."
    echo
    echo "| run | greedy return, mean ± std over 20 episodes |"
    echo "|---|---|"
    local d
    for d in "$WORK/$1"/runs/*; do
      echo "| $(basename "$d") | $("$PGRAD" evaluate "$d" --episodes 20 | sed -E 's/.*: return ([^;]*);.*/\1/') |"
    done
  } > "$RESULTS/$1_greedy.md"
  log "$PART: greedy evaluations $1"
}

rollouts() {
# #26: A2C as Stable-Baselines3 runs it, on the zoo's settings: CartPole-v1 (8 envs, 5e5 steps,
# SB3's defaults) and Acrobot-v1 (16 envs, 5e5 steps, normalised as the zoo does; and without,
# to measure what VecNormalize buys), 5 seeds, each seed's greedy evaluation after training.
sweep a2c_cartpole_v1 --env cartpole --max-steps 500 --algo a2c --envs 8 --timesteps $T5E5
sweep a2c_acrobot_v1 --env acrobot --algo a2c --envs 16 --timesteps $T5E5
sweep a2c_acrobot_v1_normalize --env acrobot --algo a2c --envs 16 --timesteps $T5E5 --normalize
table a2c_cartpole_v1
table a2c_acrobot_v1
table a2c_acrobot_v1_normalize
greedy a2c_cartpole_v1 "A2C on CartPole-v1 (cap 500), the zoo's setting: 8 envs, $T5E5 steps"
greedy a2c_acrobot_v1 "A2C on Acrobot-v1, the zoo's setting without --normalize: 16 envs, $T5E5 steps"
greedy a2c_acrobot_v1_normalize "A2C on Acrobot-v1, the zoo's setting: 16 envs, --normalize, $T5E5 steps"
plot a2c_cartpole_v1.png "$WORK/a2c_cartpole_v1" --x steps --smooth $SMOOTH --band std \
  --title "A2C (SB3's defaults), CartPole-v1, 8 envs: return against environment steps"
plot a2c_acrobot_v1.png "$WORK/a2c_acrobot_v1" --x steps --smooth $SMOOTH --band std \
  --title "A2C (SB3's defaults), Acrobot-v1, 16 envs: return against environment steps"
plot a2c_acrobot_v1_normalize.png "$WORK/a2c_acrobot_v1_normalize" --x steps --smooth $SMOOTH --band std \
  --title "A2C (SB3's defaults), Acrobot-v1, 16 envs, --normalize: return against environment steps"
# #27: PPO as Stable-Baselines3 runs it, on the zoo's settings (Pendulum's without gSDE, which
# pgrad does not have: a plain Gaussian with a state-independent ln σ), 5 seeds each.
sweep ppo_cartpole_v1 --env cartpole --max-steps 500 --algo ppo --envs 8 --timesteps $T1E5 --n-steps 32 \
  --batch-size 256 --gae-lambda 0.8 --gamma 0.98 --n-epochs 20 --learning-rate lin_0.001 --clip-range lin_0.2
sweep ppo_acrobot_v1 --env acrobot --algo ppo --normalize --envs 16 --timesteps $T1E6 --n-steps 256 \
  --gae-lambda 0.94 --gamma 0.99 --n-epochs 4
sweep ppo_mountaincar_v0 --env mountain-car --algo ppo --normalize --envs 16 --timesteps $T1E6 --n-steps 16 \
  --gae-lambda 0.98 --gamma 0.99 --n-epochs 4
sweep ppo_pendulum_v1 --env pendulum --algo ppo --envs 4 --timesteps $T1E5 --n-steps 1024 --gae-lambda 0.95 \
  --gamma 0.9 --n-epochs 10 --learning-rate 0.001 --clip-range 0.2
for t in ppo_cartpole_v1 ppo_acrobot_v1 ppo_mountaincar_v0 ppo_pendulum_v1; do table $t; done
greedy ppo_cartpole_v1 "PPO on CartPole-v1 (cap 500), the zoo's setting: 8 envs, $T1E5 steps"
greedy ppo_acrobot_v1 "PPO on Acrobot-v1, the zoo's setting: 16 envs, --normalize, $T1E6 steps"
greedy ppo_mountaincar_v0 "PPO on MountainCar-v0, the zoo's setting: 16 envs, --normalize, $T1E6 steps"
greedy ppo_pendulum_v1 "PPO on Pendulum-v1, the zoo's setting without gSDE: 4 envs, $T1E5 steps"
plot ppo_cartpole_v1.png "$WORK/ppo_cartpole_v1" --x steps --smooth $SMOOTH --band std \
  --title "PPO (the zoo's setting), CartPole-v1, 8 envs: return against environment steps"
plot ppo_acrobot_v1.png "$WORK/ppo_acrobot_v1" --x steps --smooth $SMOOTH --band std \
  --title "PPO (the zoo's setting), Acrobot-v1, 16 envs, --normalize: return against environment steps"
plot ppo_mountaincar_v0.png "$WORK/ppo_mountaincar_v0" --x steps --smooth $SMOOTH --band std \
  --title "PPO (the zoo's setting), MountainCar-v0, 16 envs, --normalize: return against environment steps"
plot ppo_pendulum_v1.png "$WORK/ppo_pendulum_v1" --x steps --smooth $SMOOTH --band std \
  --title "PPO (the zoo's setting, no gSDE), Pendulum-v1, 4 envs: return against environment steps"
}

family() {
# #27: the policy-gradient family on one budget of environment steps per task, 10 seeds each:
# REINFORCE with baseline and actor-critic with eligibility traces at pgrad's best known settings
# (results/book), A2C and PPO at the zoo's. The episodic learners take the budget by --timesteps.
local t task budget sweeps=() reinforce=() traces=() a2c=() ppo=()
for t in cartpole:$TF5E5 acrobot:$TF5E5 mountaincar:$TF1E6; do
  task=${t%%:*} budget=${t#*:}
  case $task in
    cartpole)
      local env=(--env cartpole --max-steps 500)
      local r=(--truncation bootstrap)
      local ac=(--fourier-order 5 --alpha-theta 0.03 --alpha-w 0.01 --lambda-theta 0.9 --lambda-w 0.9)
      local a=(--envs 8)
      local pp=(--envs 8 --n-steps 32 --batch-size 256 --gae-lambda 0.8 --gamma 0.98 --n-epochs 20
        --learning-rate lin_0.001 --clip-range lin_0.2) ;;
    acrobot)
      local env=(--env acrobot)
      local r=(--param mlp --update episode --optimizer adam --truncation bootstrap --no-gamma-t
        --alpha-theta 1e-3 --alpha-w 1e-2)
      local ac=(--fourier-order 10 --alpha-theta 0.01 --alpha-w 0.003 --lambda-theta 0.9 --lambda-w 0.9)
      local a=(--envs 16 --normalize)
      local pp=(--normalize --envs 16 --n-steps 256 --gae-lambda 0.94 --n-epochs 4) ;;
    mountaincar)
      local env=(--env mountain-car)
      local r=(--policy-features fourier --fourier-basis coupled --fourier-order 7 --gamma 1
        --truncation bootstrap --alpha-theta 0.003 --alpha-w 0.01)
      local ac=(--policy-features fourier --fourier-basis coupled --fourier-order 7 --alpha-theta 0.003
        --alpha-w 0.01 --lambda-theta 0.9 --lambda-w 0.9 --gamma 1)
      local a=(--envs 16 --normalize)
      local pp=(--normalize --envs 16 --n-steps 16 --gae-lambda 0.98 --n-epochs 4) ;;
  esac
  SWEEP_SEEDS=$SEEDS10 sweep "${task}_reinforce" "${env[@]}" --algo reinforce "${r[@]}" --timesteps "$budget"
  SWEEP_SEEDS=$SEEDS10 sweep "${task}_ac_traces" "${env[@]}" --algo actor-critic "${ac[@]}" --timesteps "$budget"
  SWEEP_SEEDS=$SEEDS10 sweep "${task}_a2c" "${env[@]}" --algo a2c "${a[@]}" --timesteps "$budget"
  SWEEP_SEEDS=$SEEDS10 sweep "${task}_ppo" "${env[@]}" --algo ppo "${pp[@]}" --timesteps "$budget"
  reinforce+=("${task}_reinforce") traces+=("${task}_ac_traces") a2c+=("${task}_a2c") ppo+=("${task}_ppo")
  if outputs; then
    local m
    for m in reinforce ac_traces a2c ppo; do
      table "${task}_$m"
      greedy "${task}_$m" "$m on $task, $budget environment steps"
    done
    plot "$task.png" "$WORK/${task}_reinforce" "$WORK/${task}_ac_traces" "$WORK/${task}_a2c" "$WORK/${task}_ppo" \
      --x steps --smooth $SMOOTH --band std \
      --title "$task, $budget environment steps: REINFORCE, actor-critic with traces, A2C, PPO (mean ± std of seeds)"
  fi
done
if outputs; then
  # Beside the runs (the report names it relative to them) and in the results.
  printf 'task,low,high\ncartpole,22.14,475\nacrobot,-498.96,-100\nmountain-car,-200,-110\n' > "$WORK/normalization.csv"
  cp "$WORK/normalization.csv" "$RESULTS/normalization.csv"
  local list
  list() { local IFS=,; echo "$*"; }
  report report --score eval --normalize normalization.csv --x steps \
    --method "reinforce=$(list "${reinforce[@]}")" --method "ac-traces=$(list "${traces[@]}")" \
    --method "a2c=$(list "${a2c[@]}")" --method "ppo=$(list "${ppo[@]}")"
fi
}

# PARTS (default "book study rollouts family"): which reproductions to run. The study's sweeps go first:
# its longest ones (Acrobot networks with Adam, one update per step) then start early.
PARTS=${PARTS:-book study rollouts family}
for p in $PARTS; do
  case $p in book | study | rollouts | family) ;; *) echo "PARTS: book, study, rollouts and/or family, not $p" >&2; exit 2 ;; esac
done
for p in study book rollouts family; do
  if [[ " $PARTS " == *" $p "* ]]; then part $p; $p; fi
done
for pid in ${PIDS[@]+"${PIDS[@]}"}; do wait "$pid"; done
MODE=outputs
for p in $PARTS; do part $p; $p; done

WALL=$(( $(date +%s) - START ))
{
  echo "# Reproduction run"
  echo
  echo "- command: \`scripts/reproduce.sh$([ "$QUICK" = 1 ] && echo " --quick")\`"
  echo "- finished: $(date -u '+%Y-%m-%d %H:%M UTC'), wall time ${WALL} s on $(nproc 2>/dev/null || echo '?') cores, $JOBS jobs"
  echo "- pgrad: $("$PGRAD" --version)"
  echo "- seeds: $SEEDS ($SEEDS10 for the study's Tables 1 and 2 under \`--profile study\`); episodes: $E300 / $E1000 / $E1500 / $E5000 for the study's 300 / 1000 / 1500 / 5000; A2C: $T5E5 environment steps; PPO: $T1E5 (CartPole-v1, Pendulum-v1) and $T1E6 (Acrobot-v1, MountainCar-v0)"
} > "$RESULTS_ROOT/RUN.md"
log "done in ${WALL} s; results in $RESULTS_ROOT/"
