"""The one place that talks to Open3D.

Everything else in the package works on ``(N, 3)`` float64 numpy arrays in metres; this
module converts at the boundary. Open3D is imported lazily because importing it takes a
noticeable fraction of a second and ``wba --help`` should not pay for it.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import os
import sys
import tempfile
from typing import Iterator

import numpy as np

from wba_rules._columns import minus, row_norms, take_rows
from wba_rules.errors import CloudError

__all__ = ["read_point_cloud", "estimate_normals", "RadiusIndex"]


@functools.cache
def _o3d():
    import open3d

    open3d.utility.set_verbosity_level(open3d.utility.VerbosityLevel.Error)
    return open3d


@contextlib.contextmanager
def _native_output(sink: list[str]) -> Iterator[None]:
    """Catch what C code writes to file descriptors 1 and 2 into ``sink``.

    RPly and Open3D's readers print their complaints ("RPly: Error reading ...") with C stdio,
    past sys.stderr, where they would break the one-line error the command line promises;
    the caller puts them in its error instead.
    """
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # no descriptors to redirect (a detached process): nothing can leak
        yield
        return
    for stream in (sys.stdout, sys.stderr):
        if stream is not None:
            stream.flush()
    with tempfile.TemporaryFile() as capture:
        try:
            os.dup2(capture.fileno(), 1)
            os.dup2(capture.fileno(), 2)
            yield
        finally:
            _flush_c_stdio()
            for fd, copy in zip((1, 2), saved):
                os.dup2(copy, fd)
                os.close(copy)
            capture.seek(0)
            sink.append(capture.read().decode("utf-8", errors="replace"))


def _flush_c_stdio() -> None:
    # C stdout is block-buffered when redirected; unflushed text would surface after restoring.
    with contextlib.suppress(OSError, AttributeError, TypeError):
        ctypes.CDLL(None).fflush(None)


def read_point_cloud(path: str, file_format: str, expected_points: int) -> tuple[np.ndarray, np.ndarray | None]:
    """Decode a PCD or PLY file, keeping invalid (NaN) points in file order.

    Raises CloudError, with the reader's own complaint if it made one, when the file does not
    decode to ``expected_points`` points.

    Returns
    -------
    points : (N, 3) float64 array, in the file's units
    colors : (N, 3) float64 array in [0, 1], or None when the file has no colour
    """
    native: list[str] = []
    with _native_output(native):
        pcd = _o3d().io.read_point_cloud(path, format=file_format, remove_nan_points=False,
                                         remove_infinite_points=False)
    points = np.asarray(pcd.points, dtype=np.float64).copy()
    complaint = next((line.strip() for line in "".join(native).splitlines() if line.strip()), "")
    complaint = "".join(c if c.isprintable() else "?" for c in complaint)  # it quotes bytes of the file
    # The readers are silent when they succeed (Open3D logs errors only, see _o3d); a complaint
    # means a failed or partial read even when the count matches the header.
    if len(points) != expected_points or complaint:
        detail = f" ({complaint})" if complaint else ""
        raise CloudError(f"corrupt: decoded {len(points)} points, the header declares {expected_points}{detail}",
                         source=path)
    colors = np.asarray(pcd.colors, dtype=np.float64).copy() if pcd.has_colors() else None
    return points, colors


def estimate_normals(points: np.ndarray, radius_m: float, max_nn: int, sensor_m: np.ndarray,
                     at: np.ndarray | None = None) -> np.ndarray:
    """Unit normals from local PCA, each oriented toward ``sensor_m``; ``(N, 3)`` float64.

    With ``at`` (indices), the normals of those points only, ``(len(at), 3)``, from neighbours
    among all the points.
    """
    if at is not None:
        # a neighbour, even in the wider search of a sparse point, lies in the shell of ranges the points span
        ranges = row_norms(minus(points, sensor_m))
        reach = _SPARSE_RADIUS_FACTOR * radius_m
        near = np.flatnonzero((ranges >= ranges[at].min() - reach) & (ranges <= ranges[at].max() + reach))
        position = np.empty(len(points), dtype=np.int64)
        position[near] = np.arange(len(near))
        return take_rows(estimate_normals(take_rows(points, near), radius_m, max_nn, sensor_m), position[at])
    o3d = _o3d()
    # The tensor API's hybrid search gives the same normals as the legacy PointCloud's
    # (to 1e-15 in |cos|, degenerate cases included) in less than half the time from about
    # 50 neighbours up: measured on a 640x480 room, 0.27 s against 0.66 s at max_nn = 100.
    pcd = o3d.t.geometry.PointCloud(o3d.core.Tensor(np.array(points, dtype=np.float64)))
    pcd.estimate_normals(max_nn=max_nn, radius=radius_m)
    raw = pcd.point.normals.numpy()
    # Open3D gives a point with fewer than 3 neighbours the normal (0, 0, 1). A real normal
    # can be (0, 0, 1) too, so those candidates are looked at again with a wider search.
    candidates = np.flatnonzero((raw[:, 0] == 0.0) & (raw[:, 1] == 0.0))
    pcd.orient_normals_towards_camera_location(o3d.core.Tensor(np.asarray(sensor_m, dtype=np.float64)))
    normals = pcd.point.normals.numpy().astype(np.float64, copy=True)
    if len(candidates):
        normals[candidates] = _sparse_normals(points, candidates, radius_m, sensor_m, normals[candidates])
    return normals


# (ball, index) keys below this fit in 32 bits.
_INT32_KEYS = 2**31


class RadiusIndex:
    """The points within a radius of each query, each query its own radius, from Open3D's KD-tree.

    SciPy's ``cKDTree.query_ball_point`` answers the same with one Python list per query: on a
    640x480 frame's 1,200 noise patches (0.5 million indices) building those lists took most of the
    search, which Open3D's ``multi_radius_search`` does in flat arrays. Each ball comes in increasing
    index order, as ``query_ball_point`` sorts its answers to several queries, so that a strided sample
    of a ball is the same either way.
    """

    def __init__(self, points: np.ndarray) -> None:
        o3d = _o3d()
        self._count = len(points)
        self._search = o3d.core.nns.NearestNeighborSearch(o3d.core.Tensor(np.array(points, dtype=np.float64)))
        self._search.multi_radius_index()

    def balls(self, queries: np.ndarray, radius_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The indices of the points within ``radius_m[k]`` of ``queries[k]`` (``(Q, 3)``), ball after ball,
        and each ball's length."""
        o3d = _o3d()
        if not len(queries):
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        found, _, splits = self._search.multi_radius_search(
            o3d.core.Tensor(np.array(queries, dtype=np.float64)),
            o3d.core.Tensor(np.array(radius_m, dtype=np.float64)))
        lengths = np.diff(splits.numpy().astype(np.int64))
        # one sort of (ball, index) keys: Open3D gives each ball nearest first; in 32 bits when they fit, which
        # halves the sort of a million of them
        count = max(self._count, 1)
        kind = np.int32 if len(lengths) * count < _INT32_KEYS else np.int64
        key = np.repeat(np.arange(len(lengths), dtype=kind) * kind(count), lengths)
        key += found.numpy().astype(kind, copy=False)
        key.sort()
        return (key % kind(count)).astype(np.int64), lengths


