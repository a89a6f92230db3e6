"""What a report draws, prepared once: the cloud, each primitive's inliers and surface, the affordance tags.

The images (:mod:`wba_rules.report.images`) and the interactive view (:mod:`wba_rules.report.html`)
both draw a :class:`ReportScene`. :func:`prepare_scene` builds it from the library's objects:
it maps each primitive's inlier indices (the input file's point order) to points of the cloud,
and turns hypotheses in any of the forms the library produces into :class:`AffordanceTag`\\ s.
:func:`primitive_mesh` gives the surface of a primitive as triangles.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, replace
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from wba_rules.errors import ParameterError, WbaWarning
from wba_rules.input.cloud import Cloud
from wba_rules.perception.fitting import orthonormal_basis
from wba_rules.perception.primitive import Primitive

__all__ = ["AffordanceTag", "GraspPoint", "ReportScene", "prepare_scene", "affordance_tags", "grasp_points_from",
           "cloud_in_world", "primitive_mesh", "dimensions", "subsample", "TYPE_COLORS"]

# One colour per primitive type, in the images and the interactive view alike (matplotlib's tab10).
TYPE_COLORS = {"plane": "#1f77b4", "cylinder": "#ff7f0e", "sphere": "#2ca02c"}
_RULESET_IN_IRI = re.compile(r"/ruleset/([^/]+)/[^/]+/hypothesis/")
_MESH_SEGMENTS = 48  # around a cylinder or a sphere
_MESH_RINGS = 24     # from pole to pole of a sphere
_MAX_LISTED = 5


@dataclass(frozen=True)
class AffordanceTag:
    """One affordance hypothesis as a report shows it.

    Attributes
    ----------
    primitive_id : str
        The primitive's short id (``"P003"``).
    affordance : str
        The affordance type's name (``"Support"``, or one a ruleset declares).
    confidence : float
        What the rule gave, in [0, 1].
    belief : float or None
        What the validation observations make of it (the confidence until there are some).
    status : str or None
        ``hypothesized``, ``validated``, ``rejected``, ... (:mod:`wba_rules.validation`).
    rule, ruleset, hypothesis : str
        The rule's name, the ruleset's name, the hypothesis' IRI; empty when not known.
    """

    primitive_id: str
    affordance: str
    confidence: float
    belief: float | None = None
    status: str | None = None
    rule: str = ""
    ruleset: str = ""
    hypothesis: str = ""

    @property
    def observed(self) -> bool:
        """Whether validation changed anything: a status other than ``hypothesized``, or a belief apart."""
        moved = self.belief is not None and abs(self.belief - self.confidence) >= 5e-3
        return moved or self.status not in (None, "hypothesized")

    def label(self, with_ruleset: bool = False) -> str:
        """``"Support 0.86"``, then ``" (belief 0.93, validated)"`` once validation changed something."""
        text = f"{self.affordance} {self.confidence:.2f}"
        if self.observed:
            parts = ([f"belief {self.belief:.2f}"] if self.belief is not None else []) + \
                    ([self.status] if self.status else [])
            text += f" ({', '.join(parts)})"
        return text + (f" [{self.ruleset}]" if with_ruleset and self.ruleset else "")


@dataclass(frozen=True, eq=False)
class GraspPoint:
    """A grasp point hypothesis: where on a primitive, and from which direction (unit, or None)."""

    primitive_id: str
    position: np.ndarray
    approach: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class ReportScene:
    """Everything a report draws, in the world frame (z up), metres.

    Attributes
    ----------
    points : (N, 3) float64 array
        The cloud's points; empty (0, 3) when the report has no cloud.
    colors : (N, 3) float64 array in [0, 1], or None
        The cloud's RGB, when it has one.
    labels : (N,) int64 array or None
        A segment label per point (-1: in no segment), when given.
    owner : (N,) int64 array
        Index into ``primitives`` of the primitive each point is an inlier of, -1 for none.
    primitives : tuple of Primitive
    inliers : tuple of (K_i, 3) float64 arrays
        Each primitive's inliers found in the cloud (all of them: not subsampled).
    tags : tuple of AffordanceTag
        Only those on primitives of the scene.
    grasps : tuple of GraspPoint
    sensor : (3,) float64 array or None
        Where the sensor was, to view the scene from its side.
    title : str
    notes : tuple of str
        What the reader should know (no cloud, inliers not found); the warnings issued.
    """

    points: np.ndarray
    colors: np.ndarray | None
    labels: np.ndarray | None
    owner: np.ndarray
    primitives: tuple[Primitive, ...]
    inliers: tuple[np.ndarray, ...]
    tags: tuple[AffordanceTag, ...]
    grasps: tuple[GraspPoint, ...]
    sensor: np.ndarray | None
    title: str
    notes: tuple[str, ...] = ()

    @property
    def has_cloud(self) -> bool:
        return len(self.points) > 0

    def tags_of(self, primitive_id: str) -> list[AffordanceTag]:
        """The tags on one primitive, the most confident first."""
        return sorted((t for t in self.tags if t.primitive_id == primitive_id), key=lambda t: -t.confidence)

    @property
    def several_rulesets(self) -> bool:
        """Whether the tags come from more than one ruleset (then each label names its ruleset)."""
        return len({t.ruleset for t in self.tags if t.ruleset}) > 1


def cloud_in_world(cloud: Cloud, world_from_input: np.ndarray) -> Cloud:
    """``cloud`` moved into the world frame by the 4x4 ``world_from_input`` (sensor origin too).

    An :class:`~wba_rules.perception.extraction.Extraction` keeps its cloud in the input frame:
    ``cloud_in_world(extraction.cloud, extraction.frame.world_from_input)`` is the cloud its
    primitives live in.
    """
    matrix = np.asarray(world_from_input, dtype=np.float64)
    if matrix.shape != (4, 4) or not np.isfinite(matrix).all():
        raise ParameterError(f"expected a finite 4x4 matrix, got shape {matrix.shape}", source="world_from_input")
    rotation, translation = matrix[:3, :3], matrix[:3, 3]
    return replace(cloud, points=cloud.points @ rotation.T + translation,
                   sensor_origin_m=cloud.sensor_origin_m @ rotation.T + translation)


def subsample(n: int, limit: int) -> np.ndarray:
    """Indices of at most ``limit`` of ``n`` points, evenly spread over their order (deterministic)."""
    if n <= limit:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, limit).round().astype(np.int64))


def _listed(names: Sequence[str]) -> str:
    return ", ".join(names[:_MAX_LISTED]) + (f" and {len(names) - _MAX_LISTED} more" if len(names) > _MAX_LISTED
                                              else "")


# ------------------------------------------------------------------------------------------ hypotheses
def _local(iri: str) -> str:
    return re.split(r"[#/]", str(iri))[-1]


def _tag(record: Any, ruleset: str, where: str) -> AffordanceTag:
    if isinstance(record, AffordanceTag):
        return record
    if not isinstance(record, Mapping):
        raise ParameterError(f"{where}: expected a hypothesis record (a mapping), got {type(record).__name__}",
                             source="hypotheses")
    primitive = record.get("primitive_id") or record.get("primitive")
    missing = [k for k, v in (("primitive_id", primitive), ("affordance", record.get("affordance")),
                              ("confidence", record.get("confidence"))) if v is None]
    if missing:
        raise ParameterError(f"{where}: lacks {', '.join(missing)}", source="hypotheses")
    iri = str(record.get("hypothesis") or record.get("iri") or "")
    found = _RULESET_IN_IRI.search(iri)
    belief = record.get("belief")
    try:
        return AffordanceTag(
            primitive_id=_local(primitive), affordance=_local(record["affordance"]),
            confidence=float(record["confidence"]), belief=None if belief is None else float(belief),
            status=None if record.get("status") is None else _local(record["status"]),
            rule=str(record.get("rule") or ""), ruleset=str(record.get("ruleset") or ruleset
                                                             or (found.group(1) if found else "")),
            hypothesis=iri)
    except (TypeError, ValueError):
        raise ParameterError(f"{where}: confidence and belief must be numbers, got {record['confidence']!r} and "
                             f"{belief!r}", source="hypotheses") from None


def affordance_tags(hypotheses: Any) -> tuple[AffordanceTag, ...]:
    """Hypotheses in any of the library's forms, as tags.

    Parameters
    ----------
    hypotheses : Derivation, dict, iterable of dicts or AffordanceTags, or None
        What :func:`wba_rules.rules.derive` returns; a hypotheses document (``wba derive -o``,
        :func:`wba_rules.rules.read_hypotheses`); its ``hypotheses`` records; or the rows of
        :func:`wba_rules.validation.ledger.belief_rows` (with ``belief`` and ``status``).
        A record's primitive is its ``primitive_id``, else the last segment of its ``primitive``.

    Raises
    ------
    ParameterError
        A record that is not a mapping, or lacks the primitive, the affordance or the confidence.
    """
    if hypotheses is None:
        return ()
    ruleset = ""
    if hasattr(hypotheses, "records") and hasattr(hypotheses, "ruleset"):  # a Derivation
        ruleset, records = hypotheses.ruleset.name, hypotheses.records()
    elif isinstance(hypotheses, Mapping):
        if "hypotheses" not in hypotheses:
            raise ParameterError("a mapping of hypotheses must be a hypotheses document, with a 'hypotheses' list",
                                 source="hypotheses")
        ruleset = str((hypotheses.get("ruleset") or {}).get("name") or "")
        records = hypotheses["hypotheses"]
    else:
        records = hypotheses
    return tuple(_tag(r, ruleset, f"record {k}") for k, r in enumerate(records))


def grasp_points_from(grasp_points: Iterable[Any] | None) -> tuple[GraspPoint, ...]:
    """``(primitive_id, position, approach)`` triples (approach may be None) or GraspPoints, checked."""
    out = []
    for k, item in enumerate(grasp_points or ()):
        if isinstance(item, GraspPoint):
            item = (item.primitive_id, item.position, item.approach)
        try:
            primitive_id, position, approach = item
        except (TypeError, ValueError):
            raise ParameterError(f"item {k}: expected (primitive_id, position, approach), got {item!r}",
                                 source="grasp_points") from None
        position = np.asarray(position, dtype=np.float64)
        if position.shape != (3,) or not np.isfinite(position).all():
            raise ParameterError(f"item {k}: expected a finite (3,) position, got {position!r}", source="grasp_points")
        if approach is not None:
            approach = np.asarray(approach, dtype=np.float64)
            norm = float(np.linalg.norm(approach)) if approach.shape == (3,) else 0.0
            if not np.isfinite(norm) or norm == 0.0:
                raise ParameterError(f"item {k}: expected a non-zero finite (3,) approach, got {approach!r}",
                                     source="grasp_points")
            approach = approach / norm
        out.append(GraspPoint(str(primitive_id), position, approach))
    return tuple(out)


# ------------------------------------------------------------------------------------------ the scene
def _positions(cloud: Cloud, primitives: Sequence[Primitive]) -> tuple[list[np.ndarray], list[str]]:
    """Each primitive's inliers as indices into ``cloud.points``, and the ids of those with some not in it."""
    order = np.argsort(cloud.source_indices, kind="stable")
    known = cloud.source_indices[order]
    found, incomplete = [], []
    for p in primitives:
        wanted = np.asarray(p.inlier_indices, dtype=np.int64)
        at = np.clip(np.searchsorted(known, wanted), 0, max(len(known) - 1, 0))
        hit = known[at] == wanted if len(known) else np.zeros(len(wanted), bool)
        found.append(order[at[hit]])
        if not hit.all():
            incomplete.append(p.id)
    return found, incomplete


