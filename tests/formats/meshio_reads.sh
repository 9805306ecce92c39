#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# meshio (Debian's python3-meshio) reads every volume format tubemesh writes with the same counts:
# the Y example meshed with flow extensions and a vessel wall, --formats vtu,msh,inp,exo; hex.vtu,
# .msh, .inp and .exo must each give the report's points and hexes, all but hex.vtu the boundary
# patches by name (with the report's end names), and hex.msh the boundary quads; likewise wall.*
# with report.json's wall block and its patches. And VTK's own Exodus reader (vtkExodusIIReader,
# Debian's python3-vtk9) reads hex.exo and wall.exo with those counts, a side set and a node set per
# patch, each side set with the patch's quads.
#
# Usage: meshio_reads.sh TUBEMESH_BINARY WORKDIR
# Exit: 0 pass; 1 failure; 2 bad usage.
set -euo pipefail
# shellcheck source=../script_support.sh
source "$(dirname "${BASH_SOURCE[0]}")/../script_support.sh"
begin_test_script meshio_reads "TUBEMESH_BINARY WORKDIR" 2 2 "$@"
# Debian's Python, where python3-meshio installs (a python3 earlier on PATH may lack it).
python=${TUBEMESH_PYTHON:-/usr/bin/python3}
"$python" -c "import meshio" 2>/dev/null || fail "python3-meshio is not installed for $python"
rm -rf "$work/mesh"
"$tubemesh" example y -o "$work/y.stl" -q || fail "tubemesh example y failed"
"$tubemesh" mesh "$work/y.stl" -o "$work/mesh" -q --levels 1 --formats vtu,msh,inp,exo --extend 1 \
  --wall-thickness 0.1r --wall-layers 2 || fail "tubemesh mesh failed"
"$python" - "$work/mesh" <<'PYEOF' || fail "meshio's counts differ"
import json, sys, meshio
out = sys.argv[1]
report = json.load(open(out + '/report.json'))
hexes, wall = report['hex'], report['wall']
meshes = {
    'hex': (hexes['points'], hexes['count'], sorted(['walls'] + [e['name'] for e in hexes['ends']]),
            hexes['boundary_quads']),
    'wall': (wall['points'], wall['count'], sorted(p['name'] for p in wall['patches']),
             sum(p['quads'] for p in wall['patches'])),
}
bad = []
for prefix, (points, count, names, quads) in meshes.items():
    for name in (prefix + ext for ext in ('.vtu', '.msh', '.inp', '.exo')):
        mesh = meshio.read(out + '/' + name)
        counts = {}
        for block in mesh.cells:
            counts[block.type] = counts.get(block.type, 0) + len(block.data)
        sets = sorted(s for s in list(mesh.cell_sets) + list(mesh.point_sets) if s in names)
        print('meshio_reads: %s: %d points, %d hexahedra, %d quads, patches %s' %
              (name, len(mesh.points), counts.get('hexahedron', 0), counts.get('quad', 0), ', '.join(sets) or '-'))
        if len(mesh.points) != points or counts.get('hexahedron', 0) != count:
            bad.append(name + ': points or hexes differ from the report (%d, %d)' % (points, count))
        if not name.endswith('.vtu') and sets != names:
            bad.append(name + ': patches %s, not %s' % (sets, names))
        if name.endswith('.msh') and counts.get('quad', 0) != quads:
            bad.append(name + ': %d quads, not the report\'s %d' % (counts.get('quad', 0), quads))
for b in bad:
    print('meshio_reads: ' + b)
sys.exit(1 if bad else 0)
PYEOF
"$python" -c "import vtk" 2>/dev/null || fail "python3-vtk9 is not installed for $python"
"$python" - "$work/mesh" <<'PYEOF' || fail "VTK's Exodus reader's counts differ"
import json, sys, vtk
out = sys.argv[1]
report = json.load(open(out + '/report.json'))
hexes, wall = report['hex'], report['wall']
bad = []
for prefix, points, count, patches in (
        ('hex', hexes['points'], hexes['count'], None),
        ('wall', wall['points'], wall['count'], {p['name']: p['quads'] for p in wall['patches']})):
    reader = vtk.vtkExodusIIReader()
    reader.SetFileName(out + '/' + prefix + '.exo')
    reader.UpdateInformation()
    for kind in (vtk.vtkExodusIIReader.SIDE_SET, vtk.vtkExodusIIReader.NODE_SET):
        for i in range(reader.GetNumberOfObjects(kind)):
            reader.SetObjectStatus(kind, i, 1)
    reader.Update()
    blocks = vtk.vtkCompositeDataSet.SafeDownCast(reader.GetOutput())
    found = {}
    it = blocks.NewIterator()
    it.InitTraversal()
    while not it.IsDoneWithTraversal():
        data = it.GetCurrentDataObject()
        name = it.GetCurrentMetaData().Get(vtk.vtkCompositeDataSet.NAME())
        found.setdefault(name, []).append(data.GetNumberOfCells())
        it.GoToNextItem()
    element_blocks = [reader.GetObjectName(vtk.vtkExodusIIReader.ELEM_BLOCK, i)
                      for i in range(reader.GetNumberOfObjects(vtk.vtkExodusIIReader.ELEM_BLOCK))]
    cells = sum(sum(found.get(b, [0])[:1]) for b in element_blocks)
    side_sets = {reader.GetObjectName(vtk.vtkExodusIIReader.SIDE_SET, i): found.get(
        reader.GetObjectName(vtk.vtkExodusIIReader.SIDE_SET, i), [0])[0]
        for i in range(reader.GetNumberOfObjects(vtk.vtkExodusIIReader.SIDE_SET))}
    node_sets = sorted(reader.GetObjectName(vtk.vtkExodusIIReader.NODE_SET, i)
                       for i in range(reader.GetNumberOfObjects(vtk.vtkExodusIIReader.NODE_SET)))
    node_count = reader.GetTotalNumberOfNodes()
    print('meshio_reads: vtkExodusIIReader: %s.exo: %d points, %d hexahedra in %d blocks, side sets %s, node sets %s'
          % (prefix, node_count, cells, len(element_blocks),
             ', '.join('%s %d' % kv for kv in sorted(side_sets.items())), ', '.join(node_sets)))
    if node_count != points or cells != count:
        bad.append('%s.exo: points or hexes differ from the report (%d, %d)' % (prefix, points, count))
    if sorted(side_sets) != node_sets:
        bad.append('%s.exo: side sets %s, node sets %s' % (prefix, sorted(side_sets), node_sets))
    if patches is not None and side_sets != patches:
        bad.append('%s.exo: side sets %s, not the report\'s %s' % (prefix, side_sets, patches))
    if patches is None and sum(side_sets.values()) != hexes['boundary_quads']:
        bad.append('hex.exo: %d sides, not the report\'s %d boundary quads' % (sum(side_sets.values()),
                                                                              hexes['boundary_quads']))
for b in bad:
    print('meshio_reads: ' + b)
sys.exit(1 if bad else 0)
PYEOF
echo "meshio_reads: PASS"
