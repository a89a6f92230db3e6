"""A storyboard of the clear-path run, in the spirit of the seed paper's Fig. 8: one row per step.

Each row shows, left to right:
- **perception**: the cloud seen before the step, from above, with the corridor, in red the
  primitive chosen, and in purple the base pose the robot probed from (a circle, a line along its
  heading) and the contact;
- **validation**: the force read against the rule's threshold, with the decision;
- **after**: the cloud seen next, from above.

The last row is the final perception. Drawn with Pillow (no display, no GPU).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["write_storyboard"]

_PANEL = (360, 300)
_BOUNDS = ((-0.5, 4.5), (-1.8, 1.8))  # x (toward the goal), y: metres
_BASE = (140, 40, 200)  # the base pose of a probe, and its line to the contact


def _top_view(draw, origin, points: np.ndarray, chosen: np.ndarray | None, half_width: float,
              step: dict[str, Any] | None = None) -> None:
    (x0, x1), (y0, y1) = _BOUNDS
    w, h = _PANEL

    def pixel(x, y):
        return origin[0] + (y1 - y) / (y1 - y0) * w, origin[1] + h - (x - x0) / (x1 - x0) * h

    for x, y, z in points[points[:, 2] > 0.03][::2]:
        draw.point(pixel(x, y), fill=(120, 120, 120))
    for y in (-half_width, half_width):
        draw.line([pixel(0.0, y), pixel(4.0, y)], fill=(60, 120, 220), width=1)
    if chosen is not None:
        for x, y, _ in chosen[:: max(1, len(chosen) // 2000)]:
            px, py = pixel(x, y)
            draw.ellipse([px - 1, py - 1, px + 1, py + 1], fill=(220, 40, 40))
    if step is not None and step.get("base_pose"):  # where the robot stood for the probe, facing its heading
        x, y, yaw = step["base_pose"]
        bx, by = pixel(x, y)
        hx, hy = pixel(x + 0.25 * np.cos(yaw), y + 0.25 * np.sin(yaw))
        draw.ellipse([bx - 6, by - 6, bx + 6, by + 6], outline=_BASE, width=2)
        draw.line([(bx, by), (hx, hy)], fill=_BASE, width=2)
        cx, cy = pixel(*step["contact"][:2])
        draw.line([(bx, by), (cx, cy)], fill=_BASE, width=1)
        draw.rectangle([cx - 2, cy - 2, cx + 2, cy + 2], fill=_BASE)
    sx, sy = pixel(0.0, 0.0)
    draw.polygon([(sx, sy - 8), (sx - 6, sy + 6), (sx + 6, sy + 6)], fill=(30, 160, 60))  # the robot
    gx, gy = pixel(4.0, 0.0)
    draw.rectangle([gx - 5, gy - 5, gx + 5, gy + 5], outline=(30, 160, 60), width=2)  # the goal


def write_storyboard(log: dict[str, Any], path: str | Path, half_width_m: float = 0.5) -> None:
    """Write the PNG storyboard of a ``run_clear_path(..., keep_frames=True)`` log to ``path``."""
    from PIL import Image, ImageDraw

    from wba_rules.files import write_bytes_safely

    frames, steps = log["frames"], log["steps"]
    rows = len(steps) + 1
    w, h = _PANEL
    image = Image.new("RGB", (3 * w + 40, rows * (h + 30) + 10), "white")
    draw = ImageDraw.Draw(image)
    for k in range(rows):
        top = 10 + k * (h + 30)
        frame = frames[min(k, len(frames) - 1)]
        if k < len(steps):
            step = steps[k]
            draw.text((10, top - 2), f"step {k + 1}: {step['affordance']} {step['primitive']} by {step['strategy']}",
                      fill="black")
            _top_view(draw, (10, top + 12), frame["points"], frame["chosen"], half_width_m, step)
            # the force against the threshold
            left, base = w + 30, top + 12 + h - 20
            force, threshold = step["force_n"] or 0.0, step["threshold_n"]
            scale = (h - 60) / max(force, threshold, 1e-9) / 1.1
            draw.rectangle([left + 40, base - force * scale, left + 100, base], fill=(220, 140, 40))
            draw.line([left + 20, base - threshold * scale, left + 140, base - threshold * scale], fill="black",
                      width=2)
            draw.text((left + 150, base - threshold * scale - 6), f"threshold {threshold:.0f} N", fill="black")
            draw.text((left + 40, base + 4), f"read {force:.1f} N", fill="black")
            verdict = step["decision"] + (", executed" if step["executed"] else "")
            draw.text((left + 20, top + 16), f"belief {step['belief_before']:.2f} -> {step['belief_after']:.2f}",
                      fill="black")
            draw.text((left + 20, top + 32), verdict, fill=(20, 120, 20) if step["executed"] else (160, 30, 30))
            after = frames[min(k + 1, len(frames) - 1)]
            _top_view(draw, (2 * w + 30, top + 12), after["points"], None, half_width_m)
        else:
            outcome = "the path is clear" if log["path_clear"] else \
                "blocked by a fixed obstacle" if log.get("blocked_by_fixed") else "stopped"
            draw.text((10, top - 2), f"final perception: {outcome}", fill="black")
            _top_view(draw, (10, top + 12), frame["points"], None, half_width_m)
    import io

    buffer = io.BytesIO()
    image.save(buffer, format="PNG")
    write_bytes_safely(path, buffer.getvalue())
