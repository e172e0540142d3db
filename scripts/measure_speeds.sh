#!/usr/bin/env bash
# Every speed and time figure of README.md, measured in one run on this machine, one step after
# the other (nothing else should run beside it). Writes to $OUT (default
# docs/results/speeds-<date>/): speeds.log (everything each step printed), times.tsv (the wall
# time of each step, seconds) and machine.txt (date, CPU, cores, memory, toolchain, commit).
#
# Needs: the release build (`cargo build --release --workspace --bins`), the two benches named
# below built, xvfb-run with a Vulkan driver (lavapipe), and for the
# PyTorch peer a Python with torch (PYTHON=..., default: the lerobot environment that
# scripts/test makes, when it is there). 7.6 minutes on the 2-core machine of README's "Speeds",
# about 25 on one three times slower; most of it the quick IDM/FDM (trained once, by the
# experiment, then reused by the study), the two quick studies and the RTDE benchmark.
#
# The build times are not measured here (a cold build needs an empty target directory): see
# "Build" in README.md for how they were taken.
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET="${CARGO_TARGET_DIR:-$HOME/.cache/fabco-target}"
export CARGO_TARGET_DIR="$TARGET"
FABCO="${FABCO:-$TARGET/release/fabco}"
OUT="${OUT:-docs/results/speeds-$(date -u +%F)}"
PYTHON="${PYTHON:-$HOME/.cache/fabco-lerobot-env/bin/python}"
WORK="$(mktemp -d)"
mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"
: > "$OUT/times.tsv"
export RUST_LOG="${RUST_LOG:-warn}" XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$WORK}"
exec > >(tee "$OUT/speeds.log") 2>&1

{
  echo "date (UTC): $(date -u '+%F %T')"
  echo "CPU: $(lscpu | sed -n 's/^Model name: *//p' | head -1)"
  echo "cores: $(nproc); memory: $(free -g | awk '/^Mem:/ {print $2}') GiB"
  echo "flags: $(grep -o -w -E 'avx2|avx512f' /proc/cpuinfo | sort -u | tr '\n' ' ')"
  echo "rustc: $(rustc -V)"
  echo "commit: $(git rev-parse --short HEAD)$(git diff --quiet || echo ' (with uncommitted changes)')"
  echo "binary: $FABCO ($(du -m "$FABCO" | cut -f1) MB)"
  echo "load before the run: $(cut -d' ' -f1-3 /proc/loadavg)"
  # A yardstick of the machine's single-thread speed, to compare runs on different machines.
  echo "yardstick (python3, 10 M additions in a loop): $(python3 -c 'import time
t = time.perf_counter(); s = 0
for i in range(10_000_000): s += i
print(f"{time.perf_counter() - t:.2f} s")')"
  echo "steal time since boot: $(awk '/^cpu / {printf "%.1f %%", 100 * $9 / ($2 + $3 + $4 + $5 + $6 + $7 + $8 + $9)}' /proc/stat)"
} | tee "$OUT/machine.txt"

# `timed LABEL CMD...`: run CMD, print and record its wall time.
timed() {
  local label="$1"
  shift
  echo
  echo "== $label: $*"
  local t0 t1
  t0=$(date +%s.%N)
  "$@"
  t1=$(date +%s.%N)
  local secs
  secs=$(echo "$t1 - $t0" | bc)
  printf '%s\t%.1f\n' "$label" "$secs" >> "$OUT/times.tsv"
  printf '== %s: %.1f s\n' "$label" "$secs"
}

xvfb() {
  xvfb-run -a -s "-screen 0 1280x720x24" "$@"
}

# What the app does on a first start: collect and train the starter pair.
timed "collect starter" "$FABCO" collect --preset starter --out "$WORK/starter.csv"
timed "train-dynamics starter" "$FABCO" train-dynamics --preset starter --data "$WORK/starter.csv" --out "$WORK/starter"

# The study and the experiment.
timed "study smoke" "$FABCO" study --preset smoke --out "$WORK/smoke" --write-store --store "$WORK/smoke.sqlite3"
timed "experiment weighting default, 1 seed, shipped participants, jobs 2 (trains the quick IDM/FDM)" \
  "$FABCO" experiment weighting --seeds 1 --jobs 2 --out "$WORK/experiment"
timed "experiment weighting default, the same seed again (IDM/FDM and cells cached: the report only)" \
  "$FABCO" experiment weighting --seeds 1 --jobs 2 --out "$WORK/experiment"
mkdir -p "$WORK/quick"
cp -r "$WORK/experiment/dynamics" "$WORK/quick/dynamics"
timed "study quick, seed 0, run 1" "$FABCO" study --preset quick --out "$WORK/quick"
timed "study quick, seed 0, run 2 (IDM/FDM cached)" "$FABCO" study --preset quick --out "$WORK/quick"

# The app's window under Xvfb on the software Vulkan driver.
timed "app feedback view (default quality)" xvfb "$FABCO" --store "$WORK/a.sqlite3" app --script accept-one \
  --hold-feedback-secs 10 --frame-stats --models "$WORK/starter"
timed "app feedback view (--full-quality)" xvfb "$FABCO" --store "$WORK/b.sqlite3" app --script accept-one \
  --hold-feedback-secs 10 --frame-stats --full-quality --models "$WORK/starter"
timed "app Training screen beside a quick training" xvfb "$FABCO" --store "$WORK/c.sqlite3" app --script train-quick \
  --hold-feedback-secs 25 --frame-stats
# Every screen of the top bar held on the smoke study's store (its sessions, demonstrations, an
# evaluation with Table I), drawing as fast as it can: each screen's frame times beside the
# feedback view's.
for screen in setup bench sessions training evaluate questionnaire results; do
  timed "app $screen screen (smoke study's store)" xvfb "$FABCO" --store "$WORK/smoke.sqlite3" app \
    --script "show-$screen" --hold-feedback-secs 8 --frame-stats --models "$WORK/starter"
done
timed "app vs CLI training rate (one round)" env FABCO="$FABCO" ROUNDS=1 CONTINUOUS=0 CLI_EPOCHS=12 HOLD_S=35 \
  scripts/bench_app_training.sh

# Training rates of the real command (the CPU backend): the paper-sized IDM/FDM for 3 epochs on
# the starter data (steps/s in its last lines); the quick IDM's rate is the CLI line above.
timed "train-dynamics paper, 3 epochs on the starter data (CPU)" "$FABCO" train-dynamics --preset paper \
  --data "$WORK/starter.csv" --epochs 3 --backend cpu --out "$WORK/paper"

# The benchmarks whose build reuses the release build (built beforehand with
# `cargo bench -p fabco --bench feedback_latency --no-run` and `-p fabco-hw --bench rtde_cycle`).
timed "bench feedback_latency" cargo bench --offline -q -p fabco --bench feedback_latency
timed "bench rtde_cycle" cargo bench --offline -q -p fabco-hw --bench rtde_cycle
if [ -x "$PYTHON" ] && "$PYTHON" -c "import torch" 2> /dev/null; then
  timed "PyTorch peer ($("$PYTHON" -c 'import torch; print(torch.__version__)'), 2 threads)" \
    "$PYTHON" scripts/bench_idm_torch.py
else
  echo "== PyTorch peer: no Python with torch at $PYTHON (set PYTHON=...)"
fi

echo
echo "times (s):"
cat "$OUT/times.tsv"
rm -rf "$WORK"
