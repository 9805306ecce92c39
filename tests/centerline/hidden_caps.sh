#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# A vessel whose flat cap noise hid from repair stays a branch: sv_demo_aorta_iliac with Gaussian
# noise of a fifth of its mean edge on every point (numpy's generator, seeds 0 to 3) loses one or
# both iliac caps to repair, and each such iliac must then end blind in the centerline, not be
# pruned into the junction as a bulge of it (seeds 0 and 3 once gave one branch, from the inlet to
# the other iliac, and the pipeline went on to mesh that).  The noise is made here, with numpy,
# since the damaged copies of a real model are not kept in the repository.
#
# Usage: hidden_caps.sh TUBEMESH_BINARY WORKDIR
# Exit: 0 pass; 1 failure; 2 bad usage; 77 skipped (no ../shared/data/real).
set -euo pipefail
# shellcheck source=../script_support.sh
source "$(dirname "${BASH_SOURCE[0]}")/../script_support.sh"
begin_test_script hidden_caps "TUBEMESH_BINARY WORKDIR" 2 2 "$@"
model="$(dirname "${BASH_SOURCE[0]}")/../../../shared/data/real/sv_demo_aorta_iliac.vtp"
if [[ ! -f $model ]]; then
  echo "$script: SKIP: $model is absent" >&2
  exit 77
fi
python=${TUBEMESH_PYTHON:-/usr/bin/python3}
"$python" -c "import numpy, vtk" 2>/dev/null || fail "numpy or VTK's Python module is not installed for $python"
"$python" - "$model" "$work" <<'PYEOF' || fail "could not write the noisy copies"
import sys
import numpy as np
import vtk
from vtk.util.numpy_support import numpy_to_vtk, vtk_to_numpy

reader = vtk.vtkXMLPolyDataReader()
reader.SetFileName(sys.argv[1])
reader.Update()
surface = reader.GetOutput()
points = vtk_to_numpy(surface.GetPoints().GetData()).astype(float)
triangles = vtk_to_numpy(surface.GetPolys().GetData()).reshape(-1, 4)[:, 1:]
edge = np.linalg.norm(points[triangles[:, [1, 2, 0]]] - points[triangles], axis=2).mean()
for seed in range(4):
    noisy = vtk.vtkPolyData()
    noisy.DeepCopy(surface)
    moved = vtk.vtkPoints()
    moved.SetData(numpy_to_vtk(points + np.random.default_rng(seed).normal(scale=0.2 * edge, size=points.shape)))
    noisy.SetPoints(moved)
    writer = vtk.vtkXMLPolyDataWriter()
    writer.SetFileName("%s/noisy-%d.vtp" % (sys.argv[2], seed))
    writer.SetInputData(noisy)
    writer.Write()
PYEOF
hidden=0
for seed in 0 1 2 3; do
  out="$work/out-$seed"
  rm -rf "$out"
  code=0
  "$tubemesh" mesh "$work/noisy-$seed.vtp" -o "$out" -q --stop-after centerline 2>"$out.err" || code=$?
  if [[ $code -ne 0 ]]; then
    # Refused (no cap found at all): right, as long as it is a refusal.
    [[ $code -eq 2 || $code -eq 3 ]] || fail "seed $seed: exit $code: $(cat "$out.err")"
    echo "$script: seed $seed: refused (exit $code): $(cat "$out.err")"
    continue
  fi
  line=$("$python" -c 'import json, sys
r = json.load(open(sys.argv[1]))
c = r["centerline"]
print(len(r["input"]["ends"]), c["branches"], c["junctions"], c["blind_ends"])' "$out/report.json") ||
    fail "seed $seed: report.json unreadable"
  read -r caps branches junctions blind <<<"$line"
  echo "$script: seed $seed: $caps cap(s) found, $branches branches, $junctions junction(s), $blind blind end(s)"
  [[ $caps -lt 3 ]] || continue
  hidden=$((hidden + 1))
  [[ $branches -eq 3 && $junctions -eq 1 && $blind -eq $((3 - caps)) ]] ||
    fail "seed $seed: $caps of 3 caps found, and the centerline has $branches branches, $junctions junction(s), $blind blind end(s), not 3, 1 and $((3 - caps))"
done
[[ $hidden -gt 0 ]] || fail "the noise hid no cap on any copy: this tests nothing"
echo "$script: PASS ($hidden of 4 copies with hidden caps, each iliac kept)"
