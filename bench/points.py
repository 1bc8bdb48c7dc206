"""Planar segmentation of point clouds side by side: vsamesh.partition_points (L2 and L2,1)
vs Open3D's RANSAC `segment_plane` iterated and a region-growing baseline, at equal numbers
of planes.

Clouds: area-uniform samples of shared meshes (clean, with Gaussian noise, and with uneven
density: 8x denser where x is below the median), and a real range scan shipped in the
pymeshlab wheel (tests/sample_meshes/rangemaps/face000.ply: its vertices).

For every method the output is K planes and a plane per point: RANSAC's and region growing's
inliers keep the plane that took them, every other point goes to its nearest plane (so that
every method explains every point with K planes). Measured, per cloud and method:
  * within: fraction of points within eps (0.5 % of the bounding-box diagonal) of their plane
  * l2: total squared distance of the points to their planes, in units of diagonal^2
        (per point: mean; reported x 1e6)
  * time: wall-clock seconds of the segmentation (normals included where the method needs
    them; loading and sampling excluded)

Usage: /work/venv-cloud/bin/python bench/points.py [--meshes DIR] [--out bench/points.json]
Needs numpy, scipy, trimesh, open3d, pymeshlab and vsamesh (maturin develop).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections import deque
from pathlib import Path

import numpy as np
import open3d as o3d
import trimesh
import vsamesh
from scipy.spatial import cKDTree

K = 20
N = 40_000
EPS = 0.005  # of the diagonal


def sample(mesh: trimesh.Trimesh, n: int, seed: int) -> np.ndarray:
    pts, _ = trimesh.sample.sample_surface(mesh, n, seed=seed)
    return np.asarray(pts, dtype=np.float64)


def clouds(meshes_dir: Path) -> dict[str, np.ndarray]:
    out = {}
    rng = np.random.default_rng(0)
    for name in ["fandisk.obj", "anchor.off", "rotor.off", "blade.off"]:
        m = trimesh.load(meshes_dir / name, force="mesh")
        diag = float(np.linalg.norm(m.bounds[1] - m.bounds[0]))
        stem = Path(name).stem
        p = sample(m, N, 1)
        out[f"{stem}"] = p
        out[f"{stem}+noise"] = p + rng.normal(0, 0.002 * diag, p.shape)
        # uneven: 8x denser below the median x
        q = sample(m, 8 * N, 2)
        low = q[:, 0] < np.median(q[:, 0])
        keep = low | (rng.random(len(q)) < 1 / 8)
        q = q[keep]
        out[f"{stem}+uneven"] = q[rng.permutation(len(q))[: min(len(q), 2 * N)]]
    import pymeshlab

    scan = Path(pymeshlab.__file__).parent / "tests/sample_meshes/rangemaps/face000.ply"
    if scan.exists():
        m = trimesh.load(scan, force="mesh", process=False)
        used = np.unique(np.asarray(m.faces).ravel())
        out["scan:face000"] = np.asarray(m.vertices, dtype=np.float64)[used]
    return out


def assign_nearest(pts: np.ndarray, planes: list, labels: np.ndarray) -> np.ndarray:
    """Points with label -1 go to their nearest plane."""
    if not planes:
        return labels
    n = np.array([p[0] for p in planes])
    c = np.array([p[1] for p in planes])
    free = labels < 0
    if free.any():
        d = np.abs(np.einsum("pkd,kd->pk", pts[free, None, :] - c[None], n))
        labels = labels.copy()
        labels[free] = np.argmin(d, axis=1)
    return labels


def measure(pts: np.ndarray, planes: list, labels: np.ndarray, diag: float) -> dict:
    n = np.array([p[0] for p in planes])[labels]
    c = np.array([p[1] for p in planes])[labels]
    d = np.abs(np.einsum("pd,pd->p", pts - c, n)) / diag
    return {
        "within": float(np.mean(d <= EPS)),
        "l2_mean_e6": float(np.mean(d * d) * 1e6),
        "planes": len(planes),
    }


def fit_plane(p: np.ndarray) -> tuple:
    c = p.mean(axis=0)
    _, _, vt = np.linalg.svd(p - c, full_matrices=False)
    return (vt[-1], c)


def run_vsamesh(pts: np.ndarray, metric: str) -> tuple:
    t = time.perf_counter()
    r = vsamesh.partition_points(pts, k=K, metric=metric, neighbors=10)
    dt = time.perf_counter() - t
    planes = [(r.proxy_normals[i], r.centers[i]) for i in range(r.k)]
    return planes, r.labels.astype(np.int64), dt


def run_ransac(pts: np.ndarray, diag: float) -> tuple:
    t = time.perf_counter()
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    rest = np.arange(len(pts))
    labels = np.full(len(pts), -1, dtype=np.int64)
    planes = []
    o3d.utility.random.seed(0)
    for i in range(K):
        if len(rest) < 3:
            break
        sub = pc.select_by_index(rest)
        (a, b, c, d), inl = sub.segment_plane(
            distance_threshold=EPS * diag, ransac_n=3, num_iterations=1000
        )
        nrm = np.array([a, b, c])
        s = np.linalg.norm(nrm)
        nrm = nrm / s
        point = -d / s * nrm
        idx = rest[np.asarray(inl, dtype=np.int64)]
        labels[idx] = i
        planes.append((nrm, point))
        rest = np.setdiff1d(rest, idx, assume_unique=True)
    labels = assign_nearest(pts, planes, labels)
    return planes, labels, time.perf_counter() - t


def run_region_growing(pts: np.ndarray, diag: float) -> tuple:
    """Region growing on the 10-NN graph: seeds in order of increasing curvature, a neighbour
    joins when its normal is within 10 degrees of the region's seed normal and it lies within
    eps of the seed's plane; the K largest regions are kept (least-squares planes)."""
    t = time.perf_counter()
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    pc.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(10))
    normals = np.asarray(pc.normals)
    tree = cKDTree(pts)
    _, nb = tree.query(pts, k=11)
    nb = nb[:, 1:]
    # curvature: how far the neighbourhood is from the point's tangent plane
    curv = np.mean(np.abs(np.einsum("pkd,pd->pk", pts[nb] - pts[:, None], normals)), axis=1)
    region = np.full(len(pts), -1, dtype=np.int64)
    cos_t = np.cos(np.radians(10))
    regions = []
    for s in np.argsort(curv, kind="stable"):
        if region[s] >= 0:
            continue
        rid = len(regions)
        region[s] = rid
        members = [s]
        n0, c0 = normals[s], pts[s]
        q = deque([s])
        while q:
            v = q.popleft()
            for w in nb[v]:
                if region[w] < 0 and abs(normals[w] @ n0) >= cos_t and abs((pts[w] - c0) @ n0) <= EPS * diag:
                    region[w] = rid
                    members.append(w)
                    q.append(w)
        regions.append(members)
    order = sorted(range(len(regions)), key=lambda r: -len(regions[r]))[:K]
    labels = np.full(len(pts), -1, dtype=np.int64)
    planes = []
    for i, r in enumerate(order):
        m = np.array(regions[r])
        planes.append(fit_plane(pts[m]) if len(m) >= 3 else (normals[m[0]], pts[m[0]]))
        labels[m] = i
    labels = assign_nearest(pts, planes, labels)
    return planes, labels, time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--meshes", default="/work/shared/meshes")
    ap.add_argument("--out", default=str(Path(__file__).with_name("points.json")))
    a = ap.parse_args()
    rows = []
    for name, pts in clouds(Path(a.meshes)).items():
        diag = float(np.linalg.norm(pts.max(0) - pts.min(0)))
        for method, fn in [
            ("vsamesh-l21", lambda p: run_vsamesh(p, "l21")),
            ("vsamesh-l2", lambda p: run_vsamesh(p, "l2")),
            ("o3d-ransac", lambda p: run_ransac(p, diag)),
            ("region-growing", lambda p: run_region_growing(p, diag)),
        ]:
            planes, labels, dt = fn(pts)
            row = {"cloud": name, "points": len(pts), "method": method, "time_s": dt}
            row.update(measure(pts, planes, labels, diag))
            rows.append(row)
            print(json.dumps(row), flush=True)
    Path(a.out).write_text("\n".join(json.dumps(r) for r in rows) + "\n")


if __name__ == "__main__":
    os.environ.setdefault("OMP_NUM_THREADS", "2")
    main()
