#!/usr/bin/env bash
# Pack what the GPU check needs on a bare Linux machine with an NVIDIA driver, Python with
# PyTorch and no network (no Rust toolchain there), into one folder of at most 64 MiB:
#   fabco.xz      the fabco binary, xz-compressed (the release build unless --binary is given)
#   debs/         Debian's Vulkan and EGL loaders (libvulkan1, libegl1, libglvnd0), for dpkg -x
#   data/         a robot-motion CSV of the quick preset (smoke: of the smoke preset)
#   goldens/      the reference images' goldens, as lavapipe drew them (tests/snapshots)
#   bench_idm_torch.py, check.sh, MANIFEST.txt
#
#   scripts/gpu/pack.sh [--smoke] [--binary PATH] [--out DIR] [--limit-mib N]
#
# --smoke packs the given (or the debug) binary and smoke-sized data, for trying the pack and
# the check here (scripts/test does, on lavapipe). Without it the release binary is built
# (`cargo build --release`: minutes warm, 14 to 35 cold on 2 cores). Over the limit, the pack
# says by how much and exits 1. Run the check there with `bash DIR/check.sh`.
set -euo pipefail
cd "$(dirname "$0")/../.."
SMOKE=0 BIN="" OUT="gpu-pack" LIMIT_MIB=64
while [ $# -gt 0 ]; do
  case "$1" in
    --smoke) SMOKE=1; shift ;;
    --binary) BIN="${2:?--binary needs a path}"; shift 2 ;;
    --out) OUT="${2:?--out needs a folder}"; shift 2 ;;
    --limit-mib) LIMIT_MIB="${2:?--limit-mib needs a number}"; shift 2 ;;
    *) echo "pack.sh: unknown option \`$1\`" >&2; exit 2 ;;
  esac
done
TARGET="${CARGO_TARGET_DIR:-$HOME/.cache/fabco-target}"
if [ -z "$BIN" ]; then
  if [ "$SMOKE" = 1 ]; then
    BIN="$TARGET/debug/fabco"
  else
    CARGO_TARGET_DIR="$TARGET" cargo build --release --locked -p fabco --bin fabco
    BIN="$TARGET/release/fabco"
  fi
fi
[ -x "$BIN" ] || { echo "pack.sh: no binary at $BIN" >&2; exit 2; }
rm -rf "$OUT"
mkdir -p "$OUT/debs" "$OUT/data" "$OUT/goldens"

echo "pack.sh: compressing $BIN ($(du -m "$BIN" | cut -f1) MB)"
xz -T0 "$([ "$SMOKE" = 1 ] && echo -1 || echo -6)" -c "$BIN" > "$OUT/fabco.xz"

echo "pack.sh: Debian's loaders"
download() { (cd "$OUT/debs" && apt-get download libvulkan1 libegl1 libglvnd0 >/dev/null 2>&1); }
if ! download; then
  if [ "$(id -u)" = 0 ]; then apt-get update -qq; else sudo apt-get update -qq; fi
  download || { echo "pack.sh: apt-get download of the loaders failed" >&2; exit 1; }
fi

PRESET="$([ "$SMOKE" = 1 ] && echo smoke || echo quick)"
echo "pack.sh: a $PRESET robot-motion CSV"
RUST_LOG=warn "$BIN" collect --preset "$PRESET" --out "$OUT/data/robot_motion.csv" >/dev/null
for g in empty_scene overlay_paths ramp_path_t0 ramp_path_t3; do
  cp "tests/snapshots/$g.png" "$OUT/goldens/"
done
cp scripts/bench_idm_torch.py scripts/gpu/check.sh "$OUT/"
{
  echo "packed $(date -u '+%F %T') UTC from commit $(git rev-parse --short HEAD)$(git diff --quiet || echo ' (with uncommitted changes)')"
  echo "binary: $BIN ($(du -m "$BIN" | cut -f1) MB, $(du -m "$OUT/fabco.xz" | cut -f1) MB compressed)"
  echo "preset of the data: $PRESET; smoke: $SMOKE"
  (cd "$OUT" && find . -type f ! -name MANIFEST.txt -printf '%P %s\n' | sort)
} > "$OUT/MANIFEST.txt"

BYTES="$(du -sb "$OUT" | cut -f1)"
LIMIT=$((LIMIT_MIB * 1024 * 1024))
MIB="$(awk -v b="$BYTES" 'BEGIN { printf "%.1f", b / 1048576 }')"
if [ "$BYTES" -gt "$LIMIT" ]; then
  echo "pack.sh: $OUT is $MIB MiB, $(awk -v b="$BYTES" -v l="$LIMIT" 'BEGIN { printf "%.1f", (b - l) / 1048576 }') MiB over the $LIMIT_MIB MiB limit" >&2
  exit 1
fi
echo "pack.sh: $OUT is $MIB MiB (limit $LIMIT_MIB MiB); run \`bash $OUT/check.sh\` on the GPU machine"
