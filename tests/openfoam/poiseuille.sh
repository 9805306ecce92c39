#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# Hagen-Poiseuille check of the hex mesh: meshes the straight-tube example (radius 1, length 10),
# solves steady laminar pipe flow at Reynolds 20 with OpenFOAM's simpleFoam (one process) and
# compares the axial pressure gradient over the middle half of the tube with the analytic one,
# dp/dz = -8 nu Q / (pi R^4). Why: a solver sees what the quality figures do not (a wall off the
# input, cells that bias the gradient), and the answer is known exactly.
#
# Usage: poiseuille.sh TUBEMESH_BINARY WORKDIR [extra tubemesh mesh options...]
# Environment:
#   POISEUILLE_MAX_ERROR       fail when |error| exceeds this many percent (unset: only report)
#   POISEUILLE_MAX_ITERATIONS  SIMPLE iteration cap (default 1000, about 2.5 min at 50k cells on one
#                              core; 50k cells converge in about 200; not converged by then = failure)
#   OPENFOAM_BASHRC            sourced when OpenFOAM is not set up (default /usr/share/openfoam/etc/bashrc)
# Exit: 0 pass (or report only); 1 failure (mesh, conversion, solver, convergence, error threshold);
# 2 bad usage.
# shellcheck disable=SC2154  # the helpers' variables come from eval of their output
set -euo pipefail

# shellcheck source=../script_support.sh
source "$(dirname "${BASH_SOURCE[0]}")/../script_support.sh"
begin_test_script poiseuille "TUBEMESH_BINARY WORKDIR [extra tubemesh mesh options...]" 2 any "$@"
shift 2
extra=("$@")
max_iterations=${POISEUILLE_MAX_ITERATIONS:-1000}

# The example's radius (src/tubemesh/synth/examples.cpp: radius 1, z from 0 to 10; the mesh's ends
# are trimmed a little, so the fit takes the middle half of the distance between the mesh's ends).
# Re 20 on the diameter with mean velocity 1 gives nu = Umean * 2R / Re = 0.1.
radius=1
umean=1
reynolds=20
nu=$(python3 -c "print($umean * 2 * $radius / $reynolds)")

now() { date +%s.%N; }
elapsed() { python3 -c "print(f'{$(now) - $1:.1f}')"; }

command -v python3 >/dev/null || fail "python3 is needed"
use_openfoam checkMesh simpleFoam postProcess foamDictionary

rm -rf "$work/mesh" "$work/case" "$work/cylinder.stl" "$work/cylinder.centerline.vtp"
tools="$work/poiseuille_tools.py"
case="$work/case"
t_start=$(now)

# ---------------------------------------------------------------------------------------------
# Python helpers (standard library only): report.json, OpenFOAM ASCII fields, the fit.
cat >"$tools" <<'PYEOF'
import json, math, re, shlex, sys

def vec(a): return [float(x) for x in a]
def sub(a, b): return [x - y for x, y in zip(a, b)]
def dot(a, b): return sum(x * y for x, y in zip(a, b))
def norm(a): return math.sqrt(dot(a, a))
def cross(a, b): return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
def unit(a): return [x / norm(a) for x in a]
def emit(values):
    for k, v in values.items():
        print('%s=%s' % (k, shlex.quote(('%.6g' % v) if isinstance(v, float) else str(v))))

def read_list(text, start, comps):
    """The nonuniform list whose count starts at text[start:]; a flat list of floats."""
    m = re.compile(r'\s*(\d+)\s*\(').match(text, start)
    if not m:
        raise SystemExit('poiseuille: cannot parse a list at offset %d' % start)
    n = int(m.group(1))
    end = text.index('\n)', m.end()) if comps > 1 else text.index(')', m.end())
    values = [float(x) for x in text[m.end():end].replace('(', ' ').replace(')', ' ').split()]
    if len(values) != n * comps:
        raise SystemExit('poiseuille: list of %d items has %d numbers' % (n, len(values)))
    return [values[i * comps:(i + 1) * comps] for i in range(n)] if comps > 1 else values

