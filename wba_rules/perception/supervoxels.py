"""Supervoxels: Voxel Cloud Connectivity Segmentation (VCCS, Papon et al., CVPR 2013), vectorised.

The cloud is averaged on a grid of ``voxel_m`` cubes; two voxels are adjacent when their cubes
touch (26-neighbourhood). Each voxel's normal is fitted to its two rings of neighbours. Seeds are
the voxels nearest the centres of the occupied cells of a coarser ``seed_m`` grid, each moved to
the flattest voxel near it. Each supervoxel then grows one ring of voxels per round over the
adjacency, a voxel going to whichever neighbouring supervoxel is nearest by

    spatial_importance * |x - c| / seed_m + normal_importance * (1 - |n . m|) + color_importance * |rgb - q|

(c, m, q: the supervoxel's centroid, normal and colour, updated after every round), for
``int(1.8 * seed_m / voxel_m) - 1`` rounds, as PCL's ``SupervoxelClustering`` does. Two
supervoxels are adjacent when any of their voxels are.

Where this differs from PCL's implementation (``pcl/segmentation/impl/supervoxel_clustering.hpp``):

* All supervoxels grow at once from the ownership at the start of a round; PCL grows them one
  after the other, so a voxel taken earlier in a round can be taken again later in it. Both
  hand each voxel to its nearest candidate.
* A seed's voxel has distance 0, so it is never taken from its supervoxel, and the first round
  measures from the seed voxel. PCL starts from a zero centroid and an unset seed distance.
* Voxels without a normal (too few neighbours to fit a plane, or only NaN input normals) take
  no part: they get no supervoxel and are not in the adjacency. PCL keeps them with NaN normals.
* Each seed moves to the voxel of least curvature within three voxel edges, as Papon et al.
  describe (PCL keeps the voxel nearest the cell centre): a seed left on a crease grows a
  supervoxel of the crease whose normal leans from both sides by more than the concavity
  tolerance, a sliver segment along an inside corner. Seeds that move to the same voxel merge.
* The seed grid starts at the cloud's minimum corner; PCL's octree has its own origin.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.spatial import cKDTree

from wba_rules.perception.voxels import VoxelGrid, grid_keys, voxelize

__all__ = ["Supervoxels", "supervoxels", "voxel_adjacency", "voxel_normals", "expansion_rounds"]

# The upper triangle of a 3x3 covariance, in the order of the second moments below.
_UPPER = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
# Half of the 26 neighbour offsets: each touching pair is found once.
_FORWARD = np.array([o for o in itertools.product((-1, 0, 1), repeat=3) if o > (0, 0, 0)], dtype=np.int64)
# A voxel's plane needs a second direction: the middle eigenvalue of its neighbourhood must be at
# least this fraction of voxel_m squared, else the voxels lie on a line and the normal is arbitrary.
_LINE_EIGENVALUE = 1e-6
# PCL's seed filter: a seed needs more voxels within seed_m / 2 than this fraction of the voxels a
# flat disc of that radius holds. 1/20 of a disc keeps seeds on thin and sparse parts.
_SEED_DISC_FRACTION = 0.05
# A seed moves to the flattest voxel at most this many voxel edges away, among its 50 nearest: three
# edges clear the two rings a crease voxel's normal is fitted over; a disc of that radius holds ~28.
_SEED_SHIFT_VOXELS = 3.0
_SEED_SHIFT_CANDIDATES = 50
# PCL grows for int(1.8 * seed / voxel) - 1 rounds: far enough for neighbouring supervoxels to meet.
_GROWTH_REACH = 1.8


@dataclass(frozen=True, eq=False)
class Supervoxels:
    """Supervoxels of a cloud and their adjacency.

    Attributes
    ----------
    grid : VoxelGrid
        The ``voxel_m`` grid of the input points (``grid.point_voxel`` maps points to voxels).
    voxel_normals : (V, 3) float64 array
        Unit normal of each voxel, oriented as documented by :func:`supervoxels`; NaN where undefined.
    voxel_labels : (V,) int64 array
        The supervoxel of each voxel, -1 for voxels without a normal or that no supervoxel reached.
    centroids : (S, 3) float64 array
        Mean of each supervoxel's voxel centroids (each voxel counts once, as in PCL).
    normals : (S, 3) float64 array
        Normalised sum of each supervoxel's voxel normals.
    sizes : (S,) int64 array
        Voxels in each supervoxel.
    edges : (E, 2) int64 array
        Adjacent supervoxel pairs ``(i, j)`` with ``i < j``, sorted, each once.
    """

    grid: VoxelGrid
    voxel_normals: np.ndarray
    voxel_labels: np.ndarray
    centroids: np.ndarray
    normals: np.ndarray
    sizes: np.ndarray
    edges: np.ndarray

    @property
    def point_labels(self) -> np.ndarray:
        """The supervoxel of each input point, ``(N,)`` int64, -1 where its voxel has none."""
        return self.voxel_labels[self.grid.point_voxel]

    def __len__(self) -> int:
        return len(self.centroids)


def expansion_rounds(voxel_m: float, seed_m: float) -> int:
    """Growth rounds for a seed and voxel size: ``int(1.8 * seed_m / voxel_m) - 1``, as in PCL."""
    return max(0, int(_GROWTH_REACH * seed_m / voxel_m) - 1)


def _voxel_cells(points: np.ndarray, grid: VoxelGrid, voxel_m: float) -> np.ndarray:
    """Integer cell of each voxel, from one of its points with the formula voxelize used.

    A voxel's centroid could round onto its cell's far face; a member point cannot be elsewhere.
    """
    member = np.empty(len(grid.centers), dtype=np.int64)
    member[grid.point_voxel[::-1]] = np.arange(len(points) - 1, -1, -1)  # the last write (first point) wins
    return np.floor((points[member] - points.min(axis=0)) / voxel_m).astype(np.int64)


def voxel_adjacency(cells: np.ndarray) -> np.ndarray:
    """Voxels whose integer cells ``(V, 3)`` touch: ``(E, 2)`` int64 pairs ``(a, b)``, ``a != b``, each pair once."""
    if len(cells) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    shifted = cells - cells.min(axis=0) + 1  # a margin of one cell: neighbour keys never wrap
    dims = shifted.max(axis=0) + 2
    keys = grid_keys(shifted, dims)
    order = np.argsort(keys)
    sorted_keys = keys[order]
    pairs = []
    for offset in _FORWARD:
        other = keys + (offset[0] * dims[1] + offset[1]) * dims[2] + offset[2]
        position = np.minimum(np.searchsorted(sorted_keys, other), len(keys) - 1)
        found = sorted_keys[position] == other
        pairs.append(np.column_stack([np.flatnonzero(found), order[position[found]]]))
    return np.concatenate(pairs)


def _symmetric(pairs: np.ndarray, size: int) -> csr_matrix:
    both = np.concatenate([pairs, pairs[:, ::-1]])
    return coo_matrix((np.ones(len(both)), (both[:, 0], both[:, 1])), shape=(size, size)).tocsr()


def voxel_normals(centers: np.ndarray, pairs: np.ndarray, sensor: np.ndarray,
                  voxel_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals of voxels by PCA over each voxel's two rings of adjacent voxels, facing ``sensor``.

    The neighbourhood is PCL's: the voxel, its neighbours, and their neighbours, with repeats. PCL's
    adjacency octree lists each voxel among its own neighbours, so with A the adjacency matrix the
    weights are ``I + (I + A) + (I + A)^2 = 3 I + 3 A + A^2``: the nearer ring counts more, which
    smears normals less across creases.

    Returns the normals ``(V, 3)``, NaN where the neighbourhood is a line or a point, and the
    curvature ``(V,)``: smallest eigenvalue over their sum (PCL's surface variation), NaN where
    there is no normal.
    """
    local = centers - centers.mean(axis=0)  # small coordinates keep the moment covariance accurate
    x, y, z = local.T
    moments = np.column_stack([np.ones(len(local)), x, y, z, x * x, x * y, x * z, y * y, y * z, z * z])
    adjacency = _symmetric(pairs, len(centers))
    once = adjacency @ moments
    summed = 3.0 * (moments + once) + adjacency @ once
    count = summed[:, :1]
    mean = summed[:, 1:4] / count
    second = summed[:, 4:] / count
    cov = [second[:, k] - mean[:, r] * mean[:, c] for k, (r, c) in enumerate(_UPPER)]
    smallest, middle, normals = _smallest_eigenvector(*cov)
    facing_away = np.einsum("ij,ij->i", normals, sensor - centers) < 0
    normals[facing_away] *= -1.0
    flat = middle >= _LINE_EIGENVALUE * voxel_m**2
    normals[~flat] = np.nan
    with np.errstate(invalid="ignore", divide="ignore"):
        curvature = np.where(flat, np.maximum(smallest, 0.0) / (cov[0] + cov[3] + cov[5]), np.nan)
    return normals, curvature


