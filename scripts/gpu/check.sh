#!/usr/bin/env bash
# The GPU check, run inside the folder scripts/gpu/pack.sh made, on a machine with an NVIDIA
# driver and Python with PyTorch (no network, no Rust). About 5 minutes; every step has its own
# time limit and a step that fails is a row saying so, the rest still run. Writes the table
# (Markdown) to OUT/gpu-check.md and prints it.
#
#   bash check.sh [--smoke] [--out DIR] [--python PYTHON]
#
# --smoke: tiny sizes and the CPU peer of PyTorch where CUDA is missing (scripts/test runs it
# on lavapipe, so the check is known to work before a GPU is at hand).
set -uo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
SMOKE=0 OUT="${OUT:-$HERE/out}" PYTHON="${PYTHON:-python3}"
while [ $# -gt 0 ]; do
  case "$1" in
    --smoke) SMOKE=1; shift ;;
    --out) OUT="${2:?--out needs a folder}"; shift 2 ;;
    --python) PYTHON="${2:?--python needs a path}"; shift 2 ;;
    *) echo "check.sh: unknown option \`$1\`" >&2; exit 2 ;;
  esac
done
mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"
WORK="$(mktemp -d)"
TABLE="$OUT/table.tsv"
: > "$TABLE"
START=$SECONDS
row() { printf '%s\t%s\t%s\t%s\n' "$1" "$2" "$3" "$4" >> "$TABLE"; echo "check.sh: $1 [$2] $3 — $4"; }
export RUST_LOG=warn RUST_BACKTRACE=0 XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$WORK}" CUBECL_AUTOTUNE_LEVEL=minimal