def internal(path, comps):
    text = open(path).read()
    kind = 'vector' if comps == 3 else 'scalar'
    m = re.search(r'internalField\s+nonuniform\s+List<%s>' % kind, text)
    if not m:
        raise SystemExit('poiseuille: %s has no nonuniform internalField' % path)
    return read_list(text, m.end(), comps)

def patch_values(path, patch, comps):
    text = open(path).read()
    m = re.compile(r'\n\s*' + re.escape(patch) + r'\s*\{').search(text, text.index('boundaryField'))
    if not m:
        raise SystemExit('poiseuille: %s has no patch %s' % (path, patch))
    v = re.compile(r'value\s+(nonuniform\s+List<\w+>|uniform)').search(text, m.end())
    if v.group(1) == 'uniform':
        return [vec(text[v.end():text.index(';', v.end())].replace('(', ' ').replace(')', ' ').split())]
    return read_list(text, v.end(), comps)

class PolyMesh:
    """constant/polyMesh in ASCII: the points and, on demand, the boundary faces' geometry."""
    def __init__(self, case):
        d = case + '/constant/polyMesh/'
        self.patches = {m.group(1): (int(m.group(3)), int(m.group(2))) for m in re.finditer(
            r'(\w+)\s*\{[^}]*?nFaces\s+(\d+);[^}]*?startFace\s+(\d+);', open(d + 'boundary').read())}
        text = open(d + 'points').read()
        self.points = read_list(text, re.search(r'\n(?=\d+\s*\n\()', text).end(), 3)
        lines = open(d + 'faces').read().split('\n')
        first = next(i for i, l in enumerate(lines) if l.strip() == '(') + 1
        self.face_lines, self.first = lines, first

    def faces(self, patch):
        """The points of every face of the patch, in the patch's order."""
        start, n = self.patches[patch]
        for line in self.face_lines[self.first + start:self.first + start + n]:
            ids = [int(x) for x in line[line.index('(') + 1:line.index(')')].split()]
            yield [self.points[i] for i in ids]

def area_and_centroid(pts):
    # A fan about the vertices' mean, as OpenFOAM does: exact for a planar polygon.
    mean = [sum(c) / len(pts) for c in zip(*pts)]
    area, moment = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
    for i in range(len(pts)):
        a, b = pts[i], pts[(i + 1) % len(pts)]
        t = [0.5 * x for x in cross(sub(a, mean), sub(b, mean))]
        area = [x + y for x, y in zip(area, t)]
        c = [(x + y + z) / 3.0 for x, y, z in zip(a, b, mean)]
        w = norm(t)
        moment = [m + w * x for m, x in zip(moment, c)]
    total = sum(norm([0.5 * x for x in cross(sub(pts[i], mean), sub(pts[(i + 1) % len(pts)], mean))])
                for i in range(len(pts)))
    return area, [m / total for m in moment]

def ends(report_path):
    """Shell assignments: the end tubemesh named the inlet, and the outlet."""
    report = json.load(open(report_path))
    hex_ends = report['hex']['ends']
    if len(hex_ends) != 2:
        raise SystemExit('poiseuille: expected 2 vessel ends, the mesh has %d' % len(hex_ends))
    inlet, outlet = sorted(hex_ends, key=lambda end: end['name'] != 'inlet')
    emit({'inlet': inlet['name'], 'outlet': outlet['name'],
          'inlet_centre': ' '.join(repr(float(x)) for x in inlet['centre']),
          'inlet_normal': ' '.join(repr(float(x)) for x in inlet['normal']),
          'end_distance': norm(sub(vec(outlet['centre']), vec(inlet['centre']))),
          'inlet_area_radius': math.sqrt(inlet['area'] / math.pi),
          'hexes': report['hex']['count'],
          'input_radii': ' '.join('%.6g' % e['radius'] for e in report['input']['ends']),
          'hex_volume_error_percent': 100.0 * report['hex'].get('volume_relative_error', 0.0)})

