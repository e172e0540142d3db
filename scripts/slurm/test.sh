#!/usr/bin/env bash
# The launcher against a real Slurm: a one-node cluster on localhost, the smoke weighting
# experiment and a two-seed smoke study submitted through scripts/slurm/submit.sh, their merged
# reports compared with one-machine runs, and the launcher's and the merges' refusals of bad
# input. The daemons are stopped by their PIDs whatever happens.
#
#   scripts/slurm/test.sh FABCO_BINARY
set -euo pipefail
cd "$(dirname "$0")/../.."
FABCO="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
START=$SECONDS
W="$(mktemp -d)"
cleanup() {
  scripts/slurm/local-cluster.sh stop "$W/cluster" || true
  if pgrep -x slurmctld >/dev/null || pgrep -x slurmd >/dev/null; then
    echo "slurm test: FAILED to stop the daemons" >&2
    exit 1
  fi
  rm -rf "$W"
}
trap cleanup EXIT
fail() { echo "slurm test: FAILED: $*" >&2; exit 1; }

scripts/slurm/local-cluster.sh start "$W/cluster"
export SLURM_CONF="$W/cluster/slurm.conf"
export FABCO_BACKEND=cpu RUST_LOG=warn RUST_BACKTRACE=0 XDG_DATA_HOME="$W/xdg"

# Waits for job $1 and everything before it; fails unless it COMPLETED.
wait_job() {
  sbatch --quiet --wait --dependency="afterany:$1" --output=/dev/null --wrap true || true
  local state
  state="$(scontrol show job "$1" | grep -oE 'JobState=[A-Z_]+' | head -n1)"
  [ "$state" = "JobState=COMPLETED" ] || fail "job $1 ended in $state"
}
merge_id() { grep -oE '[0-9]+' <<<"$(cat "$1/slurm/last-submit.env")"; }

echo "slurm test: the smoke experiment, one cell a task"
scripts/slurm/submit.sh experiment --out "$W/exp" --fabco "$FABCO" --max-parallel 2 -- --preset smoke
wait_job "$(merge_id "$W/exp")"
"$FABCO" experiment weighting --preset smoke --out "$W/exp-one" --jobs 2 >"$W/exp-one.log" 2>&1 \
  || { cat "$W/exp-one.log"; fail "the one-machine experiment failed"; }
cmp "$W/exp/summary.json" "$W/exp-one/summary.json" \
  || fail "the cluster's summary.json differs from the one-machine run's"
cmp "$W/exp/trials.csv" "$W/exp-one/trials.csv" || fail "trials.csv differs"
echo "slurm test: experiment merged on the cluster = one machine ($(ls "$W/exp/cells" | wc -l) cells)"

echo "slurm test: a two-seed smoke study, one seed a task, sharing one IDM/FDM"
scripts/slurm/submit.sh study --out "$W/study" --fabco "$FABCO" -- --preset smoke --seeds 2 --dynamics-seed 0
wait_job "$(merge_id "$W/study")"
"$FABCO" study --preset smoke --seeds 2 --dynamics-seed 0 --out "$W/study-one" >"$W/study-one.log" 2>&1 \
  || { cat "$W/study-one.log"; fail "the one-machine study failed"; }
cmp "$W/study/multi_seed_trials.csv" "$W/study-one/multi_seed_trials.csv" \
  || fail "the cluster's study trials differ from the one-machine run's"
cmp "$W/study/multi_seed.md" "$W/study-one/multi_seed.md" || fail "multi_seed.md differs"
echo "slurm test: study merged on the cluster = one machine"

echo "slurm test: submitting again runs nothing new"
AGAIN="$(scripts/slurm/submit.sh study --out "$W/study" --fabco "$FABCO" -- --preset smoke --seeds 2 --dynamics-seed 0)"
echo "$AGAIN"
grep -q "2 cells (0 to do)" <<<"$AGAIN" || fail "a second submission did not see its cells done"
wait_job "$(merge_id "$W/study")"
grep -q "already done" "$W/study/slurm/cell-0.log" || fail "a done cell ran again"

echo "slurm test: bad input is refused before anything is submitted"
expect_error() { # pattern, command...
  local pattern="$1" out; shift
  if out="$("$@" 2>&1)"; then fail "accepted: $*"; fi
  grep -qzE "$pattern" <<<"$out" || fail "unclear error for $* : $out"
}
expect_error "unknown design .nonsense. \(use default, control, pilot, full, smoke\)" \
  scripts/slurm/submit.sh experiment --out "$W/bad" --fabco "$FABCO" -- --preset nonsense
expect_error "unknown kind" scripts/slurm/submit.sh nonsense --out "$W/bad" --fabco "$FABCO"
expect_error "needs at least one seed" \
  scripts/slurm/submit.sh experiment --out "$W/bad" --fabco "$FABCO" -- --preset smoke --seeds 0 --underpowered
expect_error "seeds must be at least 1.*nothing was submitted" \
  scripts/slurm/submit.sh study --out "$W/bad" --fabco "$FABCO" -- --preset smoke --seeds 0
expect_error "launcher's to set" \
  scripts/slurm/submit.sh experiment --out "$W/bad" --fabco "$FABCO" -- --preset smoke --cell 1
rm "$W"/exp/cells/cell-0001-*.json
rm -f "$W/exp/report.md"
expect_error "1 of [0-9]+ cells are missing, so no report was written: cell 1 \(" \
  "$FABCO" experiment merge --out "$W/exp" "$W/exp"
[ ! -e "$W/exp/report.md" ] || fail "a merge with a missing cell wrote a report"
rm "$W/study/seed1/results.json" "$W/study/multi_seed.md"
expect_error "1 of 2 cells are not done, so no summary is written: cell 1 \(seed 1\): not run" \
  "$FABCO" study --preset smoke --seeds 2 --dynamics-seed 0 --out "$W/study" --merge
[ ! -e "$W/study/multi_seed.md" ] || fail "a study merge with a missing cell wrote a summary"
squeue -h | grep -q . && fail "jobs are left in the queue"
echo "slurm test: passed in $((SECONDS - START)) s (cluster up, arrays and merges done, numbers equal)"
