#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# The vessel-wall mesh (--wall-thickness, --wall-layers) solved by CalculiX: the straight tube's
# wall as a linear elastic solid (E 1000, Poisson 0.3) under an inner pressure of 1 on its face
# surface inner_faces, both rings held axially (plane strain), and three nodes of a ring, a
# quarter turn apart, held in the tangential direction of a cylindrical frame against the three
# in-plane rigid motions (two nodes leave one free; held in x or y instead, a node a little off
# the axis would bend the ring). Each element's hoop stress (the mean of its integration points',
# at its centroid's radius), but for the few on the pins, must be within 2 % of Lame's
# thick-walled cylinder,
# sigma_theta(r) = p a^2 / (b^2 - a^2) (1 + b^2 / r^2), a and b the wall's inner and outer radii as
# meshed (the mean radius of the node sets inner and outer).
#
# Usage: lame.sh TUBEMESH_BINARY WORKDIR [extra tubemesh mesh options...]
# Exit: 0 pass; 1 failure; 2 bad usage.
set -euo pipefail

# shellcheck source=../script_support.sh
source "$(dirname "${BASH_SOURCE[0]}")/../script_support.sh"
begin_test_script lame "TUBEMESH_BINARY WORKDIR [extra tubemesh mesh options...]" 2 any "$@"
shift 2
extra=("$@")
command -v ccx >/dev/null || fail "CalculiX's ccx is not on PATH (Debian package calculix-ccx)"

rm -rf "$work/mesh"
# Three times the example's triangles: at its default density the fit follows the input's facets,
# 1.2 % out of round, and the ring bends under the pressure (elements' hoop stress 6.6 % off
# Lame's); at 3 the wall is round within 0.06 %.
"$tubemesh" example cylinder --density 3 -o "$work/cylinder.stl" -q || fail "tubemesh example cylinder failed"
"$tubemesh" mesh "$work/cylinder.stl" -o "$work/mesh" -q --formats inp "${extra[@]}" >"$work/mesh.log" 2>&1 || {
  cat "$work/mesh.log" >&2
  fail "tubemesh mesh failed"
}
[[ -s $work/mesh/wall.inp ]] || fail "no wall.inp in $work/mesh (is --wall-thickness among the options?)"

# Reading wall.inp (standard library only): its nodes, elements and node sets.
cat >"$work/wall_inp.py" <<'PYEOF'
import re
class Deck:
    def __init__(self, path):
        self.text = open(path).read()
        self.nodes = {}
        for line in self.text[self.text.index('*NODE'):self.text.index('*ELEMENT')].split('\n')[1:]:
            if line.strip():
                i, x, y, z = line.split(',')
                self.nodes[int(i)] = (float(x), float(y), float(z))
        block = self.text[self.text.index('*ELEMENT'):]
        self.elements = {}
        for line in block[block.index('\n') + 1:block.index('\n*')].split('\n'):
            ids = [int(x) for x in line.split(',') if x.strip()]
            self.elements[ids[0]] = ids[1:]
    def node_set(self, name):
        m = re.search(r'\*NSET, NSET=%s\n(.*?)\n\*' % name, self.text, re.S)
        if not m:
            raise SystemExit('lame: wall.inp has no node set %s' % name)
        return [int(x) for x in m.group(1).replace('\n', ',').split(',') if x.strip()]
PYEOF

# The deck around wall.inp.
PYTHONPATH="$work" python3 - "$work" <<'PYEOF' || fail "cannot set up the CalculiX deck"
import re, sys
from wall_inp import Deck
work = sys.argv[1]
deck = Deck(work + '/mesh/wall.inp')
text, nodes, node_set = deck.text, deck.nodes, deck.node_set
rings = re.findall(r'\*NSET, NSET=(ring_\w+)\n', text)
if len(rings) != 2:
    raise SystemExit('lame: wall.inp has rings %s, not two' % rings)
ring = node_set(rings[0])
pins = [max(ring, key=lambda n: nodes[n][0]), max(ring, key=lambda n: nodes[n][1]),
        min(ring, key=lambda n: nodes[n][0])]
open(work + '/job.inp', 'w').write('''*INCLUDE, INPUT=mesh/wall.inp
*MATERIAL, NAME=WALL
*ELASTIC
1000., 0.3
*SOLID SECTION, ELSET=EALL, MATERIAL=WALL
*NSET, NSET=PINS
%d, %d, %d
*TRANSFORM, NSET=PINS, TYPE=C
0., 0., 0., 0., 0., 1.
*BOUNDARY
%s, 3, 3, 0.
%s, 3, 3, 0.
PINS, 2, 2, 0.
*STEP
*STATIC
*DSLOAD
inner_faces, P, 1.
*EL PRINT, ELSET=EALL
S
*END STEP
''' % (pins[0], pins[1], pins[2], rings[0], rings[1]))
PYEOF

(cd "$work" && ccx -i job >"$work/log.ccx" 2>&1) || {
  tail -20 "$work/log.ccx" >&2
  fail "ccx failed (see $work/log.ccx)"
}
PYTHONPATH="$work" python3 - "$work" <<'PYEOF' || fail "the hoop stress is not Lame's"
import math, sys
from wall_inp import Deck
work = sys.argv[1]
deck = Deck(work + '/mesh/wall.inp')
nodes, elements = deck.nodes, deck.elements
def radius_of(name):
    ids = deck.node_set(name)
    return sum(math.hypot(nodes[n][0], nodes[n][1]) for n in ids) / len(ids)
a, b = radius_of('inner'), radius_of('outer')
stress = {}
for line in open(work + '/job.dat'):
    parts = line.split()
    if len(parts) == 8 and parts[0].isdigit():
        stress.setdefault(int(parts[0]), []).append([float(x) for x in parts[2:]])
if len(stress) != len(elements):
    raise SystemExit('lame: stresses of %d elements in job.dat, the mesh has %d' % (len(stress), len(elements)))
# The pins carry what the pressure leaves unbalanced (about 3e-3 here: the two ends' planes are
# not quite parallel), and the elements on them feel it (4 %): they are left out, and counted.
for line in open(work + '/job.inp').read().split('*NSET, NSET=PINS\n')[1].split('\n')[:1]:
    pins = {int(x) for x in line.split(',') if x.strip()}
worst, worst_at, skipped = 0.0, None, 0
for e, points in stress.items():
    if pins & set(elements[e]):
        skipped += 1
        continue
    sxx, syy, szz, sxy, sxz, syz = [sum(p[k] for p in points) / len(points) for k in range(6)]
    x = sum(nodes[n][0] for n in elements[e]) / 8.0
    y = sum(nodes[n][1] for n in elements[e]) / 8.0
    r = math.hypot(x, y)
    c, s = x / r, y / r
    hoop = sxx * s * s + syy * c * c - 2.0 * sxy * s * c
    lame = a * a / (b * b - a * a) * (1.0 + b * b / (r * r))
    error = abs(hoop / lame - 1.0)
    if error > worst:
        worst, worst_at = error, (x, y, r, hoop, lame)
print('lame: %d elements, a %.6f, b %.6f; the hoop stress within %.3f %% of Lame\'s on all but the %d on the pins '
      '(the worst at r %.4f: %.5f against %.5f)'
      % (len(elements), a, b, 100.0 * worst, skipped, worst_at[2], worst_at[3], worst_at[4]))
if worst > 0.02:
    raise SystemExit(1)
PYEOF
echo "lame: PASS"