def inlet(case, u_in, u_out, patch, centre, normal, radius, umean):
    """0/U with u = k 2 Umean (1 - r^2/R^2) along the inward normal at the inlet's face centres
    (0 beyond R), k making the faces' flux exactly Umean pi R^2: the face-centre values of the
    parabola over the mesh's inlet disk carry a flux 1 to 2 % off, which would go straight into
    the pressure gradient."""
    centre, n = vec(centre.split()), [-x for x in unit(vec(normal.split()))]   # inward
    radius, umean = float(radius), float(umean)
    mesh = PolyMesh(case)
    speeds, flux, area = [], 0.0, 0.0
    for f, pts in zip(patch_values(case + '/0/C', patch, 3), mesh.faces(patch)):
        d = sub(f, centre)
        radial = sub(d, [dot(d, n) * x for x in n])
        u = max(0.0, 2.0 * umean * (1.0 - dot(radial, radial) / radius ** 2))
        s, _ = area_and_centroid(pts)
        speeds.append(u)
        flux += -u * dot(n, s)          # boundary faces point out of the domain
        area += norm(s)
    if flux <= 0.0:
        raise SystemExit('poiseuille: the inlet profile carries no flux inward')
    k = umean * math.pi * radius ** 2 / flux
    values = ['(%.12g %.12g %.12g)' % tuple(k * u * x for x in n) for u in speeds]
    field = 'nonuniform List<vector>\n%d\n(\n%s\n)' % (len(values), '\n'.join(values))
    open(u_out, 'w').write(open(u_in).read().replace('INLET_PROFILE', field))
    emit({'inlet_faces': len(values), 'inlet_scale': k, 'inlet_mesh_area': area})

def fit(case, time, centre, normal, length, radius, nu, umean, q_measured, r_disk):
    """Least-squares dp/ds over the cells whose axial coordinate lies in the middle half."""
    centre, a = vec(centre.split()), [-x for x in unit(vec(normal.split()))]   # flow direction
    length, radius, nu, umean = float(length), float(radius), float(nu), float(umean)
    cells, p = internal(case + '/0/C', 3), internal('%s/%s/p' % (case, time), 1)
    if any(math.isnan(x) or math.isinf(x) for x in p):
        raise SystemExit('poiseuille: FAIL: the pressure has NaN or Inf (diverged)')
    lo, hi = 0.25 * length, 0.75 * length
    s = [dot(sub(c, centre), a) for c in cells]
    pick = [i for i, x in enumerate(s) if lo <= x <= hi]
    if len(pick) < 2:
        raise SystemExit('poiseuille: FAIL: no cells in the middle half')
    sm = sum(s[i] for i in pick) / len(pick)
    pm = sum(p[i] for i in pick) / len(pick)
    slope = sum((s[i] - sm) * (p[i] - pm) for i in pick) / sum((s[i] - sm) ** 2 for i in pick)
    q = umean * math.pi * radius ** 2
    analytic = -8.0 * nu * q / (math.pi * radius ** 4)
    # Diagnostic: the mesh's own mean radius over the middle half, from the volume the wall
    # encloses there (divergence theorem with F = the offset from the axis, div F = 2, F.n = 0 on
    # the cut planes; a face straddling a plane counts by its axial overlap), and the solver's
    # inlet flux: with them Hagen-Poiseuille isolates the discretisation's share of the error.
    volume = 0.0
    for pts in PolyMesh(case).faces('walls'):
        ss = [dot(sub(x, centre), a) for x in pts]
        overlap = min(hi, max(ss)) - max(lo, min(ss))
        if overlap <= 0.0:
            continue
        frac = overlap / (max(ss) - min(ss)) if max(ss) > min(ss) else 1.0
        area, c = area_and_centroid(pts)
        d = sub(c, centre)
        volume += 0.5 * frac * dot(sub(d, [dot(d, a) * x for x in a]), area)
    r_mid = math.sqrt(volume / (hi - lo) / math.pi)
    q_m = float(q_measured) if q_measured else q
    analytic_mesh = -8.0 * nu * q_m / (math.pi * r_mid ** 4)
    # The earlier figures took the inlet disk's radius (from its area); the ends are a little
    # narrower than the tube, so that mixes the ends' shape into the error.
    analytic_disk = -8.0 * nu * q_m / (math.pi * float(r_disk) ** 4)
    emit({'cells': len(p), 'fit_cells': len(pick), 'measured': slope, 'analytic': analytic,
          'error': 100.0 * (slope / analytic - 1.0), 'q_analytic': q, 'r_mid': r_mid,
          'analytic_mesh': analytic_mesh, 'error_mesh': 100.0 * (slope / analytic_mesh - 1.0),
          'error_disk': 100.0 * (slope / analytic_disk - 1.0)})

