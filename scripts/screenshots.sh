#!/usr/bin/env bash
# The manual's screenshots, taken from the real window under Xvfb, so they can be redrawn after
# any change to the UI: the app runs a scripted session (`fabco app --script ...`), and when it
# says it holds a screen, xwd grabs the display and ImageMagick writes the PNG.
#
#   scripts/screenshots.sh [FABCO_BINARY] [OUT_DIR]   (default: the release build, docs/book/src/images)
#
# Installs Debian's x11-apps (xwd) and imagemagick when missing; needs xvfb and a Vulkan driver.
set -euo pipefail
cd "$(dirname "$0")/.."
FABCO="${1:-${CARGO_TARGET_DIR:-$HOME/.cache/fabco-target}/release/fabco}"
OUT="${2:-docs/book/src/images}"
PACKAGES=()
command -v xwd >/dev/null || PACKAGES+=(x11-apps)
[ -x /usr/bin/convert ] || PACKAGES+=(imagemagick)
command -v Xvfb >/dev/null || PACKAGES+=(xvfb)
if [ "${#PACKAGES[@]}" -gt 0 ]; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${PACKAGES[@]}" >/dev/null
fi
W="$(mktemp -d)"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$W}" XDG_DATA_HOME="$W/xdg" RUST_LOG=warn
DISPLAY_NUM=":$((90 + RANDOM % 9))"
Xvfb "$DISPLAY_NUM" -screen 0 1280x800x24 >/dev/null 2>&1 &
XVFB=$!
trap 'kill $XVFB 2>/dev/null || true; rm -rf "$W"' EXIT
sleep 1

# shot NAME SCRIPT HOLD_SECS [STORE]: run the script (on STORE, default a fresh one), grab the
# window once it holds its screen.
shot() {
  local name="$1" script="$2" hold="$3" store="${4:-$W/$1.sqlite3}" log="$W/$1.log"
  DISPLAY="$DISPLAY_NUM" "$FABCO" --store "$store" app --script "$script" \
    --hold-feedback-secs "$hold" > "$log" 2>&1 &
  local pid=$!
  for _ in $(seq 600); do
    grep -qs "script: holding" "$log" && break
    kill -0 "$pid" 2>/dev/null || { cat "$log"; echo "screenshots.sh: $script ended before its hold" >&2; exit 1; }
    sleep 0.5
  done
  sleep 2 # let the view turn and the plots fill
  xwd -root -silent -display "$DISPLAY_NUM" | /usr/bin/convert xwd:- -crop 1280x720+0+0 +repage "$OUT/$name.png"
  wait "$pid" || { cat "$log"; echo "screenshots.sh: $script failed" >&2; exit 1; }
  echo "screenshots.sh: $OUT/$name.png ($(grep -o 'holding .*' "$log" | head -1))"
}
mkdir -p "$OUT"
shot app-feedback accept-one 6
shot app-training train-starter 10
# The other screens on a smoke study's store (4 synthetic participants, their sessions and
# accepted demonstrations, an evaluation with Table I), each held by `show-<screen>`.
"$FABCO" study --preset smoke --seed 3 --out "$W/study" --write-store --store "$W/study.sqlite3" > "$W/study.log" 2>&1 \
  || { cat "$W/study.log"; echo "screenshots.sh: the smoke study failed" >&2; exit 1; }
for screen in setup sessions evaluate questionnaire results; do
  shot "app-$screen" "show-$screen" 3 "$W/study.sqlite3"
done
