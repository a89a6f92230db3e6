"""Capability maps (Zacharias et al., 2007): where in the base frame the arm's end effector gets, and from how many
directions.

:func:`build_map` samples the chain's joint space uniformly within its limits (``samples``
configurations from ``seed``), computes the end effector's pose for each (vectorised forward
kinematics, in batches), and puts each position into a voxel of a grid of side ``voxel_m`` in
the base frame. The sphere of directions is cut into ``directions`` bins (a Fibonacci sphere:
bins of nearly equal area); the end effector's approach axis of each sample falls into one.

The score of a voxel is its **reachability index**: the fraction of direction bins its samples
hit, in [0, 1]. Zacharias et al. test a fixed set of directions per voxel by inverse kinematics
and count the ones that succeed; we count the bins that forward samples hit, a lower bound of
theirs that rises with the number of samples (docs/guide/reach.md shows how much). Each voxel
also keeps its sample nearest the voxel's centre, as the seed of inverse kinematics there.
(A seed per (voxel, direction) would make the file ten times larger and, with the shipped
robot's ten joints, makes the inverse kinematics no more likely to succeed: 97% either way.)

File. A map is one ``.npz`` (NumPy's zip of arrays, read without pickle) whose ``header``
array is UTF-8 JSON: ``format`` (``wba-rules/reach-map``), ``format_version``, the URDF's sha256
and name, ``base``, ``ee``, the chain's joints and limits, the footprint, height and
``floor_from_base`` of the robot, and the parameters. The arrays: ``directions`` (B, 3)
float64, ``voxels`` (M, 3) int16 grid indices (voxel i spans ``voxels[i] * voxel_m`` to
``(voxels[i] + 1) * voxel_m``), in lexicographic order; ``coverage`` (M, ceil(B / 8)) uint8, the
bins each voxel hit as bits (``numpy.packbits`` along a row); ``seeds`` (M, dof) float16 joint
values. Written with fixed zip timestamps, so the same parameters give the same bytes.

Cache. Maps are kept in ``$XDG_CACHE_HOME/wba-rules/reach`` (default ``~/.cache/wba-rules/reach``)
or a ``cache_dir`` given, under a name made of the robot's name and a hash of the URDF's sha256,
the chain and the parameters: building again with the same ones loads the file.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import time
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wba_rules.errors import ParameterError, ReachMapError, WbaWarning
from wba_rules.reach.robot import SHIPPED_URDF, Footprint, RobotChain, load_robot, read_urdf, urdf_sha256

__all__ = ["MAP_FORMAT", "MAP_FORMAT_VERSION", "MapParams", "ReachMap", "build_map", "load_map", "default_cache_dir",
           "fibonacci_directions", "cache_key"]

MAP_FORMAT = "wba-rules/reach-map"
MAP_FORMAT_VERSION = 1
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)  # fixed, so that a map's bytes depend on its contents only


@dataclass(frozen=True)
class MapParams:
    """The parameters of a capability map.

    Attributes
    ----------
    samples : int
        Joint configurations sampled (uniformly within the limits). Default 500,000.
    voxel_m : float
        Side of a voxel, metres. Default 0.05.
    directions : int
        Bins on the sphere of approach directions (2 to 65,535). Default 100 (about 20 degrees apart).
    seed : int
        Seed of the sampling: the same seed gives the same map.
    approach_axis : (3,) floats
        The end effector's approach axis in its own frame. Default +z.
    batch : int
        Configurations per batch of forward kinematics (memory, not the result).
    """

    samples: int = 500_000
    voxel_m: float = 0.05
    directions: int = 100
    seed: int = 0
    approach_axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    batch: int = 50_000

    def __post_init__(self) -> None:
        if not isinstance(self.samples, (int, np.integer)) or self.samples < 1:
            raise ParameterError(f"must be a positive integer, got {self.samples!r}", source="samples")
        if not (isinstance(self.voxel_m, (int, float)) and np.isfinite(self.voxel_m) and 0.001 <= self.voxel_m <= 1):
            raise ParameterError(f"must be between 0.001 and 1 m, got {self.voxel_m!r}", source="voxel_m")
        if not isinstance(self.directions, (int, np.integer)) or not 2 <= self.directions <= 65535:
            raise ParameterError(f"must be an integer from 2 to 65535, got {self.directions!r}", source="directions")
        axis = np.asarray(self.approach_axis, dtype=np.float64)
        if axis.shape != (3,) or not np.all(np.isfinite(axis)) or np.linalg.norm(axis) < 1e-9:
            raise ParameterError(f"must be 3 numbers, not all zero, got {self.approach_axis!r}",
                                 source="approach_axis")
        if not isinstance(self.batch, (int, np.integer)) or self.batch < 1:
            raise ParameterError(f"must be a positive integer, got {self.batch!r}", source="batch")

    def key_fields(self) -> dict:
        """What the map depends on (the batch size does not change it)."""
        axis = np.asarray(self.approach_axis, dtype=np.float64)
        return {"samples": int(self.samples), "voxel_m": float(self.voxel_m), "directions": int(self.directions),
                "seed": int(self.seed), "approach_axis": [float(v) for v in axis / np.linalg.norm(axis)]}


def fibonacci_directions(count: int) -> np.ndarray:
    """``count`` unit vectors spread nearly evenly over the sphere (the Fibonacci lattice), (count, 3)."""
    k = np.arange(count) + 0.5
    z = 1 - 2 * k / count
    phi = np.pi * (3 - np.sqrt(5)) * k
    r = np.sqrt(1 - z * z)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def default_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/wba-rules/reach``, or ``~/.cache/wba-rules/reach``."""
    root = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(root) / "wba-rules" / "reach"


