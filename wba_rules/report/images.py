"""The report's PNG images, after the seed paper's Fig. 3: the cloud, its segments, the primitives, the affordances.

Each image has two panels: a perspective view from three quarters above the sensor's side of
the scene, and a top view (x, y in metres). Points are projected here with numpy and splatted into
one image per panel at the panel's own pixels, nearer points over farther ones, a disc each
(:class:`_Splat`); matplotlib's Agg renderer draws the rest (no display, no GPU, no pyplot
state). Clouds larger than :data:`MAX_IMAGE_POINTS` (200,000) are thinned evenly. Without a cloud, each
primitive is drawn as its surface (:func:`~wba_rules.report.scene.primitive_mesh`), shaded
by how it faces the view.

* :func:`cloud_image`: the points in their RGB, or coloured by height when the cloud has none.
* :func:`segments_image`: one colour per segment label, grey for points in no segment (-1).
* :func:`primitives_image`: each primitive's inliers in its type's colour (planes blue,
  cylinders orange, spheres green, a shade per primitive), its id at its centroid, other
  points light grey; grasp points as black dots with a line toward them along their approach.
* :func:`affordances_image`: at each primitive's centroid, its affordances with their
  confidence, and belief and status once validation changed them ("P003: Support 0.86").
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass

import numpy as np
from matplotlib.artist import Artist
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.colors import hsv_to_rgb, to_rgb
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.transforms import Bbox

from wba_rules.report.scene import TYPE_COLORS, ReportScene, primitive_mesh, subsample

__all__ = ["cloud_image", "segments_image", "primitives_image", "affordances_image", "MAX_IMAGE_POINTS"]

MAX_IMAGE_POINTS = 200_000  # drawn per panel; more are subsampled evenly
_FIGURE_SIZE_IN, _DPI = (13.0, 6.4), 100
_GREY = np.array([0.78, 0.78, 0.78])
_CONTEXT = np.array([0.86, 0.86, 0.86])
_ELEVATION_DEG, _TURN_DEG = 35.0, 30.0  # the 3/4 view: above, and turned from the sensor's side
_DISTANCE = 2.6  # camera distance in scene radii
_APPROACH_M = 0.05  # the line drawn toward a grasp point
_MAX_TAG_LINES = 4
_RINGS = 6  # rings of spots around a label's anchor tried before it is written over the others


@dataclass(frozen=True)
class _View:
    """A camera: perspective (``eye`` given) or the top view (``eye`` None)."""

    title: str
    eye: np.ndarray | None = None
    right: np.ndarray | None = None
    up: np.ndarray | None = None
    forward: np.ndarray | None = None

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, 2) image coordinates and (N,) depths (larger is farther) of (N, 3) world points."""
        if self.eye is None:
            return points[:, :2], -points[:, 2]
        rel = points - self.eye
        depth = rel @ self.forward
        safe = np.maximum(depth, 1e-6)
        return np.column_stack([rel @ self.right / safe, rel @ self.up / safe]), depth


def _bounds(scene: ReportScene) -> tuple[np.ndarray, float]:
    """A robust centre and radius of what will be drawn (2nd to 98th percentile of the points)."""
    if scene.has_cloud:
        points = scene.points[subsample(len(scene.points), 50_000)]
    else:
        meshes = [primitive_mesh(p)[0] for p in scene.primitives]
        points = np.vstack(meshes) if meshes else np.zeros((1, 3))
    low, high = np.percentile(points, [2, 98], axis=0)
    return (low + high) / 2, max(float(np.linalg.norm(high - low)) / 2, 0.05)


def _views(scene: ReportScene) -> tuple[_View, _View]:
    centre, radius = _bounds(scene)
    azimuth = math.radians(-90.0)
    if scene.sensor is not None and np.linalg.norm(scene.sensor[:2] - centre[:2]) > 1e-3:
        azimuth = math.atan2(scene.sensor[1] - centre[1], scene.sensor[0] - centre[0])
    azimuth += math.radians(_TURN_DEG)
    elevation = math.radians(_ELEVATION_DEG)
    back = np.array([math.cos(elevation) * math.cos(azimuth), math.cos(elevation) * math.sin(azimuth),
                     math.sin(elevation)])
    forward = -back
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    return (_View("3/4 view, from the sensor's side", centre + _DISTANCE * radius * back, right, up, forward),
            _View("top view"))


