"""The report's points, splatted into the pixels of their panel (wba_rules.report.images._Splat).

The axes fill a 200 x 100 pixel figure and their limits are its pixels, so a point at (x, y) belongs in
column floor(x) and row 99 - floor(y) from the top: the expected pixels come from that, not from the code.
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from wba_rules.report.images import _Splat, _scatter, _View

WHITE = (255, 255, 255)


def _axes():
    fig = Figure(figsize=(2.0, 1.0), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_axis_off()
    ax.set_xlim(0, 200)
    ax.set_ylim(0, 100)
    return fig, ax


def _pixels(fig) -> np.ndarray:
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[:, :, :3]


def test_each_point_is_drawn_in_its_own_pixel_and_nowhere_else():
    fig, ax = _axes()
    uv = np.array([[50.5, 20.5], [10.2, 90.9], [199.5, 0.5]])
    colors = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    ax.add_artist(_Splat(uv, colors, 0.4))
    image = _pixels(fig)
    assert image.shape == (100, 200, 3)
    expected = {(79, 50): (255, 0, 0), (9, 10): (0, 0, 255), (99, 199): (0, 255, 0)}
    for (row, col), rgb in expected.items():
        assert tuple(image[row, col]) == rgb
    painted = {tuple(rc) for rc in np.argwhere((image != 255).any(axis=2))}
    assert painted == set(expected)


def test_a_disc_covers_the_pixels_within_its_radius_and_points_outside_the_axes_are_left_out():
    fig, ax = _axes()
    ax.add_artist(_Splat(np.array([[100.5, 50.5], [250.0, 50.0], [np.nan, 3.0]]), np.zeros((3, 3)), 2.0))
    image = _pixels(fig)
    painted = {tuple(rc) for rc in np.argwhere((image != 255).any(axis=2))}
    # the centre pixel is row 49, column 100; a radius of 2 takes the 13 pixels at most 2 away
    assert painted == {(49 + dr, 100 + dc) for dr in range(-2, 3) for dc in range(-2, 3) if dr * dr + dc * dc <= 4}


def test_where_points_fall_on_one_pixel_the_nearest_is_drawn():
    fig, ax = _axes()
    view = _View("top view")  # looking down: the higher point is the nearer
    points = np.array([[30.5, 40.5, 0.0], [30.5, 40.5, 1.0], [30.7, 40.2, 0.5], [120.5, 60.5, 0.0]])
    colors = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    uv = _scatter(ax, view, points, colors)
    ax.set_xlim(0, 200)  # _scatter leaves the limits to the caller
    ax.set_ylim(0, 100)
    image = _pixels(fig)
    assert tuple(image[59, 30]) == (0, 255, 0)  # z = 1 over z = 0.5 and z = 0
    assert tuple(image[39, 120]) == (255, 0, 0)
    assert len(uv) == 4
