#!/usr/bin/env bash
# A study store on read-only media: `fabco report` reads it and writes its report elsewhere;
# an import into it fails with an error that says read-only, and the store is unchanged. The
# store sits on a read-only bind mount (as an archived study or a shared folder would), which
# needs root: as root a chmod stops nothing.
#
#   scripts/check_read_only_store.sh FABCO_BINARY STORE DATASET
set -euo pipefail
FABCO="$1" STORE="$2" DATASET="$3"
[ "$(id -u)" = 0 ] || { echo "read-only store check: needs root for the bind mount" >&2; exit 1; }
W="$(mktemp -d)"
mkdir -p "$W/src" "$W/ro"
cleanup() { umount "$W/ro" 2>/dev/null || true; rm -rf "$W"; }
trap cleanup EXIT
fail() { echo "read-only store check: FAILED: $*" >&2; exit 1; }
cp "$STORE" "$W/src/s.sqlite3"
mount --bind "$W/src" "$W/ro"
mount -o remount,bind,ro "$W/ro"
touch "$W/ro/probe" 2>/dev/null && fail "the mount is writable"
BEFORE="$(sha256sum < "$W/ro/s.sqlite3")"
export RUST_LOG=warn RUST_BACKTRACE=0
"$FABCO" --store "$W/ro/s.sqlite3" report --out "$W/report" > "$W/report.log" 2>&1 \
  || { cat "$W/report.log"; fail "fabco report on a read-only store failed"; }
[ -s "$W/report/table1.csv" ] || [ -n "$(ls "$W/report")" ] || fail "the report wrote nothing"
if "$FABCO" --store "$W/ro/s.sqlite3" import lerobot "$DATASET" > "$W/import.log" 2>&1; then
  fail "an import into a read-only store was accepted"
fi
grep -q "is read-only" "$W/import.log" || { cat "$W/import.log"; fail "the import's error does not say read-only"; }
[ "$(sha256sum < "$W/ro/s.sqlite3")" = "$BEFORE" ] || fail "the store changed"
ls "$W/ro" | grep -qv '^s.sqlite3$' && fail "files were left beside the store: $(ls "$W/ro")"
echo "read-only store check: report written from a read-only mount ($(ls "$W/report" | wc -l) files); import refused: $(grep -o 'is read-only[^:]*' "$W/import.log" | head -1)"
