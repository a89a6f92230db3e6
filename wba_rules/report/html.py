"""The report's interactive 3-D view: one self-contained HTML file (plotly, its JavaScript inline).

The page needs no network: plotly.js is written into it. It shows the cloud (subsampled to
:data:`MAX_HTML_POINTS`, in its RGB or in greys by height), each primitive's surface as a
``mesh3d`` in its type's colour (a plane: the convex hull of its inliers on it; a cylinder: a
tube of its radius between its ends; a sphere: a sphere; see
:func:`~wba_rules.report.scene.primitive_mesh`), each primitive's id at its centroid, and the
grasp points. Hovering a surface shows the primitive's type, dimensions and affordance
hypotheses with confidence, belief and status. Under the plot, a table lists the same for
every primitive, and the notes say what is missing (no cloud, inliers not found).
"""

from __future__ import annotations

import html
from typing import Any

import numpy as np

from wba_rules.report.scene import TYPE_COLORS, ReportScene, dimensions, primitive_mesh, subsample

__all__ = ["scene_figure", "scene_html", "MAX_HTML_POINTS", "PLOT_ID"]

MAX_HTML_POINTS = 60_000  # a WebGL scatter this size stays fluid in a browser
PLOT_ID = "wba-scene"
_OPACITY = 0.55
_APPROACH_M = 0.05


def _rgb_strings(colors: np.ndarray) -> list[str]:
    values = np.clip(np.round(np.asarray(colors) * 255), 0, 255).astype(int)
    return [f"rgb({r},{g},{b})" for r, g, b in values]


def _hover(scene: ReportScene, k: int) -> str:
    p = scene.primitives[k]
    lines = [f"<b>{html.escape(p.id)}</b> {p.type}", html.escape(dimensions(p)),
             f"{p.inlier_count} inliers, rms {1000 * p.rms:.1f} mm"]
    tags = scene.tags_of(p.id)
    several = scene.several_rulesets
    lines += [html.escape(_tag_text(t, several)) for t in tags] or ["no affordance hypotheses"]
    return "<br>".join(lines)


def _tag_text(tag, several: bool) -> str:
    belief = "" if tag.belief is None else f", belief {tag.belief:.2f}"
    status = f", {tag.status}" if tag.status else ""
    ruleset = f" [{tag.ruleset}]" if several and tag.ruleset else ""
    return f"{tag.affordance}: confidence {tag.confidence:.2f}{belief}{status}{ruleset}"


def _camera_eye(scene: ReportScene) -> dict[str, float]:
    """A 3/4 view from the sensor's side (plotly's eye is relative to the scene's centre and size)."""
    direction = np.array([0.0, -1.0])
    if scene.has_cloud:
        middle = np.median(scene.points[subsample(len(scene.points), 10_000), :2], axis=0)
    elif scene.primitives:
        middle = np.median(np.array([p.centroid for p in scene.primitives])[:, :2], axis=0)
    if scene.sensor is not None and (scene.has_cloud or scene.primitives):
        offset = scene.sensor[:2] - middle
        if np.linalg.norm(offset) > 1e-3:
            direction = offset / np.linalg.norm(offset)
    turn = np.radians(30.0)
    direction = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]]) @ direction
    return {"x": float(1.6 * direction[0]), "y": float(1.6 * direction[1]), "z": 1.1}


def _xyz(points: np.ndarray) -> dict[str, list]:
    return {"x": points[:, 0].tolist(), "y": points[:, 1].tolist(), "z": points[:, 2].tolist()}


