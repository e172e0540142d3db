#!/usr/bin/env bash
# Submit a weighting experiment or a study of several seeds to Slurm, one cell a task.
#
#   scripts/slurm/submit.sh experiment --out /shared/exp [options] -- [fabco experiment weighting options]
#   scripts/slurm/submit.sh study      --out /shared/st  [options] -- [fabco study options]
#
# Options (before the `--`):
#   --out DIR            the experiment or study folder, on a file system every node sees (required)
#   --fabco PATH         the fabco binary, on the shared file system (default: the `fabco` on PATH)
#   --max-parallel N     at most N array tasks at once (default 16)
#   --mem-per-cpu MB     memory of a task (default 2000)
#   --time T             time limit of a cell task (default 02:00:00)
#   --sbatch ARG         one more sbatch argument for every job, e.g. --sbatch --partition=cpu (repeatable)
#
# What it does, in order: checks the options by asking fabco for the cells here (an unknown
# preset, a folder holding another design or an empty cell list stops it before anything is
# submitted); writes the job scripts into DIR/slurm/; submits a prepare job (the experiment's
# design and the IDM/FDM of each dynamics seed; a study's shared IDM/FDM when --dynamics-seed is
# given), one array job over the cells that waits for it (one cell a task, each cell's result in
# its own file), and a merge job after the array (afterok, killed if a dependency fails). It
# prints the job ids and where the report will be. A cell that is already done is skipped by
# its task, so submitting again after a killed or failed task re-runs only what is missing.
set -euo pipefail

usage() { sed -n '2,24p' "$0" | sed 's/^# \{0,1\}//'; }
die() { echo "submit.sh: $*" >&2; exit 2; }

[ $# -ge 1 ] || { usage >&2; exit 2; }
KIND="$1"; shift
case "$KIND" in
  experiment | study) ;;
  -h | --help) usage; exit 0 ;;
  *) die "unknown kind \`$KIND\` (use experiment or study)" ;;
esac

OUT="" FABCO="$(command -v fabco || true)" MAX=16 MEM=2000 TIME="02:00:00"
SBATCH_EXTRA=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) OUT="${2:?--out needs a folder}"; shift 2 ;;
    --fabco) FABCO="${2:?--fabco needs a path}"; shift 2 ;;
    --max-parallel) MAX="${2:?--max-parallel needs a number}"; shift 2 ;;
    --mem-per-cpu) MEM="${2:?--mem-per-cpu needs MB}"; shift 2 ;;
    --time) TIME="${2:?--time needs a limit}"; shift 2 ;;
    --sbatch) SBATCH_EXTRA+=("${2:?--sbatch needs an argument}"); shift 2 ;;
    --) shift; break ;;
    *) die "unknown option \`$1\` (options of fabco go after --)" ;;
  esac
done
ARGS=("$@")
[ -n "$OUT" ] || die "--out DIR is required (a folder every node sees)"
[ -n "$FABCO" ] && [ -x "$FABCO" ] || die "no fabco binary: give --fabco PATH (on the shared file system)"
[[ "$MAX" =~ ^[1-9][0-9]*$ ]] || die "--max-parallel must be a positive number, not \`$MAX\`"
command -v sbatch >/dev/null || die "sbatch is not on PATH: run this on a Slurm submit host"
for a in "${ARGS[@]}"; do
  case "$a" in
    --out | --out=* | --cell | --cell=* | --list-cells | --prepare | --merge | --jobs | --jobs=*)
      die "\`$a\` is the launcher's to set; leave it out of the fabco options" ;;
  esac
done

mkdir -p "$OUT/slurm"
OUT="$(cd "$OUT" && pwd)"
FABCO="$(cd "$(dirname "$FABCO")" && pwd)/$(basename "$FABCO")"
if [ "$KIND" = experiment ]; then
  CMD=("$FABCO" experiment weighting "${ARGS[@]}" --out "$OUT")