if __name__ == '__main__':
    globals()[sys.argv[1]](*sys.argv[2:])
PYEOF

# ---------------------------------------------------------------------------------------------
# 1. The example and its hex mesh. Exit 4 (a coming version: meshed with defects) still gives a
# mesh, which is solved on so the figures are there to see, but the check fails at the end.
# The example's triangles at 4 x their default density: their chords make the default surface 0.6 %
# narrower than radius 1 (an error of 2.5 % in dp/dz before any meshing), this one 0.04 %.
"$tubemesh" example cylinder --density 4 -o "$work/cylinder.stl" >"$work/example.log" 2>&1 ||
  fail "tubemesh example cylinder failed (see $work/example.log)"
t0=$(now)
set +e
"$tubemesh" mesh "$work/cylinder.stl" -o "$work/mesh" -q --formats msh,foam "${extra[@]}" >"$work/mesh.log" 2>&1
mesh_rc=$?
set -e
mesh_s=$(elapsed "$t0")
defects=0
case $mesh_rc in
  0) ;;
  4) defects=1; echo "poiseuille: tubemesh meshed with defects (exit 4); solving anyway, the check fails" ;;
  *) cat "$work/mesh.log" >&2; fail "tubemesh mesh exited $mesh_rc" ;;
esac
[[ -s $work/mesh/openfoam/constant/polyMesh/faces && -s $work/mesh/report.json ]] ||
  fail "no openfoam/constant/polyMesh or report.json in $work/mesh"
ends_sh=$(python3 "$tools" ends "$work/mesh/report.json") || fail "cannot read the ends from report.json"
eval "$ends_sh"
echo "poiseuille: $hexes hexes in ${mesh_s} s (${extra[*]:-default options}); inlet $inlet, outlet $outlet;" \
  "input end radii $input_radii, hex volume error ${hex_volume_error_percent} %"

# ---------------------------------------------------------------------------------------------
# 2. The OpenFOAM case around tubemesh's polyMesh.
mkdir -p "$case/system" "$case/constant" "$case/0"
header() { # class object
  printf 'FoamFile\n{\n    version 2.0;\n    format ascii;\n    class %s;\n    object %s;\n}\n' "$1" "$2"
}
{
  header dictionary controlDict
  cat <<EOF
application simpleFoam;
startFrom startTime;
startTime 0;
stopAt endTime;
endTime $max_iterations;
deltaT 1;
// Only the last (converged) time is needed.
writeControl timeStep;
writeInterval $max_iterations;
purgeWrite 0;
writeFormat ascii;
writePrecision 12;
writeCompression off;
timeFormat general;
timePrecision 8;
runTimeModifiable false;
functions
{
    // The solver's flux through the inlet and the outlet, to compare with the analytic Q.
    inletFlux
    {
        type surfaceFieldValue; libs ("libfieldFunctionObjects.so");
        regionType patch; name $inlet; operation sum; fields (phi);
        writeFields false; log false; writeControl timeStep; writeInterval 1;
    }
    outletFlux
    {
        type surfaceFieldValue; libs ("libfieldFunctionObjects.so");
        regionType patch; name $outlet; operation sum; fields (phi);
        writeFields false; log false; writeControl timeStep; writeInterval 1;
    }
}
EOF
} >"$case/system/controlDict"