def _limits(ax, uv: np.ndarray, robust: bool) -> None:
    """Fit the view to what was drawn: to its 0.5th to 99.5th percentile when ``robust`` (a stray point of
    a cloud does not shrink the rest), else all of it (a surface's corners)."""
    if len(uv) == 0:
        return
    low, high = np.percentile(uv, [0.5, 99.5], axis=0) if robust else (uv.min(axis=0), uv.max(axis=0))
    high = np.maximum(high, low + 1e-3)
    ax.ignore_existing_data_limits = True
    ax.update_datalim(np.vstack([low, high]))
    ax.margins(0.05)
    ax.autoscale_view()


class _Splat(Artist):
    """Points as discs of ``radius_px`` pixels in one RGBA image, made when the figure is drawn: then the axes'
    pixels and limits are final. Where discs overlap, the point listed first (the nearest) is on top.

    A scatter of 200,000 markers took Agg about a second a panel; this takes about 0.06 s.
    """

    zorder = 1  # where a scatter's collection would be: over the grid, under labels and grasp points

    def __init__(self, uv: np.ndarray, colors: np.ndarray, radius_px: float) -> None:
        super().__init__()
        self._uv, self._rgba = uv, np.round(np.column_stack([colors[:, :3], np.ones(len(uv))]) * 255).astype(np.uint8)
        span = int(np.floor(radius_px))
        dr, dc = np.mgrid[-span:span + 1, -span:span + 1]
        inside = dr**2 + dc**2 <= max(radius_px, 0.0) ** 2
        self._offsets = np.column_stack([dr[inside], dc[inside]])  # (K, 2) rows and columns of a disc

    def image(self) -> tuple[np.ndarray, int, int]:
        """(H, W, 4) uint8 RGBA, row 0 at the top, over the axes' pixels; and their left and bottom pixel."""
        box = self.axes.bbox
        left, bottom = int(np.floor(box.x0)), int(np.floor(box.y0))
        width, height = int(np.ceil(box.x1)) - left, int(np.ceil(box.y1)) - bottom
        xy = self.axes.transData.transform(self._uv) - (left, bottom)
        finite = np.isfinite(xy).all(axis=1)
        xy = np.where(finite[:, None], xy, 0.0)  # left out below; a NaN has no integer pixel
        rows = (height - 1 - np.floor(xy[:, 1])).astype(np.int64)
        cols = np.floor(xy[:, 0]).astype(np.int64)
        r = rows[:, None] + self._offsets[None, :, 0]  # (N, K), nearest point first
        c = cols[:, None] + self._offsets[None, :, 1]
        inside = finite[:, None] & (r >= 0) & (r < height) & (c >= 0) & (c < width)
        pixels, point = (r * width + c)[inside], np.nonzero(inside)[0]
        covered, first = np.unique(pixels, return_index=True)  # each pixel's nearest point
        image = np.zeros((height * width, 4), dtype=np.uint8)
        image[covered] = self._rgba[point[first]]
        return image.reshape(height, width, 4), left, bottom

    def draw(self, renderer) -> None:
        if not self.get_visible() or not len(self._uv):
            return
        image, left, bottom = self.image()
        gc = renderer.new_gc()
        gc.set_clip_rectangle(self.axes.bbox)
        renderer.draw_image(gc, left, bottom, image[::-1])  # Agg takes the bottom row first
        gc.restore()


def _scatter(ax, view: _View, points: np.ndarray, colors: np.ndarray) -> np.ndarray:
    """Draw points, nearer over farther; returns their image coordinates (for the axis limits)."""
    uv, depth = view.project(points)
    order = np.argsort(depth, kind="stable")
    order = order[depth[order] > 0.0] if view.eye is not None else order  # not what is behind the camera
    # the radius in pixels of the scatter marker this stands for, of size_pt2 square points
    size_pt2 = float(np.clip(60_000 / max(len(points), 1), 0.4, 8.0))
    ax.add_artist(_Splat(uv[order], colors[order], np.sqrt(size_pt2) * _DPI / 72.0 / 2.0))
    return uv[order]


def _meshes(ax, view: _View, scene: ReportScene, colors: list[np.ndarray]) -> np.ndarray:
    """Draw each primitive's surface, triangles farthest first, shaded by how they face the view."""
    polygons, depths, faces = [], [], []
    _, radius = _bounds(scene)
    for p, inliers, color in zip(scene.primitives, scene.inliers, colors):
        vertices, triangles = _subdivide(*primitive_mesh(p, inliers), radius / 12)
        corners = vertices[triangles]  # (T, 3, 3)
        uv, depth = view.project(corners.reshape(-1, 3))
        normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
        facing = np.abs(normals @ (view.forward if view.forward is not None else np.array([0.0, 0.0, -1.0])))
        polygons.append(uv.reshape(-1, 3, 2))
        depths.append(depth.reshape(-1, 3).mean(axis=1))
        faces.append(np.clip(color[None] * (0.55 + 0.45 * facing[:, None]), 0, 1))
    if not polygons:
        return np.zeros((0, 2))
    polygons, depths, faces = np.concatenate(polygons), np.concatenate(depths), np.concatenate(faces)
    order = np.argsort(-depths, kind="stable")
    # edges in the face colour: no seams between triangles, and a surface seen edge-on is still a line
    ax.add_collection(PolyCollection(polygons[order], facecolors=faces[order], edgecolors=faces[order],
                                     linewidths=0.4))
    return polygons.reshape(-1, 2)