else
  CMD=("$FABCO" study "${ARGS[@]}" --out "$OUT")
fi

# The cells, counted by fabco itself (this also checks every option before any job exists).
LISTING="$("${CMD[@]}" --list-cells)" || die "fabco refused the options (see above); nothing was submitted"
CELLS="$(printf '%s\n' "$LISTING" | grep -cE '^ *[0-9]+ ' || true)"
[ "$CELLS" -gt 0 ] || die "the design has no cells; nothing was submitted"
TODO="$(printf '%s\n' "$LISTING" | grep -cE '^ *[0-9]+ .*to do' || true)"

quote() { printf '%q ' "$@"; }
write_job() { # name, command line; the script every task runs
  local file="$OUT/slurm/$1.sbatch"
  { echo '#!/usr/bin/env bash'; echo 'set -euo pipefail'; echo "cd $(printf '%q' "$OUT")"; echo "$2"; } > "$file"
  chmod +x "$file"
  echo "$file"
}

NEEDS_PREPARE=1
if [ "$KIND" = study ] && ! printf '%s\n' "${ARGS[@]}" | grep -qE '^--dynamics-seed'; then
  NEEDS_PREPARE=0 # each seed trains its own IDM/FDM in its cell: nothing to share
fi
PREPARE_JOB="$(write_job prepare "$(quote "${CMD[@]}") --prepare")"
CELL_JOB="$(write_job cell "$(quote "${CMD[@]}") --cell \"\$SLURM_ARRAY_TASK_ID\" $([ "$KIND" = experiment ] && echo '--jobs 1')")"
if [ "$KIND" = experiment ]; then
  MERGE_JOB="$(write_job merge "$(quote "$FABCO" experiment merge --out "$OUT" "$OUT")")"
  REPORT="$OUT/report.md"
else
  MERGE_JOB="$(write_job merge "$(quote "${CMD[@]}") --merge")"
  REPORT="$OUT/multi_seed.md"
fi

COMMON=(--parsable --mem-per-cpu="$MEM" "${SBATCH_EXTRA[@]}")
DEP=()
if [ "$NEEDS_PREPARE" = 1 ]; then
  PREP_ID="$(sbatch "${COMMON[@]}" --job-name=fabco-prepare --cpus-per-task=2 \
    --output="$OUT/slurm/prepare-%j.log" "$PREPARE_JOB")"
  DEP=(--dependency="afterok:${PREP_ID%%;*}" --kill-on-invalid-dep=yes)
  echo "prepare job $PREP_ID (the design and the IDM/FDM): $OUT/slurm/prepare-$PREP_ID.log"
fi
ARRAY_ID="$(sbatch "${COMMON[@]}" "${DEP[@]}" --job-name=fabco-cells --cpus-per-task=1 --time="$TIME" \
  --array="0-$((CELLS - 1))%$MAX" --output="$OUT/slurm/cell-%a.log" "$CELL_JOB")"
ARRAY_ID="${ARRAY_ID%%;*}"
echo "array job $ARRAY_ID: $CELLS cells ($TODO to do), at most $MAX at once: $OUT/slurm/cell-K.log"
MERGE_ID="$(sbatch "${COMMON[@]}" --dependency="afterok:$ARRAY_ID" --kill-on-invalid-dep=yes \
  --job-name=fabco-merge --cpus-per-task=1 --output="$OUT/slurm/merge-%j.log" "$MERGE_JOB")"
MERGE_ID="${MERGE_ID%%;*}"
echo "merge job $MERGE_ID: the report will be $REPORT (log $OUT/slurm/merge-$MERGE_ID.log)"
echo "watch: squeue -j ${PREP_ID:+$PREP_ID,}$ARRAY_ID,$MERGE_ID   wait: scontrol show job $MERGE_ID"
printf 'MERGE_JOB_ID=%s\n' "$MERGE_ID" > "$OUT/slurm/last-submit.env"
