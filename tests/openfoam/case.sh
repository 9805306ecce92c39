#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# The OpenFOAM case tubemesh writes (--formats foam), run as written: meshes the Y bifurcation
# example, checks the case with checkMesh -allGeometry -allTopology (and its counts of points,
# cells and boundary faces against report.json's), its patches (walls of type
# wall, the inlet and outlets of type patch, named as in report.json), runs simpleFoam on it
# until every initial residual is under 1e-5, and compares the flow into the inlet with the flow
# out of the outlets (the case's flowRatePatch function objects).
#
# Usage: case.sh TUBEMESH_BINARY WORKDIR [extra tubemesh mesh options...]
# Environment:
#   OPENFOAM_BASHRC  sourced when OpenFOAM is not set up (default /usr/share/openfoam/etc/bashrc)
# Exit: 0 pass; 1 failure; 2 bad usage.
set -euo pipefail

# shellcheck source=../script_support.sh
source "$(dirname "${BASH_SOURCE[0]}")/../script_support.sh"
begin_test_script case "TUBEMESH_BINARY WORKDIR [extra tubemesh mesh options...]" 2 any "$@"
shift 2
extra=("$@")
use_openfoam checkMesh simpleFoam foamDictionary

rm -rf "$work/mesh" "$work/y.stl" "$work/y.centerline.vtp"
"$tubemesh" example y -o "$work/y.stl" -q || fail "tubemesh example y failed"
"$tubemesh" mesh "$work/y.stl" -o "$work/mesh" -q --formats foam "${extra[@]}" >"$work/mesh.log" 2>&1 || {
  cat "$work/mesh.log" >&2
  fail "tubemesh mesh failed"
}
case="$work/mesh/openfoam"
[[ -d $case/constant/polyMesh && -f $case/system/controlDict ]] || fail "no OpenFOAM case in $case"
[[ ! -e $work/mesh/hex.msh && ! -e $work/mesh/hex.vtu ]] || fail "--formats foam wrote hex.msh or hex.vtu too"

# The patches: named as report.json's ends, the walls of type wall.
names=$(python3 -c "import json, sys; print(' '.join(sorted(e['name'] for e in json.load(open(sys.argv[1]))['hex']['ends'])))" \
  "$work/mesh/report.json")
[[ $names == "inlet outlet_1 outlet_2" ]] || fail "report.json names the ends '$names', not inlet, outlet_1 and outlet_2"
boundary="$case/constant/polyMesh/boundary"
for patch in $names walls; do
  type=$(foamDictionary -case "$case" -entry "entry0/$patch/type" -value "$boundary" 2>/dev/null) ||
    fail "the case has no patch $patch"
  want=patch
  [[ $patch == walls ]] && want=wall
  [[ $type == "$want" ]] || fail "patch $patch has type $type, not $want"
done

checkMesh -case "$case" -allGeometry -allTopology >"$work/log.checkMesh" 2>&1 || true
verdict=$(grep -E '^ *(Mesh OK\.|Failed [0-9]+ mesh checks\.)' "$work/log.checkMesh" | tail -1 | sed 's/^ *//' || true)
cells=$(sed -n 's/^ *cells: *\([0-9]*\).*/\1/p' "$work/log.checkMesh" | head -1)
non_orth=$(sed -n 's/.*Mesh non-orthogonality Max: *\([^ ]*\).*/\1/p' "$work/log.checkMesh" | head -1)
echo "case: checkMesh: ${verdict:-no verdict} ($cells cells, max non-orthogonality ${non_orth:-?})"
# The same counts as the report: points, cells, boundary faces (faces - internal faces).
python3 - "$work/mesh/report.json" "$work/log.checkMesh" <<'PYEOF' || fail "checkMesh's counts differ from report.json's"
import json, re, sys
hexes = json.load(open(sys.argv[1]))['hex']
log = open(sys.argv[2]).read()
count = {k: int(re.search(r'^\s*%s:\s*(\d+)' % k, log, re.M).group(1)) for k in ('points', 'faces', 'internal faces', 'cells')}
ours = {'points': hexes['points'], 'cells': hexes['count'], 'boundary faces': hexes['boundary_quads']}
theirs = {'points': count['points'], 'cells': count['cells'], 'boundary faces': count['faces'] - count['internal faces']}
print('case: checkMesh reads %(points)d points, %(cells)d cells, %(boundary faces)d boundary faces' % theirs)
if ours != theirs:
    raise SystemExit('case: report.json has %s' % ours)
PYEOF
[[ $verdict == "Mesh OK." ]] || {
  grep -E '^ *\*\*\*' "$work/log.checkMesh" >&2 || true
  fail "checkMesh does not say Mesh OK (see $work/log.checkMesh)"
}

simpleFoam -case "$case" >"$work/log.simpleFoam" 2>&1 || {
  tail -20 "$work/log.simpleFoam" >&2
  fail "simpleFoam failed (see $work/log.simpleFoam)"
}
converged=$(sed -n 's/.*SIMPLE solution converged in \([0-9]*\) iterations.*/\1/p' "$work/log.simpleFoam" | tail -1)
[[ -n $converged ]] || fail "simpleFoam did not bring every initial residual under 1e-5 (see $work/log.simpleFoam)"

# The flows: the last line of each patch's surfaceFieldValue.dat (inflow negative).
python3 - "$case" $names <<'PYEOF' || fail "the flows do not balance"
import glob, sys
case, names = sys.argv[1], sys.argv[2:]
flow = {}
for name in names:
    files = glob.glob('%s/postProcessing/flowRatePatch(name=%s)/*/surfaceFieldValue.dat' % (case, name))
    if not files:
        raise SystemExit('case: no flow rate written for %s' % name)
    last = [l for l in open(sorted(files)[-1]) if l.strip() and not l.startswith('#')][-1]
    flow[name] = float(last.split()[1])
inflow = -flow['inlet']
outflow = sum(v for k, v in flow.items() if k != 'inlet')
balance = abs(outflow - inflow) / inflow
print('case: flow in %.9g, out %.9g (%s), relative difference %.2g' %
      (inflow, outflow, ', '.join('%s %.6g' % (k, v) for k, v in flow.items() if k != 'inlet'), balance))
if not inflow > 0 or balance > 1e-6:
    raise SystemExit(1)
PYEOF
echo "case: simpleFoam converged in $converged iterations"
