#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# The Abaqus / CalculiX deck tubemesh writes (--formats inp), solved by CalculiX: the straight
# tube example as a linear elastic solid (E 1000, Poisson 0.3), its inlet held axially (and one
# node, then another, sideways, against rigid motion), a pressure of 1 on the outlet's face
# surface. The inlet's axial reaction must equal the pressure times the outlet's area within 1e-6
# (equilibrium: the node sets, the face surface and its faces' numbering read as meant), and the
# outlet move by about p L / E (L the distance between the ends; within 3 %, as the fitted tube
# is not exactly prismatic).
#
# Usage: uniaxial.sh TUBEMESH_BINARY WORKDIR [extra tubemesh mesh options...]
# Exit: 0 pass; 1 failure; 2 bad usage.
set -euo pipefail

# shellcheck source=../script_support.sh
source "$(dirname "${BASH_SOURCE[0]}")/../script_support.sh"
begin_test_script uniaxial "TUBEMESH_BINARY WORKDIR [extra tubemesh mesh options...]" 2 any "$@"
shift 2
extra=("$@")
command -v ccx >/dev/null || fail "CalculiX's ccx is not on PATH (Debian package calculix-ccx)"

rm -rf "$work/mesh"
"$tubemesh" example cylinder -o "$work/cylinder.stl" -q || fail "tubemesh example cylinder failed"
"$tubemesh" mesh "$work/cylinder.stl" -o "$work/mesh" -q --formats inp "${extra[@]}" >"$work/mesh.log" 2>&1 || {
  cat "$work/mesh.log" >&2
  fail "tubemesh mesh failed"
}
[[ -s $work/mesh/hex.inp ]] || fail "no hex.inp in $work/mesh"

# The deck around hex.inp, and the expected displacement.
python3 - "$work" <<'PYEOF' || fail "cannot set up the CalculiX deck"
import json, re, sys
work = sys.argv[1]
report = json.load(open(work + '/mesh/report.json'))
ends = {e['name']: e for e in report['hex']['ends']}
inlet, outlet = ends['inlet'], ends['outlet_1']
for e in (inlet, outlet):
    if abs(abs(e['normal'][2]) - 1.0) > 1e-9:
        raise SystemExit('uniaxial: the tube is not along z (end normal %s)' % e['normal'])
text = open(work + '/mesh/hex.inp').read()
node_block = text[text.index('*NODE'):text.index('*ELEMENT')].split('\n')[1:]
nodes = {}
for line in node_block:
    if line.strip():
        i, x, y, z = line.split(',')
        nodes[int(i)] = (float(x), float(y), float(z))
m = re.search(r'\*NSET, NSET=inlet\n(.*?)\n\*', text, re.S)
inlet_nodes = [int(x) for x in m.group(1).replace('\n', ',').split(',') if x.strip()]
cx, cy = inlet['centre'][0], inlet['centre'][1]
a = min(inlet_nodes, key=lambda n: (nodes[n][0] - cx) ** 2 + (nodes[n][1] - cy) ** 2)
b = max(inlet_nodes, key=lambda n: nodes[n][0])
length = abs(outlet['centre'][2] - inlet['centre'][2])
open(work + '/job.inp', 'w').write('''*INCLUDE, INPUT=mesh/hex.inp
*MATERIAL, NAME=SOLID
*ELASTIC
1000., 0.3
*SOLID SECTION, ELSET=EALL, MATERIAL=SOLID
*BOUNDARY
inlet, 3, 3, 0.
%d, 1, 2, 0.
%d, 2, 2, 0.
*STEP
*STATIC
*DSLOAD
outlet_1_faces, P, 1.
*NODE PRINT, NSET=outlet_1
U
*NODE PRINT, NSET=inlet, TOTALS=ONLY
RF
*END STEP
''' % (a, b))
sign = 1.0 if outlet['centre'][2] > inlet['centre'][2] else -1.0
open(work + '/expected', 'w').write('%r %r %d\n' % (-sign * length / 1000.0, sign * outlet['area'], len(nodes)))
PYEOF

(cd "$work" && ccx -i job >"$work/log.ccx" 2>&1) || {
  tail -20 "$work/log.ccx" >&2
  fail "ccx failed (see $work/log.ccx)"
}
python3 - "$work" <<'PYEOF' || fail "CalculiX's reaction or displacement is off"
import sys
work = sys.argv[1]
expected, force, nodes = open(work + '/expected').read().split()
expected, force = float(expected), float(force)
lines = open(work + '/job.dat').read().split('\n')
start = next(i for i, l in enumerate(lines) if 'displacements' in l)
uz = [float(l.split()[3]) for l in lines[start:] if len(l.split()) == 4 and l.split()[0].isdigit()]
total = next(i for i, l in enumerate(lines) if 'total force' in l)
rz = float(next(l for l in lines[total + 1:] if l.strip()).split()[2])
if not uz:
    raise SystemExit('uniaxial: no displacements in job.dat')
mean = sum(uz) / len(uz)
# Equilibrium, exact whatever the shape: the inlet holds the pressure on the outlet's faces.
force_error = abs(rz / force - 1.0)
error = abs(mean / expected - 1.0)
print('uniaxial: %s nodes; the inlet\'s axial reaction %.9g against p x the outlet\'s area %.9g (relative %.2g);'
      ' the outlet moves %.6g against p L / E = %.6g (relative %.2g; the tube is not exactly prismatic)'
      % (nodes, rz, force, force_error, mean, expected, error))
if force_error > 1e-6 or error > 0.03:
    raise SystemExit(1)
PYEOF
echo "uniaxial: PASS"