t0=$(now)
# tubemesh's own case: its polyMesh, with the walls of type wall (the flow set-up is this test's).
cp -r "$work/mesh/openfoam/constant/polyMesh" "$case/constant/polyMesh"
boundary="$case/constant/polyMesh/boundary"
for patch in walls "$inlet" "$outlet"; do
  foamDictionary -case "$case" -entry "entry0/$patch" -value "$boundary" >/dev/null 2>&1 ||
    fail "the case has no patch $patch (see $boundary)"
done
[[ $(foamDictionary -case "$case" -entry entry0/walls/type -value "$boundary") == wall ]] ||
  fail "the walls patch is not of type wall (see $boundary)"
convert_s=$(elapsed "$t0")

# ---------------------------------------------------------------------------------------------
# 3. The flow set-up (checkMesh needs fvSchemes and fvSolution too): laminar, Newtonian, nu from Re 20.
{
  header dictionary transportProperties
  echo "transportModel Newtonian;"
  echo "nu $nu;"
} >"$case/constant/transportProperties"
{
  header dictionary turbulenceProperties
  echo "simulationType laminar;"
} >"$case/constant/turbulenceProperties"
{
  header dictionary fvSchemes
  cat <<'EOF'
ddtSchemes { default steadyState; }
gradSchemes { default Gauss linear; }
divSchemes
{
    default none;
    // Second order; at Re 20 the cell Peclet number is far below 2, so no upwinding is needed.
    div(phi,U) bounded Gauss linear;
    div((nuEff*dev2(T(grad(U))))) Gauss linear;
}
laplacianSchemes { default Gauss linear corrected; }
interpolationSchemes { default linear; }
snGradSchemes { default corrected; }
EOF
} >"$case/system/fvSchemes"
{
  header dictionary fvSolution
  cat <<'EOF'
solvers
{
    p { solver GAMG; smoother GaussSeidel; tolerance 1e-10; relTol 0.01; }
    U { solver smoothSolver; smoother symGaussSeidel; tolerance 1e-12; relTol 0.05; }
}
SIMPLE
{
    // SIMPLEC: no pressure under-relaxation, so a viscous-dominated flow converges in hundreds
    // of iterations rather than thousands.
    consistent yes;
    nNonOrthogonalCorrectors 1;
    residualControl { p 1e-6; U 1e-6; }
}
relaxationFactors { equations { U 0.9; } }
EOF
} >"$case/system/fvSolution"
{
  header volScalarField p
  cat <<EOF
dimensions [0 2 -2 0 0 0 0];
internalField uniform 0;
boundaryField
{
    walls { type zeroGradient; }
    $inlet { type zeroGradient; }
    $outlet { type fixedValue; value uniform 0; }
}
EOF
} >"$case/0/p"
{
  header volVectorField U
  cat <<EOF
dimensions [0 1 -1 0 0 0 0];
internalField uniform (0 0 0);
boundaryField
{
    walls { type noSlip; }
    $inlet { type fixedValue; value INLET_PROFILE; }
    $outlet { type zeroGradient; }
}
EOF
} >"$case/U.template"

# ---------------------------------------------------------------------------------------------
# 4. checkMesh: its verdict and the worst figures, reported, not enforced (the solver decides).
checkMesh -case "$case" -allGeometry -allTopology -noZero >"$case/log.checkMesh" 2>&1 || true
verdict=$(grep -E '^ *(Mesh OK\.|Failed [0-9]+ mesh checks\.)' "$case/log.checkMesh" | tail -1 | sed 's/^ *//' || true)
non_orth=$(sed -n 's/.*Mesh non-orthogonality Max: *\([^ ]*\).*/\1/p' "$case/log.checkMesh" | head -1)
aspect=$(sed -n 's/.*Max aspect ratio = *\([^ ]*\).*/\1/p' "$case/log.checkMesh" | head -1)
skew=$(sed -n 's/.*Max skewness = *\([^ ]*\).*/\1/p' "$case/log.checkMesh" | head -1)
echo "poiseuille: checkMesh: ${verdict:-no verdict (see $case/log.checkMesh)}" \
  "max non-orthogonality ${non_orth:-?}, max aspect ratio ${aspect:-?}, max skewness ${skew:-?}"