def cache_key(robot: RobotChain, params: MapParams) -> str:
    """The hash a map is cached under: the URDF's sha256, the chain and the parameters."""
    fields = {"format_version": MAP_FORMAT_VERSION, "urdf_sha256": robot.urdf_sha256, "base": robot.base,
              "ee": robot.ee, **params.key_fields()}
    return hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()[:20]


def _voxel_keys(index: np.ndarray) -> np.ndarray:
    """One int64 per (i, j, k) int16 triple, ordered as the triples are lexicographically."""
    shifted = index.astype(np.int64) + 32768
    return (shifted[:, 0] << 32) | (shifted[:, 1] << 16) | shifted[:, 2]


class ReachMap:
    """A capability map (see the module doc): made by :func:`build_map`, read by :func:`load_map`.

    Attributes
    ----------
    header : dict
        The file's header.
    directions : (B, 3) float64 array
        The direction bins' centres, base frame.
    voxels : (M, 3) int array
        Grid indices of the reachable voxels; voxel i's centre is ``(voxels[i] + 0.5) * voxel_m``.
    scores : (M,) float64 array
        Each voxel's reachability index (the fraction of the B directions hit).
    coverage : (M, B) bool array
        Which directions each voxel's samples hit.
    path : Path or None
        The file it was read from or saved to.
    from_cache : bool
        :func:`build_map` found it in the cache rather than building it.
    build_s : float or None
        Seconds the build took (None when read from a file).
    derived : dict
        What users of the map compute from it once and keep with it, by name.
    """

    def __init__(self, header: dict, directions: np.ndarray, voxels: np.ndarray, coverage: np.ndarray,
                 seeds: np.ndarray, *, path: Path | None = None) -> None:
        self.header = header
        self.directions = np.asarray(directions, dtype=np.float64)
        self.voxels = np.asarray(voxels)
        self.coverage = np.asarray(coverage, dtype=bool)
        self.seeds = np.asarray(seeds)
        self.path = path
        self.from_cache = False
        self.build_s: float | None = None
        self._keys = _voxel_keys(self.voxels)
        self.scores = self.coverage.sum(axis=1) / len(self.directions)
        self.centers = (self.voxels.astype(np.float64) + 0.5) * self.voxel_m
        self.derived: dict = {}  # what users of the map precompute on first use (the placement index), kept with it

    # the header's fields
    @property
    def voxel_m(self) -> float:
        return float(self.header["parameters"]["voxel_m"])

    @property
    def urdf_sha256(self) -> str:
        return self.header["urdf_sha256"]

    @property
    def base(self) -> str:
        return self.header["base"]

    @property
    def ee(self) -> str:
        return self.header["ee"]

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(self.header["joints"])

    @property
    def approach_axis(self) -> np.ndarray:
        return np.asarray(self.header["parameters"]["approach_axis"], dtype=np.float64)

    @property
    def footprint(self) -> Footprint | None:
        data = self.header.get("footprint")
        return Footprint.from_dict(data) if data else None

    @property
    def height_m(self) -> float:
        return float(self.header["height_m"])

    @property
    def floor_from_base(self) -> np.ndarray:
        return np.asarray(self.header["floor_from_base"], dtype=np.float64)

    @property
    def heights_m(self) -> tuple[float, float]:
        """The lowest and highest voxel centres above the floor: the heights the hand reaches, within a voxel."""
        if not len(self.centers):
            return (float("nan"), float("nan"))
        z = self.centers @ self.floor_from_base[2, :3] + self.floor_from_base[2, 3]
        return float(z.min()), float(z.max())

    @property
    def bin_spacing_deg(self) -> float:
        """The mean angle between neighbouring direction bins: sqrt(4 pi / B) radians."""
        return float(np.degrees(np.sqrt(4 * np.pi / len(self.directions))))

    def rows(self, points) -> np.ndarray:
        """The map's row of the voxel each point (base frame, (n, 3)) is in, or -1 where it is not reachable."""
        points = np.atleast_2d(np.asarray(points, dtype=np.float64))
        index = np.floor(points / self.voxel_m)
        inside = np.all((index >= -32768) & (index <= 32767), axis=1)
        if not len(self._keys):
            return np.full(len(points), -1)
        keys = _voxel_keys(np.where(inside[:, None], index, 0).astype(np.int64))
        at = np.minimum(np.searchsorted(self._keys, keys), len(self._keys) - 1)
        return np.where(inside & (self._keys[at] == keys), at, -1)

    def score_at(self, points, approaches=None, *, tolerance_deg: float | None = None) -> np.ndarray:
        """The reachability index at each point (base frame, (n, 3)); 0 where the arm does not get.

        With ``approaches`` ((n, 3), base frame), 0 also where no direction the voxel's samples
        hit lies within ``tolerance_deg`` (default: the bins' spacing) of the point's approach.
        """
        rows = self.rows(points)
        scores = np.where(rows >= 0, self.scores[np.maximum(rows, 0)], 0.0)
        if approaches is not None and len(self.voxels):
            approaches = np.atleast_2d(np.asarray(approaches, dtype=np.float64))
            approaches = approaches / np.linalg.norm(approaches, axis=1, keepdims=True)
            near = (approaches @ self.directions.T) >= np.cos(np.radians(tolerance_deg or self.bin_spacing_deg))
            hit = np.any(near & self.coverage[np.maximum(rows, 0)], axis=1)
            scores = np.where(hit, scores, 0.0)
        return scores

    def seed(self, row: int) -> np.ndarray:
        """The joint values of the sample nearest the centre of voxel ``row``: where inverse kinematics starts."""
        return self.seeds[row].astype(np.float64)

    def check_urdf(self, urdf: str | RobotChain | Path) -> None:
        """ReachMapError unless the map was built for this URDF (its sha256)."""
        if isinstance(urdf, RobotChain):
            digest, source = urdf.urdf_sha256, urdf.source
        else:
            text, source = read_urdf(urdf)
            digest = urdf_sha256(text)
        if digest != self.urdf_sha256:
            raise ReachMapError(f"built for another URDF ({self.header.get('urdf_name')!r}, sha256 "
                                f"{self.urdf_sha256[:12]}...), not for {source} (sha256 {digest[:12]}...)",
                                source=str(self.path) if self.path else "reach map")

    def to_bytes(self) -> bytes:
        """The ``.npz`` file's bytes (see the module doc)."""
        arrays = {"header": np.frombuffer(json.dumps(self.header, sort_keys=True).encode("utf-8"), dtype=np.uint8),
                  "directions": self.directions.astype(np.float64), "voxels": self.voxels.astype(np.int16),
                  "coverage": np.packbits(self.coverage, axis=1), "seeds": self.seeds.astype(np.float16)}
        buffer = io.BytesIO()
        with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
            for name, array in arrays.items():
                info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_TIME)
                info.compress_type = zipfile.ZIP_DEFLATED
                with archive.open(info, "w") as member:
                    np.lib.format.write_array(member, np.ascontiguousarray(array), allow_pickle=False)
        return buffer.getvalue()

    def save(self, path: str | Path) -> Path:
        """Write the map to ``path`` (atomically: a failed write leaves no half file); returns the path."""
        from wba_rules.files import write_bytes_safely

        write_bytes_safely(path, self.to_bytes())
        self.path = Path(path)
        return self.path

    def __repr__(self) -> str:
        return (f"ReachMap({self.header.get('urdf_name')!r}, {self.base} -> {self.ee}, {len(self.voxels)} voxels "
                f"of {self.voxel_m} m, {len(self.directions)} directions)")


