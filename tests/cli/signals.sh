#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# SIGINT and SIGTERM in the middle of a run: tubemesh exits with 128 + the signal (130, 143) and
# one error line, and leaves in OUTDIR neither its staging folder nor the earlier run's results
# (only a user's own file).
#
# Usage: signals.sh TUBEMESH_BINARY WORKDIR
# Exit: 0 pass; 1 failure; 2 bad usage.
set -euo pipefail
# shellcheck source=../script_support.sh
source "$(dirname "${BASH_SOURCE[0]}")/../script_support.sh"
begin_test_script signals "TUBEMESH_BINARY WORKDIR" 2 2 "$@"

# A tree that takes some seconds, meshed once so that OUTDIR holds an earlier result.
"$tubemesh" example random --branches 30 --seed 3 -o "$work/tree.stl" -q || fail "tubemesh example failed"
"$tubemesh" example y -o "$work/y.stl" -q || fail "tubemesh example y failed"
for signal in INT TERM; do
  out="$work/out-$signal"
  rm -rf "$out"
  "$tubemesh" mesh "$work/y.stl" -o "$out" -q --levels 1 || fail "the earlier run failed"
  echo mine >"$out/notes.txt"
  "$tubemesh" mesh "$work/tree.stl" -o "$out" -q 2>"$work/stderr-$signal" &
  pid=$!
  # Signalled once it is at work: its staging folder exists.
  for _ in $(seq 1 200); do
    compgen -G "$out/.tubemesh-partial-*" >/dev/null && break
    sleep 0.05
  done
  sleep 1
  kill -s "$signal" "$pid" 2>/dev/null || fail "SIG$signal: the run ended before the signal (a larger tree is needed)"
  code=0
  wait "$pid" || code=$?
  left=$(cd "$out" && ls -A | tr '\n' ' ')
  echo "signals: SIG$signal: exit $code, stderr '$(cat "$work/stderr-$signal")', OUTDIR holds: $left"
  want=$((128 + $(kill -l "$signal")))
  [[ $code -eq $want ]] || fail "SIG$signal: exit $code, not $want"
  [[ $(wc -l <"$work/stderr-$signal") -eq 1 ]] || fail "SIG$signal: not one line on stderr"
  [[ $left == "notes.txt " ]] || fail "SIG$signal: OUTDIR holds $left"
done
echo "signals: PASS"