# The loaders: Debian's packages unpacked into a folder of our own (never over /), used when the
# machine has none of its own. NVIDIA's driver files where containers usually mount them.
mkdir -p "$WORK/sysroot"
for f in "$HERE"/debs/*.deb; do dpkg -x "$f" "$WORK/sysroot" || true; done
LIBDIR="$WORK/sysroot/usr/lib/x86_64-linux-gnu"
if [ -e "$LIBDIR/libvulkan.so.1" ] && [ -e "$LIBDIR/libEGL.so.1" ]; then
  LOADERS="unpacked (libvulkan1, libegl1, libglvnd0)"
  if ! ldconfig -p | grep -q 'libvulkan.so.1'; then
    export LD_LIBRARY_PATH="$LIBDIR${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
    LOADERS="$LOADERS, in use (the machine has none)"
  else
    LOADERS="$LOADERS; the machine's own in use"
  fi
else
  LOADERS="the packed loaders did not unpack"
fi
for icd in /usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json /usr/share/vulkan/icd.d/nvidia_icd.json /etc/vulkan/icd.d/nvidia_icd.json; do
  if [ -e "$icd" ] && [ -z "${VK_DRIVER_FILES:-}" ]; then export VK_DRIVER_FILES="$icd"; fi
done
for egl in /usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json /usr/share/glvnd/egl_vendor.d/10_nvidia.json; do
  if [ -e "$egl" ] && [ -z "${__EGL_VENDOR_LIBRARY_FILENAMES:-}" ]; then export __EGL_VENDOR_LIBRARY_FILENAMES="$egl"; fi
done
row "loaders" "-" "$LOADERS" "VK_DRIVER_FILES=${VK_DRIVER_FILES:-unset}"

FABCO="$WORK/fabco"
if xz -dc "$HERE/fabco.xz" > "$FABCO" 2>/dev/null || python3 -c 'import lzma, shutil, sys
with lzma.open(sys.argv[1]) as i, open(sys.argv[2], "wb") as o: shutil.copyfileobj(i, o)' "$HERE/fabco.xz" "$FABCO"; then
  chmod +x "$FABCO"
  row "binary" "-" "$(du -m "$FABCO" | cut -f1) MB unpacked" "$(head -n1 "$HERE/MANIFEST.txt")"
else
  row "binary" "-" "FAILED" "fabco.xz does not decompress"
fi

SIZE_ARG=() STEPS_IDM=50 STEPS_POLICY=200 TORCH_DEVICE=cuda PRESET=quick
if [ "$SMOKE" = 1 ]; then SIZE_ARG=(--smoke); STEPS_IDM=3 STEPS_POLICY=3 PRESET=smoke; fi

# 1. What the binary measures: adapter, burn's training steps on wgpu and the CPU, frames, goldens.
timeout 240 "$FABCO" gpu-check "${SIZE_ARG[@]}" --goldens "$HERE/goldens" --table "$TABLE" \
  > "$OUT/gpu-check.log" 2>&1 || row "fabco gpu-check" "-" "FAILED (exit $?)" "see gpu-check.log"

# 2. PyTorch on the same card, the same nets and batch.
if [ "$SMOKE" = 1 ] && ! "$PYTHON" -c 'import torch; assert torch.cuda.is_available()' 2>/dev/null; then
  TORCH_DEVICE=cpu
fi
HIDDEN=()
[ "$SMOKE" = 1 ] && HIDDEN=(--hidden 64,64)
for model in idm policy; do
  steps="$([ "$model" = idm ] && echo "$STEPS_IDM" || echo "$STEPS_POLICY")"
  if line="$(timeout 120 "$PYTHON" "$HERE/bench_idm_torch.py" --models "$model" --device "$TORCH_DEVICE" \
      --threads "$(nproc)" --steps "$steps" "${HIDDEN[@]}" 2>"$OUT/torch-$model.err" | grep '_train_step/')"; then
    row "$model train" "torch $TORCH_DEVICE" "$(grep -oE '[0-9.]+ steps/s' <<<"$line")" "$line"
  else
    row "$model train" "torch $TORCH_DEVICE" "FAILED" "$(tail -n1 "$OUT/torch-$model.err")"
  fi
done

# 3. The IDM/FDM of the packed robot motion, then the study's policies, on each backend
#    (the study's second run reuses the first's IDM/FDM: its time is demonstrations + policies).
timed() { # label backend limit command...
  local label="$1" backend="$2" limit="$3" t0=$SECONDS; shift 3
  if timeout "$limit" "$@" > "$OUT/$(tr ' /' '__' <<<"$label-$backend").log" 2>&1; then
    row "$label" "$backend" "$((SECONDS - t0)) s" "$*"
  else
    row "$label" "$backend" "FAILED or over ${limit} s" "$*"
  fi
}
# On a software rasteriser (the smoke run) wgpu trains at a few steps a second: step 1 has tried
# it; here the smoke run takes the CPU only.
BACKENDS=(wgpu cpu) BUDGET=420
if [ "$SMOKE" = 1 ]; then
  BACKENDS=(cpu) BUDGET=150
  row "train-dynamics and study" "wgpu" "SKIPPED" "smoke: wgpu on a software rasteriser trains at a few steps a second"
fi
for b in "${BACKENDS[@]}"; do
  timed "train-dynamics $PRESET" "$b" 90 "$FABCO" --backend "$b" train-dynamics --preset "$PRESET" \
    --data "$HERE/data/robot_motion.csv" --out "$WORK/dyn-$b"
done
FIRST="${BACKENDS[0]}"
LEFT=$((BUDGET - (SECONDS - START)))
if [ "$LEFT" -gt 30 ]; then
  timed "study $PRESET (trains its IDM/FDM)" "$FIRST" "$LEFT" "$FABCO" --backend "$FIRST" study --preset "$PRESET" --out "$WORK/study-first"
  for b in "${BACKENDS[@]}"; do
    LEFT=$((BUDGET + 30 - (SECONDS - START)))
    mkdir -p "$WORK/study-$b-2"
    cp -r "$WORK/study-first/dynamics" "$WORK/study-$b-2/" 2>/dev/null || true
    if [ "$LEFT" -gt 20 ]; then
      timed "study $PRESET, IDM/FDM cached (policies)" "$b" "$LEFT" "$FABCO" --backend "$b" study --preset "$PRESET" --out "$WORK/study-$b-2"
    else
      row "study $PRESET, IDM/FDM cached (policies)" "$b" "SKIPPED" "no time left of the budget"
    fi
  done
else
  row "study $PRESET" "-" "SKIPPED" "no time left of the budget"
fi

{
  echo "# GPU check, $(date -u '+%F %T') UTC, $(( SECONDS - START )) s"
  echo
  echo "Machine: $(uname -n), $(nproc) cores; $(nvidia-smi --query-gpu=name,driver_version --format=csv,noheader 2>/dev/null || echo 'no nvidia-smi')"
  echo
  echo "| step | backend | result | detail |"
  echo "| --- | --- | --- | --- |"
  awk -F'\t' '{ gsub(/\|/, "/", $4); printf "| %s | %s | %s | %s |\n", $1, $2, $3, $4 }' "$TABLE"
} > "$OUT/gpu-check.md"
cat "$OUT/gpu-check.md"
rm -rf "$WORK"