def _labels(labels: Any, cloud: Cloud) -> np.ndarray:
    labels = np.asarray(labels)
    if labels.ndim != 1 or not np.issubdtype(labels.dtype, np.integer):
        raise ParameterError(f"expected a (N,) integer array, got {labels.dtype} of shape {labels.shape}",
                             source="labels")
    if len(labels) == len(cloud):
        return labels.astype(np.int64)
    if len(labels) == cloud.n_source_points:  # one per point of the file, as wba segment writes them
        return labels[cloud.source_indices].astype(np.int64)
    raise ParameterError(f"expected one label per point of the cloud ({len(cloud)}) or of its file "
                         f"({cloud.n_source_points}), got {len(labels)}", source="labels")


def prepare_scene(cloud: Cloud | None, primitives: Iterable[Primitive], *, hypotheses: Any = None,
                  labels: Any = None, grasp_points: Iterable[Any] | None = None, title: str = "",
                  notes: Sequence[str] = ()) -> ReportScene:
    """A :class:`ReportScene` from the library's objects (see :func:`wba_rules.report.write_report`).

    A :class:`~wba_rules.errors.WbaWarning` says when inliers of primitives are not points of
    the cloud (is it the cloud they were extracted from?) and when hypotheses are on primitives
    that are not in ``primitives``; both are also kept in ``notes``.
    """
    primitives = tuple(primitives)
    for k, p in enumerate(primitives):
        if not isinstance(p, Primitive):
            raise ParameterError(f"item {k}: expected a Primitive, got {type(p).__name__}", source="primitives")
    ids = [p.id for p in primitives]
    if len(set(ids)) != len(ids):
        raise ParameterError(f"primitive ids repeat: {_listed(sorted({i for i in ids if ids.count(i) > 1}))}",
                             source="primitives")
    if cloud is not None and not isinstance(cloud, Cloud):
        raise ParameterError(f"expected a Cloud or None, got {type(cloud).__name__}", source="cloud")
    if labels is not None and cloud is None:
        raise ParameterError("segment labels need the cloud they label", source="labels")
    labels = None if labels is None else _labels(labels, cloud)
    if grasp_points is None:  # the primitives' own (Eq. 5), as extraction or the KB gives them
        grasp_points = [(p.id, g.position, g.approach) for p in primitives for g in getattr(p, "grasp_points", ())]
    grasps = grasp_points_from(grasp_points)
    issued: list[str] = []
    tags = affordance_tags(hypotheses)
    strangers = sorted({t.primitive_id for t in tags}.difference(ids))
    if strangers:
        issued.append(f"hypotheses on primitives that are not in the scene are left out: {_listed(strangers)}")
    known = set(ids)
    tags = tuple(t for t in tags if t.primitive_id in known)
    if cloud is None:
        points, colors, owner = np.zeros((0, 3)), None, np.zeros(0, dtype=np.int64)
        inliers: tuple[np.ndarray, ...] = tuple(np.zeros((0, 3)) for _ in primitives)
        sensor = None
    else:
        points, colors = np.asarray(cloud.points, dtype=np.float64), cloud.colors
        positions, incomplete = _positions(cloud, primitives)
        if incomplete:
            issued.append(f"inliers of {len(incomplete)} of {len(primitives)} primitives are not points of the cloud "
                         f"{cloud.source!r} ({_listed(incomplete)}): is it the cloud they were extracted from?")
        owner = np.full(len(points), -1, dtype=np.int64)
        for k, at in enumerate(positions):
            owner[at] = k
        inliers = tuple(points[at] for at in positions)
        sensor = np.asarray(cloud.sensor_origin_m, dtype=np.float64)
    for note in issued:
        warnings.warn(note, WbaWarning, stacklevel=3)
    return ReportScene(points=points, colors=colors, labels=labels, owner=owner, primitives=primitives,
                       inliers=inliers, tags=tags, grasps=grasps, sensor=sensor,
                       title=title, notes=(*notes, *issued))