grep -E '^ *\*\*\*' "$case/log.checkMesh" | sed 's/^ */poiseuille: checkMesh:   /' || true

# The inlet profile at the inlet's face centres (writeCellCentres puts them in C's patch values).
postProcess -case "$case" -time 0 -func writeCellCentres >"$case/log.writeCellCentres" 2>&1 ||
  fail "postProcess writeCellCentres failed (see $case/log.writeCellCentres)"
inlet_sh=$(python3 "$tools" inlet "$case" "$case/U.template" "$case/0/U" "$inlet" \
  "$inlet_centre" "$inlet_normal" "$radius" "$umean") || fail "cannot write the inlet profile"
eval "$inlet_sh"
rm "$case/U.template"

# ---------------------------------------------------------------------------------------------
# 5. The run: converged when the SIMPLE residual control is met, a failure if the cap comes first.
t0=$(now)
simpleFoam -case "$case" >"$case/log.simpleFoam" 2>&1 || {
  tail -20 "$case/log.simpleFoam" >&2
  fail "simpleFoam failed (diverged?), see $case/log.simpleFoam"
}
solve_s=$(elapsed "$t0")
converged=$(sed -n 's/.*SIMPLE solution converged in \([0-9]*\) iterations.*/\1/p' "$case/log.simpleFoam" | tail -1)
iterations=${converged:-$(grep -c '^Time = ' "$case/log.simpleFoam" || true)}
last=$(foamListTimes -case "$case" -latestTime 2>/dev/null | tail -1 || true)
[[ -n $last && $last != 0 && -f $case/$last/p ]] || fail "simpleFoam wrote no result"

# Flux: the last line of each surfaceFieldValue file (time, sum(phi)); the inlet's is negative.
flux() { find "$case/postProcessing/$1" -name surfaceFieldValue.dat -exec tail -q -n1 {} + | awk "{printf \"%.6g\", $2 \$2}"; }
q_in=$(flux inletFlux -)
q_out=$(flux outletFlux "")

fit_sh=$(python3 "$tools" fit "$case" "$last" "$inlet_centre" "$inlet_normal" "$end_distance" \
  "$radius" "$nu" "$umean" "$q_in" "$inlet_area_radius") || fail "the pressure fit failed"
eval "$fit_sh"
echo "poiseuille: cells $cells, iterations $iterations, dp/dz measured $measured, analytic $analytic, error $error %"
echo "poiseuille: inlet flux $q_in (analytic $q_analytic; the parabola at the $inlet_faces face centres" \
  "scaled by $inlet_scale to carry it), outlet $q_out; inlet area $inlet_mesh_area; $fit_cells cells fitted"
echo "poiseuille: mesh radius over the middle half $r_mid: Hagen-Poiseuille with it and the measured flux" \
  "$analytic_mesh, error $error_mesh % (the discretisation's share); with the inlet disk's radius" \
  "$inlet_area_radius instead, error $error_disk %"
echo "poiseuille: seconds: mesh $mesh_s, convert $convert_s, solve $solve_s, total $(elapsed "$t_start")"

[[ -n $converged ]] || fail "simpleFoam did not converge to 1e-6 in $max_iterations iterations"
[[ $defects == 0 ]] || fail "tubemesh reported defects (exit 4)"
if [[ -n ${POISEUILLE_MAX_ERROR:-} ]]; then
  python3 -c "import sys; sys.exit(0 if abs($error) <= $POISEUILLE_MAX_ERROR else 1)" ||
    fail "|error| $error % exceeds POISEUILLE_MAX_ERROR $POISEUILLE_MAX_ERROR %"
  echo "poiseuille: PASS (|error| <= $POISEUILLE_MAX_ERROR %)"
fi
