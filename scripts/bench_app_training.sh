#!/usr/bin/env bash
# The app's training cost and frame time, measured side by side on this machine:
#   1. `fabco app --script train-quick --frame-stats` under Xvfb: the quick IDM trains on the
#      Training screen while the window repaints as fast as it can (the worst case); prints the
#      in-app IDM epochs/s and the frame times;
#   2. `fabco app --script train-quick` without frame statistics: the screen repaints on the
#      job's events and twice a second, as for a user; prints the in-app IDM epochs/s;
#   3. `fabco train-dynamics --preset quick --epochs $CLI_EPOCHS` (default 12) on the same robot
#      data: the CLI's rate.
# Rounds alternate so that drift of the machine shows; CONTINUOUS=0 leaves out the first run.
# Needs xvfb-run and a built fabco (FABCO=path/to/fabco, default: the release binary, else the
# debug one).
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET="${CARGO_TARGET_DIR:-$HOME/.cache/fabco-target}"
FABCO="${FABCO:-$( [ -x "$TARGET/release/fabco" ] && echo "$TARGET/release/fabco" || echo "$TARGET/debug/fabco")}"
WORK="$(mktemp -d)"
ROUNDS="${ROUNDS:-2}"
HOLD_S="${HOLD_S:-75}"
CONTINUOUS="${CONTINUOUS:-1}"
CLI_EPOCHS="${CLI_EPOCHS:-12}"
export FABCO_BACKEND=cpu RUST_LOG=warn XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$WORK}"
echo "binary: $FABCO; work: $WORK"
"$FABCO" collect --preset quick --out "$WORK/q.csv" > /dev/null
app() {
  rm -rf "$WORK/xdg" "$WORK"/s.sqlite3*
  XDG_DATA_HOME="$WORK/xdg" xvfb-run -a -s "-screen 0 1280x800x24" "$FABCO" --store "$WORK/s.sqlite3" \
    app --script train-quick --hold-feedback-secs "$HOLD_S" --msaa 1 "$@" 2>&1 | grep -E "script: training|Training screen" || true
}
for round in $(seq "$ROUNDS"); do
  if [ "$CONTINUOUS" != 0 ]; then
    echo "== round $round: app, repainting continuously"
    app --frame-stats
  fi
  echo "== round $round: app, repainting on events"
  app
  echo "== round $round: CLI"
  rm -rf "$WORK/m"
  "$FABCO" train-dynamics --preset quick --data "$WORK/q.csv" --epochs "$CLI_EPOCHS" --out "$WORK/m" 2>&1 | grep -E "^idm:" || true
done