_SPARSE_RADIUS_FACTOR = 3.0
_SPARSE_NEIGHBOURS = 10


def _sparse_normals(points: np.ndarray, queries: np.ndarray, radius_m: float, sensor_m: np.ndarray,
                    current: np.ndarray) -> np.ndarray:
    """Normals of points with few neighbours, from up to 10 neighbours within 3x the radius.

    A point with at least 3 neighbours within ``radius_m`` keeps the normal it has; one with
    fewer than 3 even within the wider radius is isolated and gets NaN, so it matches no
    surface.
    """
    o3d = _o3d()
    search = o3d.core.nns.NearestNeighborSearch(o3d.core.Tensor(np.array(points, dtype=np.float64)))
    wide = _SPARSE_RADIUS_FACTOR * radius_m
    search.hybrid_index(wide)
    index, distance, counts = search.hybrid_search(o3d.core.Tensor(np.array(points[queries], dtype=np.float64)),
                                                   wide, _SPARSE_NEIGHBOURS)
    index, counts = index.numpy().astype(np.int64), counts.numpy().astype(np.int64)
    found = index >= 0
    close = found & (distance.numpy() <= radius_m**2)  # distances come squared
    redo = close.sum(axis=1) < 3
    neighbours = points[np.where(found, index, 0)]
    weight = found[..., None].astype(np.float64)
    mean = (neighbours * weight).sum(axis=1) / np.maximum(counts, 1)[:, None]
    centered = (neighbours - mean[:, None, :]) * weight
    fresh = np.linalg.eigh(np.einsum("kni,knj->kij", centered, centered))[1][:, :, 0]
    away = np.einsum("ij,ij->i", fresh, sensor_m - points[queries]) < 0
    fresh[away] *= -1.0
    result = current.copy()
    result[redo] = fresh[redo]
    result[redo & (counts < 3)] = np.nan
    return result