# ------------------------------------------------------------------------------------------ surfaces
def _plane_outline(p: Primitive, inliers: np.ndarray) -> np.ndarray:
    """The plane's region as a polygon on it, counter-clockwise about its normal: the convex hull of the
    inliers projected onto the plane, or without inliers the rectangle of their bounding box."""
    normal = np.asarray(p.normal, dtype=np.float64)
    e1, e2 = orthonormal_basis(normal)
    centroid = np.asarray(p.centroid, dtype=np.float64)
    if len(inliers) >= 3:
        flat = (inliers - centroid) @ np.column_stack([e1, e2])
        try:
            from scipy.spatial import ConvexHull, QhullError

            corners = flat[ConvexHull(flat).vertices]  # counter-clockwise in (e1, e2)
        except (QhullError, ValueError):  # all on one line
            corners = None
    else:
        corners = None
    if corners is None:
        axes = np.asarray(p.extent_axes, dtype=np.float64)[:2]
        half = np.asarray(p.extent, dtype=np.float64)[:2] / 2
        box = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half
        corners = (box @ axes) @ np.column_stack([e1, e2])
        (ax, ay), (bx, by) = corners[1] - corners[0], corners[2] - corners[1]
        if ax * by - ay * bx < 0:
            corners = corners[::-1]
    polygon = centroid + corners @ np.vstack([e1, e2])
    return polygon - np.outer(polygon @ normal + float(p.offset), normal)  # exactly on the plane


