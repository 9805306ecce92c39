#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Fuzzes the whole `tubemesh mesh` run for its exit-code contract.

Each run takes a real model, perturbs it at random (vertex jitter, dropped triangles, flipped
triangles, or two of them), writes it as a Float64 VTP and meshes it with a time limit.  A run
fails the contract when the tool
  - is killed by a signal or exits with a code outside 0, 2, 3, 4 (1 is an internal error);
  - runs past the time limit;
  - exits 0 while its hex.vtu has a hex whose scaled Jacobian (VTK's own vtkMeshQuality) is not
    positive, or while report.json does not say "ok";
  - exits 2 or 3 and leaves a result file in OUTDIR.
Failing inputs are kept in OUT/failures/.  Exit status: 0 when every run kept the contract, 1
when one did not, 77 (a skip, for CTest) when none of the models exists.

Usage: pipeline_fuzz.py --tubemesh BUILD/tubemesh --out DIR [--runs N] [--seed S]
                        [--time-limit SECONDS] [--budget SECONDS] MODEL...
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import time

import numpy as np
import vtk
from vtk.util.numpy_support import numpy_to_vtk, vtk_to_numpy

RESULT_FILES = ("hex.vtu", "hex.msh", "surface.vtp", "boundary.vtp", "report.json", "centerline.vtp")


def read_surface(path):
    reader = {".stl": vtk.vtkSTLReader, ".vtp": vtk.vtkXMLPolyDataReader, ".obj": vtk.vtkOBJReader}[
        os.path.splitext(path)[1].lower()]()
    reader.SetFileName(path)
    reader.Update()
    clean = vtk.vtkCleanPolyData()  # STL repeats each corner; merge them so that jitter keeps the surface closed
    clean.SetInputData(reader.GetOutput())
    clean.SetTolerance(0.0)
    tri = vtk.vtkTriangleFilter()
    tri.SetInputConnection(clean.GetOutputPort())
    tri.Update()
    poly = tri.GetOutput()
    points = vtk_to_numpy(poly.GetPoints().GetData()).astype(np.float64)
    cells = vtk_to_numpy(poly.GetPolys().GetConnectivityArray()).reshape(-1, 3).astype(np.int64)
    return points, cells


def write_surface(path, points, triangles):
    vtk_points = vtk.vtkPoints()
    vtk_points.SetDataTypeToDouble()
    vtk_points.SetData(numpy_to_vtk(points, deep=True))
    polys = vtk.vtkCellArray()
    offsets = numpy_to_vtk(np.arange(0, 3 * len(triangles) + 1, 3, dtype=np.int64), deep=True)
    polys.SetData(offsets, numpy_to_vtk(triangles.reshape(-1).astype(np.int64), deep=True))
    poly = vtk.vtkPolyData()
    poly.SetPoints(vtk_points)
    poly.SetPolys(polys)
    writer = vtk.vtkXMLPolyDataWriter()
    writer.SetFileName(path)
    writer.SetInputData(poly)
    writer.SetDataModeToBinary()
    if not writer.Write():
        raise RuntimeError("cannot write " + path)


def mean_edge(points, triangles):
    e = points[triangles[:, [1, 2, 0]]] - points[triangles]
    return float(np.linalg.norm(e, axis=2).mean())


def perturb(rng, points, triangles):
    """One or two random perturbations; returns (points, triangles, description)."""
    kinds = rng.choice(["jitter", "drop", "flip"], size=rng.integers(1, 3), replace=False)
    parts = []
    for kind in kinds:
        if kind == "jitter":
            fraction = float(rng.choice([0.01, 0.05, 0.2, 0.5]))
            moved = rng.random(len(points)) < float(rng.choice([0.01, 0.1, 1.0]))
            noise = rng.normal(scale=fraction * mean_edge(points, triangles), size=points.shape)
            points = points + noise * moved[:, None]
            parts.append("jitter %.2g edge on %d point(s)" % (fraction, int(moved.sum())))
        elif kind == "drop":
            count = int(rng.integers(1, 6))
            keep = np.ones(len(triangles), bool)
            keep[rng.choice(len(triangles), size=count, replace=False)] = False
            triangles = triangles[keep]
            parts.append("drop %d triangle(s)" % count)
        else:
            count = int(rng.choice([1, 3, 20]))
            flip = rng.choice(len(triangles), size=count, replace=False)
            triangles = triangles.copy()
            triangles[flip] = triangles[flip][:, ::-1]
            parts.append("flip %d triangle(s)" % count)
    return points, triangles, ", ".join(parts)


def min_hex_scaled_jacobian(path):
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(path)
    reader.Update()
    quality = vtk.vtkMeshQuality()
    quality.SetInputData(reader.GetOutput())
    quality.SetHexQualityMeasureToScaledJacobian()
    quality.Update()
    values = vtk_to_numpy(quality.GetOutput().GetCellData().GetArray("Quality"))
    return float(values.min()) if len(values) else float("nan")


def judge(rc, outdir):
    """The contract broken by a finished run, or "" when it was kept."""
    if rc < 0:
        return "killed by signal %d" % -rc
    if rc not in (0, 2, 3, 4):
        return "exit %d" % rc
    present = [f for f in RESULT_FILES if os.path.exists(os.path.join(outdir, f))]
    if rc in (2, 3) and present:
        return "exit %d left %s" % (rc, " ".join(present))
    if rc == 0:
        with open(os.path.join(outdir, "report.json")) as f:
            status = json.load(f).get("status")
        if status != "ok":
            return "exit 0 with report status %r" % status
        worst = min_hex_scaled_jacobian(os.path.join(outdir, "hex.vtu"))
        if not worst > 0.0:
            return "exit 0 with a hex of scaled Jacobian %.3g (vtkMeshQuality)" % worst
    return ""


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("models", nargs="+")
    parser.add_argument("--tubemesh", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--time-limit", type=float, default=300.0, help="seconds per run")
    parser.add_argument("--budget", type=float, default=0.0, help="stop starting runs after this many seconds")
    args = parser.parse_args()

    rng = np.random.default_rng(args.seed)
    present = [m for m in args.models if os.path.exists(m)]
    if not present:
        print("pipeline fuzz: none of the models exists (%s): skipped" % " ".join(args.models))
        return 77
    models = [(m, *read_surface(m)) for m in present]
    os.makedirs(os.path.join(args.out, "failures"), exist_ok=True)
    start = time.monotonic()
    failures = 0
    codes = {}
    print("run\tmodel\tperturbation\texit\tseconds\tverdict", flush=True)
    for run in range(args.runs):
        if args.budget > 0 and time.monotonic() - start > args.budget:
            break
        name, points, triangles = models[rng.integers(len(models))]
        p, t, what = perturb(rng, points, triangles)
        surface = os.path.join(args.out, "input-%d.vtp" % run)
        outdir = os.path.join(args.out, "run-%d" % run)
        write_surface(surface, p, t)
        clock = time.monotonic()
        try:
            rc = subprocess.run([args.tubemesh, "mesh", surface, "-o", outdir, "-q"], stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE, timeout=args.time_limit).returncode
            verdict = judge(rc, outdir)
        except subprocess.TimeoutExpired:
            rc, verdict = "timeout", "ran past %.0f s" % args.time_limit
        seconds = time.monotonic() - clock
        codes[rc] = codes.get(rc, 0) + 1
        print("%d\t%s\t%s\t%s\t%.1f\t%s" % (run, os.path.basename(name), what, rc, seconds, verdict or "kept"),
              flush=True)
        if verdict:
            failures += 1
            shutil.move(surface, os.path.join(args.out, "failures", "input-%d.vtp" % run))
        else:
            os.remove(surface)
        shutil.rmtree(outdir, ignore_errors=True)
    print("pipeline fuzz: %d run(s) in %.0f s, exit codes %s, %d broke the contract" %
          (sum(codes.values()), time.monotonic() - start, dict(sorted(codes.items(), key=str)), failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