def _subdivide(vertices: np.ndarray, triangles: np.ndarray, max_edge_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Triangles split in four until no edge is longer than ``max_edge_m`` (at most six times): small
    triangles are drawn in the right order, farthest first, where a large plane's would cover what is on it."""
    corners = vertices[triangles]  # (T, 3, 3)
    for _ in range(6):
        edges = np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2).max(axis=1)
        big = edges > max_edge_m
        if not big.any():
            break
        a, b, c = corners[big, 0], corners[big, 1], corners[big, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        split = np.concatenate([np.stack(t, axis=1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
        corners = np.concatenate([corners[~big], split])
    return corners.reshape(-1, 3), np.arange(3 * len(corners)).reshape(-1, 3)


def _figure(scene: ReportScene, heading: str):
    fig = Figure(figsize=_FIGURE_SIZE_IN, dpi=_DPI, layout="constrained")
    FigureCanvasAgg(fig)  # Agg, whatever backend pyplot would pick
    axes = fig.subplots(1, 2)
    title = f"{scene.title}: {heading}" if scene.title else heading
    fig.suptitle(title, fontsize=12)
    views = _views(scene)
    for ax, view in zip(axes, views):
        ax.set_title(view.title, fontsize=10)
        ax.set_aspect("equal", adjustable="datalim")
        if view.eye is None:
            ax.set_xlabel("x [m]")
            ax.set_ylabel("y [m]")
            ax.grid(True, color="0.92", linewidth=0.6)
            ax.set_axisbelow(True)
        else:
            ax.set_axis_off()
    return fig, axes, views


def _png(fig) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=_DPI, metadata={"Software": None})
    return buffer.getvalue()


def _empty(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="0.4")


def _draw(scene: ReportScene, heading: str, point_colors: np.ndarray | None, primitive_colors: list[np.ndarray],
          labels=None, marks=None, legend=None) -> bytes:
    """One image: points in ``point_colors`` (or each primitive's surface without a cloud), then
    ``marks(ax, view)`` (grasp points), then the ``labels(view)`` placed apart (see :func:`_place`)."""
    fig, axes, views = _figure(scene, heading)
    keep = subsample(len(scene.points), MAX_IMAGE_POINTS)
    for ax, view in zip(axes, views):
        scatter = scene.has_cloud and point_colors is not None
        if scatter:
            uv = _scatter(ax, view, scene.points[keep], point_colors[keep])
        else:
            uv = _meshes(ax, view, scene, primitive_colors)
        if len(uv) == 0:
            _empty(ax, "nothing to draw")
        _limits(ax, uv, robust=scatter)
        if marks is not None:
            marks(ax, view)
    key = axes[1].legend(handles=legend, loc="upper right", fontsize=8, framealpha=0.85) if legend else None
    if labels is not None:
        fig.draw_without_rendering()  # the layout and the axis limits, final: labels are placed in pixels
        renderer = fig.canvas.get_renderer()
        for ax, view in zip(axes, views):
            avoid = [key.get_window_extent(renderer)] if key is not None and ax is axes[1] else []
            _place(ax, renderer, labels(view), avoid)
    data = _png(fig)
    fig.clear()
    return data


# ------------------------------------------------------------------------------------------ colours
def _height_colors(points: np.ndarray) -> np.ndarray:
    from matplotlib import colormaps

    if len(points) == 0:
        return np.zeros((0, 3))
    z = points[:, 2]
    low, high = np.percentile(z, [1, 99])
    return colormaps["viridis"](np.clip((z - low) / max(high - low, 1e-9), 0, 1))[:, :3]


def _label_colors(labels: np.ndarray) -> np.ndarray:
    """A distinct colour per label (hues by the golden ratio), grey for -1."""
    unique, inverse = np.unique(labels, return_inverse=True)
    hues = (unique * 0.6180339887) % 1.0
    saturation = np.where(unique % 2 == 0, 0.75, 0.55)
    value = np.where(unique % 3 == 0, 0.80, 0.95)
    palette = hsv_to_rgb(np.column_stack([hues, saturation, value]))
    palette[unique < 0] = _GREY
    return palette[inverse.ravel()]


def _primitive_colors(scene: ReportScene) -> list[np.ndarray]:
    """Each primitive's type colour, a shade of its own so that neighbours of one type differ."""
    colors = []
    for k, p in enumerate(scene.primitives):
        base = np.array(to_rgb(TYPE_COLORS[p.type]))
        shade = 0.7 + 0.55 * ((k * 0.6180339887) % 1.0)
        colors.append(np.clip(base * shade, 0, 1) if shade <= 1 else base + (1 - base) * (shade - 1))
    return colors


def _owner_colors(scene: ReportScene, colors: list[np.ndarray], pale: set[int] = frozenset()) -> np.ndarray:
    palette = np.vstack([_CONTEXT, *colors]) if colors else _CONTEXT[None]
    for k in pale:
        palette[1 + k] = palette[1 + k] + (1 - palette[1 + k]) * 0.6
    return palette[scene.owner + 1]


# ------------------------------------------------------------------------------------------ labels
def _centroids(scene: ReportScene, view: _View, ids: set[str] | None = None) -> list[tuple[int, np.ndarray]]:
    """(index, image position) of the primitives' centroids (only ``ids`` if given), the largest first."""
    chosen = sorted((k for k, p in enumerate(scene.primitives) if ids is None or p.id in ids),
                    key=lambda k: -scene.primitives[k].inlier_count)
    if not chosen:
        return []
    uv, _ = view.project(np.array([scene.primitives[k].centroid for k in chosen], dtype=np.float64))
    return list(zip(chosen, uv))


def _candidates(height: float) -> np.ndarray:
    """(C, 2) offsets in pixels to try for a label: on its anchor, then rings around it, nearest first."""
    offsets = [np.zeros((1, 2))]
    for ring in range(1, _RINGS + 1):
        radius = ring * (height + 2.0)
        angle = np.linspace(0, 2 * np.pi, 8 + 4 * ring, endpoint=False) + np.pi / 2
        offsets.append(np.column_stack([radius * 1.6 * np.cos(angle), radius * np.sin(angle)]))
    return np.concatenate(offsets)


def _extents(box: Bbox) -> np.ndarray:
    return np.array([box.x0, box.y0, box.x1, box.y1])


def _place(ax, renderer, items: list[tuple[np.ndarray, str, str, float]], avoid: list[Bbox]) -> None:
    """Write each ``(anchor, text, edge colour, font size)`` at the nearest free spot around its anchor
    (in the order given; clear of ``avoid``, in pixels), with a thin line back to the anchor when it moved.

    Every spot of a label is tested against every box placed so far at once (a scene's hundreds of
    labels made that the report's slowest step, one Bbox at a time); boxes touching count as
    overlapping, as matplotlib's ``Bbox.overlaps`` has it.
    """
    placed = np.array([_extents(b) for b in avoid]).reshape(-1, 4)
    frame = _extents(ax.get_window_extent(renderer))
    to_data = ax.transData.inverted()
    leaders = []
    for anchor, text, color, size in items:
        at = ax.transData.transform(anchor)
        label = ax.text(anchor[0], anchor[1], text, fontsize=size, ha="center", va="center", clip_on=True, zorder=5,
                        bbox={"boxstyle": "round,pad=0.2", "facecolor": "white", "alpha": 0.85, "edgecolor": color,
                              "linewidth": 0.8})
        label.set_in_layout(False)
        extent = label.get_window_extent(renderer).padded(3.0)
        half = np.array([extent.width, extent.height]) / 2
        offsets = _candidates(extent.height)
        centres = at + offsets
        boxes = np.hstack([centres - half, centres + half])  # (C, 4): x0, y0, x1, y1
        inside = (boxes[:, :2] >= frame[:2]).all(axis=1) & (boxes[:, 2:] <= frame[2:]).all(axis=1)
        clash = ((boxes[:, None, 0] <= placed[None, :, 2]) & (placed[None, :, 0] <= boxes[:, None, 2])
                 & (boxes[:, None, 1] <= placed[None, :, 3]) & (placed[None, :, 1] <= boxes[:, None, 3])).any(axis=1)
        free = np.flatnonzero(inside & ~clash)
        choice = int(free[0]) if len(free) else 0  # crowded: on its anchor, over the others
        placed = np.vstack([placed, boxes[choice]])
        if choice:
            moved = to_data.transform(centres[choice])
            label.set_position(moved)
            leaders.append(([anchor[0], anchor[1]], moved, color))
    if leaders:
        ax.add_collection(LineCollection([[a, b] for a, b, _ in leaders], colors=[c for _, _, c in leaders],
                                         linewidths=0.6, zorder=4), autolim=False)


def _grasps(ax, view: _View, scene: ReportScene) -> None:
    if not scene.grasps:
        return
    positions = np.array([g.position for g in scene.grasps])
    uv, _ = view.project(positions)
    approaching = [g for g in scene.grasps if g.approach is not None]
    if approaching:  # one collection: a scene has thousands of grasp points
        ends = np.array([[g.position - _APPROACH_M * g.approach, g.position] for g in approaching])
        lines, _ = view.project(ends.reshape(-1, 3))
        ax.add_collection(LineCollection(lines.reshape(-1, 2, 2), colors="black", linewidths=1.0, zorder=6),
                          autolim=False)
    ax.scatter(uv[:, 0], uv[:, 1], c="black", s=14, zorder=7, linewidths=0)


def _type_legend(scene: ReportScene, other: str, grasps: bool = True) -> list:
    counts = {t: sum(p.type == t for p in scene.primitives) for t in TYPE_COLORS}
    handles = [Patch(color=TYPE_COLORS[t], label=f"{t} ({n})") for t, n in counts.items() if n]
    if scene.has_cloud:
        handles.append(Patch(color=_CONTEXT, label=other))
    if grasps and scene.grasps:
        handles.append(Line2D([], [], color="black", marker="o", linestyle="none", markersize=4,
                              label=f"grasp point ({len(scene.grasps)})"))
    return handles


# ------------------------------------------------------------------------------------------ the images
def cloud_image(scene: ReportScene) -> bytes:
    """PNG bytes: the points in their colour, or by height (viridis, low to high) without one."""
    if not scene.has_cloud:
        raise ValueError("the scene has no cloud to draw")
    colored = scene.colors is not None
    colors = np.asarray(scene.colors) if colored else _height_colors(scene.points)
    heading = f"the cloud, {len(scene.points):,} points" + ("" if colored else " (coloured by height)")
    return _draw(scene, heading, colors, [])


def segments_image(scene: ReportScene) -> bytes:
    """PNG bytes: each segment in its own colour, points in no segment (-1) grey."""
    if not scene.has_cloud or scene.labels is None:
        raise ValueError("the scene has no segment labels to draw")
    segments = int(len(np.unique(scene.labels[scene.labels >= 0])))
    return _draw(scene, f"{segments} segments (grey: in none)", _label_colors(scene.labels), [])


def primitives_image(scene: ReportScene) -> bytes:
    """PNG bytes: the primitives' inliers by type, their ids, and the grasp points."""
    colors = _primitive_colors(scene)

    def labels(view):
        return [(at, scene.primitives[k].id, TYPE_COLORS[scene.primitives[k].type], 7.0)
                for k, at in _centroids(scene, view)]

    def marks(ax, view):
        _grasps(ax, view, scene)

    point_colors = _owner_colors(scene, colors) if scene.has_cloud else None
    heading = f"{len(scene.primitives)} primitives" + ("" if scene.has_cloud else " (no cloud: their surfaces)")
    return _draw(scene, heading, point_colors, colors, labels, marks, _type_legend(scene, "in no primitive"))


def affordances_image(scene: ReportScene) -> bytes:
    """PNG bytes: each primitive's affordance hypotheses at its centroid, primitives without any paler."""
    colors = _primitive_colors(scene)
    tagged = {t.primitive_id for t in scene.tags}
    pale = {k for k, p in enumerate(scene.primitives) if p.id not in tagged}
    several = scene.several_rulesets

    def labels(view):
        items = []
        for k, at in _centroids(scene, view, tagged):
            p = scene.primitives[k]
            tags = scene.tags_of(p.id)
            lines = [t.label(several) for t in tags[:_MAX_TAG_LINES]]
            if len(tags) > _MAX_TAG_LINES:
                lines.append(f"+{len(tags) - _MAX_TAG_LINES} more")
            items.append((at, f"{p.id}: " + "\n".join(lines), TYPE_COLORS[p.type], 6.5))
        return items

    if scene.has_cloud:
        point_colors = _owner_colors(scene, colors, pale)
    else:
        point_colors = None
        colors = [c + (1 - c) * 0.6 if k in pale else c for k, c in enumerate(colors)]
    heading = f"{len(scene.tags)} affordance hypotheses on {len(tagged)} of {len(scene.primitives)} primitives"
    legend = _type_legend(scene, "in no primitive", grasps=False)
    return _draw(scene, heading, point_colors, colors, labels, None, legend)
