#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# meshio (Debian's python3-meshio) reads every volume format tubemesh writes with the same counts:
# the Y example meshed with --formats vtu,msh,inp,exo; hex.vtu, .msh, .inp and .exo must each give the
# report's points and hexes, all but hex.vtu the boundary patches by name (with the report's
# end names), and hex.msh the boundary quads.
#
# Usage: meshio_reads.sh TUBEMESH_BINARY WORKDIR
# Exit: 0 pass; 1 failure; 2 bad usage.
set -euo pipefail
if [[ $# -ne 2 ]]; then
  echo "usage: $0 TUBEMESH_BINARY WORKDIR" >&2
  exit 2
fi
script=meshio_reads
# shellcheck source=../script_support.sh
source "$(dirname "${BASH_SOURCE[0]}")/../script_support.sh"
take_binary_and_work "$1" "$2"
# Debian's Python, where python3-meshio installs (a python3 earlier on PATH may lack it).
python=${TUBEMESH_PYTHON:-/usr/bin/python3}
"$python" -c "import meshio" 2>/dev/null || fail "python3-meshio is not installed for $python"
rm -rf "$work/mesh"
"$tubemesh" example y -o "$work/y.stl" -q || fail "tubemesh example y failed"
"$tubemesh" mesh "$work/y.stl" -o "$work/mesh" -q --levels 1 --formats vtu,msh,inp,exo || fail "tubemesh mesh failed"
"$python" - "$work/mesh" <<'PYEOF' || fail "meshio's counts differ"
import json, sys, meshio
out = sys.argv[1]
hexes = json.load(open(out + '/report.json'))['hex']
names = sorted(['walls'] + [e['name'] for e in hexes['ends']])
bad = []
for name in ("hex.vtu", "hex.msh", "hex.inp", "hex.exo"):
    mesh = meshio.read(out + '/' + name)
    counts = {}
    for block in mesh.cells:
        counts[block.type] = counts.get(block.type, 0) + len(block.data)
    sets = sorted(s for s in list(mesh.cell_sets) + list(mesh.point_sets) if s in names)
    print('meshio_reads: %s: %d points, %d hexahedra, %d quads, patches %s' %
          (name, len(mesh.points), counts.get('hexahedron', 0), counts.get('quad', 0), ', '.join(sets) or '-'))
    if len(mesh.points) != hexes['points'] or counts.get('hexahedron', 0) != hexes['count']:
        bad.append(name + ': points or hexes differ from the report (%d, %d)' % (hexes['points'], hexes['count']))
    if name != 'hex.vtu' and sets != names:
        bad.append(name + ': patches %s, not %s' % (sets, names))
    if name == 'hex.msh' and counts.get('quad', 0) != hexes['boundary_quads']:
        bad.append(name + ': %d quads, not the report\'s %d' % (counts.get('quad', 0), hexes['boundary_quads']))
for b in bad:
    print('meshio_reads: ' + b)
sys.exit(1 if bad else 0)
PYEOF
echo "meshio_reads: PASS"