def _smallest_eigenvector(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, e: np.ndarray,
                          f: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Smallest and middle eigenvalues, and the unit eigenvector of the smallest, of symmetric 3x3 matrices.

    The matrices are ``[[a, b, c], [b, d, e], [c, e, f]]``, given as ``(V,)`` arrays. Closed form
    (Smith 1961 for the eigenvalues; the eigenvector is the longest cross product of two rows of
    ``M - lambda I``): ten times faster than ``numpy.linalg.eigh`` on stacks of 3x3 matrices.
    """
    q = (a + d + f) / 3.0
    off = b * b + c * c + e * e
    p = np.sqrt(((a - q) ** 2 + (d - q) ** 2 + (f - q) ** 2 + 2.0 * off) / 6.0)
    safe = np.where(p > 0, p, 1.0)
    # det((M - qI) / p) / 2, clipped against rounding, gives the angle of the three roots.
    a_, d_, f_ = (a - q) / safe, (d - q) / safe, (f - q) / safe
    b_, c_, e_ = b / safe, c / safe, e / safe
    half_det = (a_ * (d_ * f_ - e_ * e_) - b_ * (b_ * f_ - e_ * c_) + c_ * (b_ * e_ - d_ * c_)) / 2.0
    phi = np.arccos(np.clip(half_det, -1.0, 1.0)) / 3.0
    largest = q + 2.0 * p * np.cos(phi)
    smallest = q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)
    middle = 3.0 * q - largest - smallest
    rows = (np.stack([a - smallest, b, c], axis=1), np.stack([b, d - smallest, e], axis=1),
            np.stack([c, e, f - smallest], axis=1))
    crosses = np.stack([np.cross(rows[0], rows[1]), np.cross(rows[0], rows[2]), np.cross(rows[1], rows[2])])
    lengths = np.einsum("kij,kij->ki", crosses, crosses)
    pick = np.argmax(lengths, axis=0)
    vector = crosses[pick, np.arange(len(a))]
    length = np.sqrt(lengths[pick, np.arange(len(a))])
    with np.errstate(invalid="ignore", divide="ignore"):
        vector = vector / length[:, None]
    flat = p > 0
    return np.where(flat, smallest, q), np.where(flat, middle, q), vector


def _given_voxel_normals(normals: np.ndarray, grid: VoxelGrid) -> np.ndarray:
    """Normalised sum of the finite input normals in each voxel (PCL's rule); NaN where none."""
    clean = np.where(np.isfinite(normals).all(axis=1)[:, None], normals, 0.0)
    summed = np.column_stack([np.bincount(grid.point_voxel, weights=clean[:, k], minlength=len(grid.centers))
                              for k in range(3)])
    length = np.linalg.norm(summed, axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = summed / length
    unit[length[:, 0] < 1e-12] = np.nan
    return unit


def _seeds(centers: np.ndarray, curvature: np.ndarray, seed_m: float, voxel_m: float) -> np.ndarray:
    """Sorted voxel indices of the seeds.

    Per occupied ``seed_m`` cell, the voxel nearest the cell's centre (PCL's seeds), kept if it is
    not isolated (PCL's filter), then moved to the flattest voxel within ``_SEED_SHIFT_VOXELS``
    voxels (Papon et al. move seeds to the smallest gradient). Without the move, a seed that falls
    on a crease grows a supervoxel of the crease itself, whose tilted normal is concave to both
    sides: a sliver segment along every inside corner.
    """
    corner = centers.min(axis=0)
    cells = np.floor((centers - corner) / seed_m).astype(np.int64)
    dims = cells.max(axis=0) + 1
    if float(np.prod(dims.astype(np.float64))) < 2.0**62:
        keys = np.unique((cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2])
        cells = np.column_stack(np.unravel_index(keys, tuple(dims)))
    else:  # a grid too large for one int64 key, as in voxelize
        cells = np.unique(cells, axis=0)
    # An unbalanced tree builds in half the time and answers these few queries as fast.
    tree = cKDTree(centers, balanced_tree=False, compact_nodes=False)
    _, nearest = tree.query(corner + (cells + 0.5) * seed_m)
    seeds = np.unique(nearest)
    radius = 0.5 * seed_m
    least = _SEED_DISC_FRACTION * np.pi * radius**2 / voxel_m**2
    if least >= 1.0:  # below one voxel, the seed itself passes (at PCL's defaults least is 0.63)
        seeds = seeds[tree.query_ball_point(centers[seeds], radius, return_length=True) > least]
    if len(seeds) == 0:
        return seeds
    k = min(len(centers), _SEED_SHIFT_CANDIDATES)
    reach = _SEED_SHIFT_VOXELS * voxel_m * (1.0 + 1e-9)  # inclusive: a voxel exactly three edges away counts
    distance, candidates = tree.query(centers[seeds], k=k, distance_upper_bound=reach)
    candidates = candidates.reshape(len(seeds), k)
    found = np.isfinite(distance.reshape(len(seeds), k))
    # Ties (flat regions) go to the nearest candidate: the query lists them by distance.
    score = np.where(found, curvature[np.where(found, candidates, 0)], np.inf)
    flattest = candidates[np.arange(len(seeds)), np.argmin(score, axis=1)]
    return np.unique(flattest)


def _centroids(owner: np.ndarray, count: int, positions: np.ndarray, normals: np.ndarray,
               colors: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
    """Mean position, normalised summed normal, mean colour and size of each of ``count`` supervoxels."""
    owned = np.flatnonzero(owner >= 0)
    labels = owner.take(owned)
    sizes = np.bincount(labels, minlength=count)

    def summed(values: np.ndarray) -> np.ndarray:
        values = values.take(owned, axis=0)
        return np.column_stack([np.bincount(labels, weights=values[:, k], minlength=count)
                                for k in range(values.shape[1])])

    denominator = np.maximum(sizes, 1)[:, None]
    centre = summed(positions) / denominator
    normal = summed(normals)
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    color = summed(colors) / denominator if colors is not None else None
    return centre, normal, color, sizes


def _row_norms(a: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("ij,ij->i", a, a))


def _grow(pairs: np.ndarray, seeds: np.ndarray, positions: np.ndarray, normals: np.ndarray,
          colors: np.ndarray | None, rounds: int, seed_m: float, spatial: float, normal_weight: float,
          color_weight: float) -> np.ndarray:
    """Supervoxel of each voxel after ``rounds`` rounds of growth from ``seeds`` (-1: not reached)."""
    count = len(seeds)
    # int32 halves the memory traffic of the per-round gathers over every edge, the bulk of the time.
    source = np.concatenate([pairs[:, 0], pairs[:, 1]]).astype(np.int32)
    target = np.concatenate([pairs[:, 1], pairs[:, 0]]).astype(np.int32)
    owner = np.full(len(positions), -1, dtype=np.int32)
    owner[seeds] = np.arange(count)
    distance = np.full(len(positions), np.inf)
    distance[seeds] = 0.0
    use_color = colors is not None and color_weight > 0
    centre, normal = positions[seeds], normals[seeds]
    color = colors[seeds] if use_color else None
    for _ in range(rounds):
        label = owner.take(source)
        active = np.flatnonzero((label >= 0) & (owner.take(target) != label))
        if len(active) == 0:
            break
        # take() rather than fancy indexing: several times faster for gathering rows.
        label, voxel = label.take(active), target.take(active)
        cost = spatial / seed_m * _row_norms(positions.take(voxel, axis=0) - centre.take(label, axis=0))
        cosine = np.einsum("ij,ij->i", normals.take(voxel, axis=0), normal.take(label, axis=0))
        cost += normal_weight * (1.0 - np.abs(cosine))
        if use_color:
            cost += color_weight * _row_norms(colors.take(voxel, axis=0) - color.take(label, axis=0))
        best = np.full(len(positions), np.inf)
        np.minimum.at(best, voxel, cost)
        # Among equal costs the candidate listed last wins; the listing is fixed, so labels are reproducible.
        wins = np.flatnonzero((cost == best.take(voxel)) & (cost < distance.take(voxel)))
        owner[voxel[wins]] = label[wins]
        distance[voxel[wins]] = cost[wins]
        centre, normal, color, _ = _centroids(owner, count, positions, normals, colors if use_color else None)
    return owner.astype(np.int64)


def supervoxels(points: np.ndarray, normals: np.ndarray | None = None, *, voxel_m: float, seed_m: float,
                spatial_importance: float = 1.0, normal_importance: float = 4.0, color_importance: float = 0.0,
                colors: np.ndarray | None = None, sensor: np.ndarray | None = None) -> Supervoxels:
    """VCCS supervoxels of finite ``(N, 3)`` points in metres.

    Parameters
    ----------
    points : (N, 3) float64 array
        Finite coordinates in metres (checked by the caller).
    normals : (N, 3) float64 array, optional
        Per-point normals, used as given (NaN rows are ignored); each voxel gets the normalised sum
        of its points' normals. By default each voxel's normal is fitted to its neighbourhood
        (:func:`voxel_normals`) and turned toward ``sensor``.
    voxel_m, seed_m : float
        Voxel edge and seed grid spacing, in metres.
    spatial_importance, normal_importance, color_importance : float
        Weights of the three terms of the growth distance (module docstring).
    colors : (N, 3) float array in [0, 1], optional
        Point colours; used only when ``color_importance > 0``.
    sensor : (3,) array, optional
        Where the points were seen from, in their frame; default the origin (a camera-frame cloud).

    Returns
    -------
    Supervoxels
    """
    points = np.asarray(points, dtype=np.float64)
    sensor = np.zeros(3) if sensor is None else np.asarray(sensor, dtype=np.float64)
    if len(points) == 0:
        nothing = np.zeros(0, dtype=np.int64)
        grid = VoxelGrid(np.zeros((0, 3)), nothing, nothing, np.zeros(1, dtype=np.int64))
        return Supervoxels(grid, np.zeros((0, 3)), nothing, np.zeros((0, 3)), np.zeros((0, 3)), nothing,
                           np.zeros((0, 2), dtype=np.int64))
    grid = voxelize(points, voxel_m)
    pairs = voxel_adjacency(_voxel_cells(points, grid, voxel_m))
    normal_of_voxel, curvature = voxel_normals(grid.centers, pairs, sensor, voxel_m)
    if normals is not None:
        normal_of_voxel = _given_voxel_normals(np.asarray(normals, dtype=np.float64), grid)
    curvature = np.where(np.isfinite(curvature), curvature, np.inf)
    color_of_voxel = None
    if colors is not None and color_importance > 0:
        colors = np.asarray(colors, dtype=np.float64)
        color_of_voxel = np.column_stack([np.bincount(grid.point_voxel, weights=colors[:, k]) for k in range(3)])
        color_of_voxel /= grid.sizes[:, None]
    usable = np.isfinite(normal_of_voxel).all(axis=1)
    pairs = pairs[usable[pairs[:, 0]] & usable[pairs[:, 1]]]
    # Seeds, growth and adjacency work on the usable voxels alone, renumbered 0..U-1.
    kept = np.flatnonzero(usable)
    renumber = np.full(len(usable), -1, dtype=np.int64)
    renumber[kept] = np.arange(len(kept))
    local_pairs = renumber[pairs]
    positions, unit_normals = grid.centers[kept], normal_of_voxel[kept]
    local_colors = color_of_voxel[kept] if color_of_voxel is not None else None
    voxel_labels = np.full(len(usable), -1, dtype=np.int64)
    seeds = _seeds(positions, curvature[kept], seed_m, voxel_m) if len(kept) else np.zeros(0, dtype=np.int64)
    if len(seeds) == 0:
        empty = np.zeros((0, 3))
        return Supervoxels(grid, normal_of_voxel, voxel_labels, empty, empty, np.zeros(0, dtype=np.int64),
                           np.zeros((0, 2), dtype=np.int64))
    owner = _grow(local_pairs, seeds, positions, unit_normals, local_colors, expansion_rounds(voxel_m, seed_m),
                  seed_m, spatial_importance, normal_importance, color_importance)
    centroids, sv_normals, _, sizes = _centroids(owner, len(seeds), positions, unit_normals, None)
    voxel_labels[kept] = owner
    a, b = owner[local_pairs[:, 0]], owner[local_pairs[:, 1]]
    across = (a != b) & (a >= 0) & (b >= 0)
    low, high = np.minimum(a[across], b[across]), np.maximum(a[across], b[across])
    keys = np.unique(low * len(seeds) + high)
    edges = np.column_stack([keys // len(seeds), keys % len(seeds)]).astype(np.int64)
    return Supervoxels(grid, normal_of_voxel, voxel_labels, centroids, sv_normals, sizes.astype(np.int64), edges)
