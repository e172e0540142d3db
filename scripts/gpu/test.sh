#!/usr/bin/env bash
# The GPU check tried end to end here, on lavapipe, with smoke sizes: the pack (and its refusal
# of a limit it does not fit), then check.sh run from the packed folder as on a GPU machine.
#
#   scripts/gpu/test.sh FABCO_BINARY [PYTHON_WITH_TORCH]
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN="$1" PYTHON="${2:-python3}"
START=$SECONDS
W="$(mktemp -d)"
trap 'rm -rf "$W"' EXIT
fail() { echo "gpu check test: FAILED: $*" >&2; exit 1; }

if out="$(scripts/gpu/pack.sh --smoke --binary "$BIN" --out "$W/small" --limit-mib 1 2>&1)"; then
  fail "a pack over its limit was accepted"
fi
grep -qE "is [0-9.]+ MiB, [0-9.]+ MiB over the 1 MiB limit" <<<"$out" || fail "unclear over-limit error: $out"

scripts/gpu/pack.sh --smoke --binary "$BIN" --out "$W/pack"
bash "$W/pack/check.sh" --smoke --out "$W/out" --python "$PYTHON" > "$W/check.log" 2>&1 \
  || { cat "$W/check.log"; fail "check.sh failed"; }
T="$W/out/gpu-check.md"
cat "$T"
need() { grep -qE "$1" "$T" || fail "the table lacks: $1"; }
need '^\| adapter \| wgpu \| [^F]'
need '^\| binary \| - \| [0-9]+ MB unpacked'
need '^\| idm train \| wgpu \| SKIPPED'
need '^\| idm train \| cpu \| [0-9.]+ steps/s'
need '^\| policy train \| wgpu \| SKIPPED'
need '^\| feedback view 1280x720 MSAA 4 \| wgpu \| mean [0-9.]+ ms, p95'
need '^\| goldens \| wgpu \| 4 of 4 within tolerance'
need '^\| idm train \| torch (cpu|cuda) \| ([0-9.]+ steps/s|FAILED)'
need '^\| study smoke, IDM/FDM cached \(policies\) \| cpu \| [0-9]+ s'
echo "gpu check test: passed in $((SECONDS - START)) s"