def scene_figure(scene: ReportScene, max_points: int = MAX_HTML_POINTS) -> dict[str, Any]:
    """The plotly figure of the scene, as the dict ``plotly.graph_objects.Figure`` takes.

    Its ``data`` are the traces ``cloud`` (scatter3d, subsampled to ``max_points``), one ``mesh3d``
    per primitive (named ``"<id> <type>"``, its ``meta`` the id), ``ids`` (the labels, text at the
    centroids) and, when there are grasp points, ``grasp points`` and ``approach``. Plain lists,
    not plotly objects: plotly checks each of a cloud's colours one by one, seconds for a cloud.
    """
    data: list[dict[str, Any]] = []
    if scene.has_cloud:
        keep = subsample(len(scene.points), max_points)
        points = np.round(scene.points[keep], 4)  # a tenth of a millimetre: a third shorter a page
        if scene.colors is not None:
            marker = {"size": 1.5, "color": _rgb_strings(np.asarray(scene.colors)[keep])}
        else:
            # without RGB, greys by height: the primitives' surfaces keep the colours
            marker = {"size": 1.5, "color": points[:, 2].tolist(), "colorscale": [[0.0, "#c8c8c8"], [1.0, "#5a5a5a"]],
                      "showscale": False}
        data.append({"type": "scatter3d", "mode": "markers", **_xyz(points), "marker": marker, "hoverinfo": "skip",
                     "name": f"cloud ({len(keep):,} of {len(scene.points):,} points)"})
    for k, p in enumerate(scene.primitives):
        vertices, triangles = primitive_mesh(p, scene.inliers[k])
        data.append({"type": "mesh3d", **_xyz(vertices), "i": triangles[:, 0].tolist(),
                     "j": triangles[:, 1].tolist(), "k": triangles[:, 2].tolist(), "color": TYPE_COLORS[p.type],
                     "opacity": _OPACITY, "flatshading": True, "name": f"{p.id} {p.type}", "meta": p.id,
                     "legendgroup": p.id, "showlegend": True, "hovertext": _hover(scene, k), "hoverinfo": "text"})
    if scene.primitives:
        centroids = np.array([p.centroid for p in scene.primitives], dtype=np.float64)
        data.append({"type": "scatter3d", "mode": "text", **_xyz(centroids), "name": "ids",
                     "text": [p.id for p in scene.primitives], "textfont": {"size": 12, "color": "#111"},
                     "hovertext": [_hover(scene, k) for k in range(len(scene.primitives))], "hoverinfo": "text"})
    if scene.grasps:
        positions = np.array([g.position for g in scene.grasps])
        data.append({"type": "scatter3d", "mode": "markers", **_xyz(positions), "name": "grasp points",
                     "marker": {"size": 4, "color": "black"}, "hoverinfo": "text",
                     "hovertext": [f"grasp point on {html.escape(g.primitive_id)}" for g in scene.grasps]})
        segments = [np.vstack([g.position - _APPROACH_M * g.approach, g.position]) for g in scene.grasps
                    if g.approach is not None]
        if segments:
            x, y, z = ([v for s in segments for v in (*s[:, axis].tolist(), None)] for axis in range(3))
            data.append({"type": "scatter3d", "mode": "lines", "x": x, "y": y, "z": z, "name": "approach",
                         "line": {"color": "black", "width": 3}, "hoverinfo": "skip"})
    axis = {c: {"title": {"text": f"{c[0]} [m]"}} for c in ("xaxis", "yaxis", "zaxis")}
    layout = {"scene": {"aspectmode": "data", **axis,
                        "camera": {"eye": _camera_eye(scene), "up": {"x": 0, "y": 0, "z": 1}}},
              "margin": {"l": 0, "r": 0, "t": 0, "b": 0}, "height": 720, "legend": {"itemsizing": "constant"}}
    return {"data": data, "layout": layout}


def _table(scene: ReportScene) -> str:
    several = scene.several_rulesets
    rows = []
    for p in scene.primitives:
        tags = scene.tags_of(p.id)
        affordances = "<br>".join(html.escape(_tag_text(t, several)) for t in tags) or "&ndash;"
        rows.append(f'<tr id="primitive-{html.escape(p.id)}"><td class="id">{html.escape(p.id)}</td>'
                    f'<td><span class="swatch" style="background:{TYPE_COLORS[p.type]}"></span>{p.type}</td>'
                    f"<td>{html.escape(dimensions(p))}</td><td>{p.inlier_count}</td><td>{affordances}</td></tr>")
    return ('<table id="primitives"><thead><tr><th>id</th><th>type</th><th>dimensions</th><th>inliers</th>'
            "<th>affordance hypotheses</th></tr></thead><tbody>" + "".join(rows) + "</tbody></table>")


_STYLE = """
body { font-family: system-ui, sans-serif; margin: 1em 2em; color: #222; }
h1 { font-size: 1.3em; }
.notes { color: #8a4b00; }
table { border-collapse: collapse; margin-top: 1em; font-size: 0.9em; }
th, td { border-bottom: 1px solid #ddd; padding: 0.25em 0.8em; text-align: left; vertical-align: top; }
td.id { font-family: monospace; font-weight: bold; }
.swatch { display: inline-block; width: 0.8em; height: 0.8em; margin-right: 0.4em; border-radius: 2px; }
"""


def scene_html(scene: ReportScene, max_points: int = MAX_HTML_POINTS) -> str:
    """The whole page: the plot (plotly.js inline, no network needed), the notes and the table of primitives."""
    import plotly.io

    plot = plotly.io.to_html(scene_figure(scene, max_points), validate=False, full_html=False,
                             include_plotlyjs=True, div_id=PLOT_ID, config={"displaylogo": False, "responsive": True})
    title = html.escape(scene.title or "wba-rules scene")
    notes = "".join(f'<p class="notes">{html.escape(n)}</p>' for n in scene.notes)
    return (f'<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n<title>{title}</title>\n'
            f"<style>{_STYLE}</style>\n</head>\n<body>\n<h1>{title}</h1>\n{notes}\n{plot}\n"
            f"<h2>Primitives</h2>\n{_table(scene)}\n</body>\n</html>\n")
