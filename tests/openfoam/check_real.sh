#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# OpenFOAM's verdict on the case tubemesh writes for every real model the manifest marks `mesh`:
# meshes each with --formats foam, runs checkMesh -allGeometry -allTopology on the case and fails
# unless every one says "Mesh OK" with its walls of type wall. Prints one line per model.
#
# Usage: check_real.sh TUBEMESH_BINARY WORKDIR REAL_DATA_DIR [extra tubemesh mesh options...]
# Skips (exit 0, saying so) when REAL_DATA_DIR has no MANIFEST.tsv.
# Exit: 0 pass or skipped; 1 failure; 2 bad usage.
set -euo pipefail

# shellcheck source=../script_support.sh
source "$(dirname "${BASH_SOURCE[0]}")/../script_support.sh"
begin_test_script check_real "TUBEMESH_BINARY WORKDIR REAL_DATA_DIR [extra tubemesh mesh options...]" 3 any "$@"
data=$3
shift 3
extra=("$@")

if [[ ! -f $data/MANIFEST.tsv ]]; then
  echo "check_real: SKIPPED: no real data at $data"
  exit 0
fi
use_openfoam checkMesh foamDictionary

failures=0
# The manifest's rows to mesh: the file name in column 1, the last column beginning with mesh.
while IFS= read -r name; do
  out="$work/${name%.*}"
  rm -rf "$out"
  set +e
  "$tubemesh" mesh "$data/$name" -o "$out" -q --formats foam "${extra[@]}" >"$work/${name%.*}.log" 2>&1
  rc=$?
  set -e
  if [[ ! -d $out/openfoam/constant/polyMesh ]]; then
    echo "check_real: $name: no case (tubemesh exited $rc, see $work/${name%.*}.log)"
    failures=$((failures + 1))
    continue
  fi
  checkMesh -case "$out/openfoam" -allGeometry -allTopology >"$out/log.checkMesh" 2>&1 || true
  verdict=$(grep -E '^ *(Mesh OK\.|Failed [0-9]+ mesh checks\.)' "$out/log.checkMesh" | tail -1 | sed 's/^ *//' || true)
  cells=$(sed -n 's/^ *cells: *\([0-9]*\).*/\1/p' "$out/log.checkMesh" | head -1)
  non_orth=$(sed -n 's/.*Mesh non-orthogonality Max: *\([^ ]*\).*/\1/p' "$out/log.checkMesh" | head -1)
  walls=$(foamDictionary -case "$out/openfoam" -entry entry0/walls/type -value \
    "$out/openfoam/constant/polyMesh/boundary" 2>/dev/null || echo none)
  echo "check_real: $name: ${verdict:-no verdict}, $cells cells, max non-orthogonality ${non_orth:-?}," \
    "walls of type $walls (tubemesh exit $rc)"
  if [[ $verdict != "Mesh OK." || $walls != wall ]]; then
    grep -E '^ *\*\*\*' "$out/log.checkMesh" | sed 's/^ */check_real:   /' || true
    failures=$((failures + 1))
  fi
  rm -rf "$out/openfoam/constant/polyMesh" # large; the log stays
done < <(awk -F'\t' 'NR > 1 && $NF ~ /^mesh/ {print $1}' "$data/MANIFEST.tsv")

if ((failures > 0)); then
  echo "check_real: FAIL: $failures model(s) without a case checkMesh calls OK" >&2
  exit 1
fi
echo "check_real: PASS"