def load_map(path: str | Path, *, urdf: str | Path | RobotChain | None = None) -> ReachMap:
    """Read a map file; with ``urdf``, refuse it (ReachMapError) unless it was built for that URDF.

    ReachMapError also for a file that is not a map, or of a newer format version.
    """
    source = str(path)
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {name: npz[name] for name in npz.files}
    except FileNotFoundError:
        raise ReachMapError("no such map file", source=source) from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise ReachMapError(f"not a reachability map (.npz): {exc}", source=source) from None
    needed = ("header", "directions", "voxels", "coverage", "seeds")
    if not isinstance(arrays, dict) or any(name not in arrays for name in needed):
        raise ReachMapError(f"not a reachability map: it lacks {', '.join(n for n in needed if n not in arrays)}",
                            source=source)
    try:
        header = json.loads(arrays["header"].tobytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ReachMapError(f"not a reachability map: its header is not JSON ({exc})", source=source) from None
    found = header.get("format") if isinstance(header, dict) else None
    if found != MAP_FORMAT:
        raise ReachMapError(f"not a reachability map: format {found!r}, not {MAP_FORMAT!r}", source=source)
    version = header.get("format_version")
    if not isinstance(version, int) or version > MAP_FORMAT_VERSION:
        raise ReachMapError(f"format version {version!r} is newer than this wba-rules reads ({MAP_FORMAT_VERSION})",
                            source=source)
    directions = arrays["directions"]
    coverage = np.unpackbits(arrays["coverage"], axis=1, count=len(directions)).astype(bool)
    if coverage.shape[0] != len(arrays["voxels"]) or len(arrays["seeds"]) != len(arrays["voxels"]):
        raise ReachMapError("not a reachability map: its arrays disagree in length", source=source)
    reach_map = ReachMap(header, directions, arrays["voxels"], coverage, arrays["seeds"], path=Path(path))
    if urdf is not None:
        reach_map.check_urdf(urdf)
    return reach_map


def _sample(robot: RobotChain, params: MapParams, directions: np.ndarray):
    """The distinct (voxel key * B + bin) pairs hit, and per voxel key the sample nearest its centre."""
    rng = np.random.default_rng(params.seed)
    axis = np.asarray(params.key_fields()["approach_axis"])
    voxel = params.voxel_m
    pairs, nearest = [], []
    for start in range(0, params.samples, params.batch):
        count = min(params.batch, params.samples - start)
        joints = rng.uniform(robot.lower, robot.upper, size=(count, robot.dof))
        poses = robot.forward_batch(joints)
        positions = poses[:, :3, 3]
        index = np.floor(positions / voxel)
        if np.any(np.abs(index) > 32767):
            raise ParameterError(f"{voxel} m voxels: the arm reaches more than 32767 voxels from its base; use "
                                 "larger ones", source="voxel_m")
        index = index.astype(np.int64)
        keys = _voxel_keys(index)
        bins = np.argmax((poses[:, :3, :3] @ axis) @ directions.T, axis=1)
        pairs.append(np.unique(keys * len(directions) + bins))
        nearest.append(_nearest(keys, np.linalg.norm(positions - (index + 0.5) * voxel, axis=1), joints))
    keys, _, seeds = _nearest(*(np.concatenate([n[k] for n in nearest]) for k in range(3)))
    return np.unique(np.concatenate(pairs)), keys, seeds


def _nearest(keys: np.ndarray, distance: np.ndarray, joints: np.ndarray):
    """For each distinct key (sorted), its sample nearest the voxel's centre (ties: the first)."""
    order = np.lexsort((distance, keys))
    keys, distance, joints = keys[order], distance[order], joints[order]
    first = np.ones(len(keys), dtype=bool)
    first[1:] = keys[1:] != keys[:-1]
    return keys[first], distance[first], joints[first]


def _build(robot: RobotChain, params: MapParams) -> ReachMap:
    directions = fibonacci_directions(params.directions)
    pairs, keys, seeds = _sample(robot, params, directions)
    pair_keys, bins = np.divmod(pairs, len(directions))
    coverage = np.zeros((len(keys), len(directions)), dtype=bool)
    coverage[np.searchsorted(keys, pair_keys), bins] = True
    voxels = np.column_stack([(keys >> 32) & 0xFFFF, (keys >> 16) & 0xFFFF, keys & 0xFFFF]).astype(np.int64) - 32768
    header = {"format": MAP_FORMAT, "format_version": MAP_FORMAT_VERSION, "urdf_sha256": robot.urdf_sha256,
              "urdf_name": robot.name, "urdf_file": Path(robot.source).name if robot.source != "<URDF text>" else None,
              "base": robot.base, "ee": robot.ee, "joints": list(robot.joint_names),
              "lower": robot.lower.tolist(), "upper": robot.upper.tolist(),
              "footprint": robot.footprint.to_dict() if robot.footprint else None, "height_m": robot.height_m,
              "floor_from_base": robot.floor_from_base.tolist(), "parameters": params.key_fields(),
              "voxel_count": int(len(voxels))}
    return ReachMap(header, directions, voxels.astype(np.int16), coverage, seeds.astype(np.float16))


def build_map(robot: RobotChain | str | Path = SHIPPED_URDF, params: MapParams | None = None, *,
              cache_dir: str | Path | None | bool = None, output: str | Path | None = None) -> ReachMap:
    """The capability map of a chain, from the cache when it holds one for the same URDF, chain and parameters.

    Parameters
    ----------
    robot : RobotChain, str or Path
        The chain (:func:`~wba_rules.reach.robot.load_robot`), or a URDF whose default chain to use.
    params : MapParams, optional
        Default ``MapParams()``.
    cache_dir : str, Path, None or False
        Where maps are cached: None for :func:`default_cache_dir`, False for no cache. A cache
        that cannot be written is warned about, not an error.
    output : str or Path, optional
        Also write the map here.

    Returns
    -------
    ReachMap
        ``from_cache`` says whether it was read from the cache; ``build_s`` how long the build took.

    Examples
    --------
    >>> from wba_rules.reach import load_robot
    >>> reach_map = build_map(load_robot(), MapParams(samples=20_000, voxel_m=0.1), cache_dir=False)
    >>> len(reach_map.voxels) > 100, float(reach_map.scores.max()) <= 1.0
    (True, True)
    """
    params = params or MapParams()
    if not isinstance(robot, RobotChain):
        robot = load_robot(robot)
    cached = None
    if cache_dir is not False:
        folder = Path(cache_dir) if cache_dir not in (None, True) else default_cache_dir()
        cached = folder / f"{robot.name}-{cache_key(robot, params)}.npz"
        if cached.is_file():
            try:
                reach_map = load_map(cached, urdf=robot)
            except ReachMapError as exc:
                warnings.warn(f"rebuilding the cached map: {exc}", WbaWarning, stacklevel=2)
            else:
                reach_map.from_cache = True
                if output is not None:
                    reach_map.save(output)
                return reach_map
    start = time.perf_counter()
    reach_map = _build(robot, params)
    reach_map.build_s = time.perf_counter() - start
    if cached is not None:
        try:
            cached.parent.mkdir(parents=True, exist_ok=True)
            reach_map.save(cached)
        except OSError as exc:  # OutputError is an OSError: a read-only home still gets its map
            warnings.warn(f"cannot cache the reachability map in {cached.parent}: {exc}", WbaWarning, stacklevel=2)
    if output is not None:
        reach_map.save(output)
    return reach_map