def primitive_mesh(primitive: Primitive, inliers: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The surface of a primitive as triangles, in the world frame.

    Parameters
    ----------
    primitive : Primitive
    inliers : (K, 3) float64 array, optional
        The plane's inlier points: the plane is drawn as their convex hull, projected onto it.
        Without them (or for fewer than three) it is drawn as the rectangle of their oriented
        bounding box (``extent``, ``extent_axes``) about the centroid.

    Returns
    -------
    vertices : (V, 3) float64 array
        On the surface: on the plane, at ``radius`` from a cylinder's axis (between its ends,
        ``point -/+ axis * length / 2``), at ``radius`` from a sphere's centre.
    triangles : (T, 3) int64 array
        Indices into ``vertices``.
    """
    kind = primitive.type
    if kind == "plane":
        outline = _plane_outline(primitive, np.zeros((0, 3)) if inliers is None else np.asarray(inliers, float))
        centre = outline.mean(axis=0)
        vertices = np.vstack([centre, outline])
        m = len(outline)
        triangles = np.column_stack([np.zeros(m, np.int64), 1 + np.arange(m), 1 + (np.arange(m) + 1) % m])
        return vertices, triangles
    theta = np.linspace(0.0, 2 * np.pi, _MESH_SEGMENTS, endpoint=False)
    if kind == "cylinder":
        axis = np.asarray(primitive.axis, dtype=np.float64)
        e1, e2 = orthonormal_basis(axis)
        ring = primitive.radius * (np.outer(np.cos(theta), e1) + np.outer(np.sin(theta), e2))
        ends = np.asarray(primitive.point, dtype=np.float64) + np.outer([-0.5, 0.5], axis) * primitive.length
        vertices = np.vstack([ends[0] + ring, ends[1] + ring])
        a = np.arange(_MESH_SEGMENTS)
        b = (a + 1) % _MESH_SEGMENTS
        n = _MESH_SEGMENTS
        triangles = np.vstack([np.column_stack([a, b, a + n]), np.column_stack([b, b + n, a + n])])
        return vertices, triangles.astype(np.int64)
    centre = np.asarray(primitive.center, dtype=np.float64)
    polar = np.linspace(0.0, np.pi, _MESH_RINGS + 1)[1:-1]  # the rings between the poles
    rings = np.stack([np.outer(np.sin(polar), np.cos(theta)), np.outer(np.sin(polar), np.sin(theta)),
                      np.outer(np.cos(polar), np.ones_like(theta))], axis=-1).reshape(-1, 3)
    vertices = centre + primitive.radius * np.vstack([[0.0, 0.0, 1.0], rings, [0.0, 0.0, -1.0]])
    n, r = _MESH_SEGMENTS, len(polar)
    a = np.arange(n)
    b = (a + 1) % n
    top = np.column_stack([np.zeros(n, np.int64), 1 + a, 1 + b])
    bands = [np.vstack([np.column_stack([1 + k * n + a, 1 + (k + 1) * n + a, 1 + k * n + b]),
                        np.column_stack([1 + k * n + b, 1 + (k + 1) * n + a, 1 + (k + 1) * n + b])])
             for k in range(r - 1)]
    bottom_index = 1 + r * n
    bottom = np.column_stack([np.full(n, bottom_index), 1 + (r - 1) * n + b, 1 + (r - 1) * n + a])
    return vertices, np.vstack([top, *bands, bottom]).astype(np.int64)


def dimensions(p: Primitive) -> str:
    """The primitive's size in words, e.g. ``"radius 0.041 m, length 0.120 m"``."""
    if p.type == "plane":
        return f"area {p.area:.3f} m², {p.extent[0]:.2f} × {p.extent[1]:.2f} m, normal " \
               f"({p.normal[0]:.2f}, {p.normal[1]:.2f}, {p.normal[2]:.2f})"
    if p.type == "cylinder":
        return f"radius {p.radius:.3f} m, length {p.length:.3f} m, axis ({p.axis[0]:.2f}, {p.axis[1]:.2f}, " \
               f"{p.axis[2]:.2f})"
    return f"radius {p.radius:.3f} m"
