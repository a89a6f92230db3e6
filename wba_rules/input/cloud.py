"""The point cloud as the rest of the library sees it."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from wba_rules.input.quantisation import depth_step

__all__ = ["Cloud"]


def _frozen(array: np.ndarray | None) -> np.ndarray | None:
    if array is not None:
        array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Cloud:
    """Valid points of one scan, in metres, with the map back to the file.

    Attributes
    ----------
    points : (N, 3) float64 array
        Finite points in metres, in the cloud's own frame (the sensor frame for raw scans).
    colors : (N, 3) float64 array in [0, 1], or None
    source_indices : (N,) int64 array
        Index of each point in the file's point order. For an organized cloud of width W it
        is the pixel ``row * W + col``, so results can be drawn back onto the image.
    source : str
        The path the cloud was read from.
    n_source_points : int
        Points in the file, invalid ones included.
    width, height : int or None
        The image shape of an organized cloud, else None.
    sensor_origin_m : (3,) float64 array
        The sensor position in the cloud's frame (the PCD ``VIEWPOINT``; zero otherwise).
    input_units : str
        The unit the file was read in before conversion to metres.
    """

    points: np.ndarray
    colors: np.ndarray | None
    source_indices: np.ndarray
    source: str
    n_source_points: int
    width: int | None = None
    height: int | None = None
    sensor_origin_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    input_units: str = "m"

    def __post_init__(self) -> None:
        _frozen(self.points)
        _frozen(self.colors)
        _frozen(self.source_indices)
        _frozen(self.sensor_origin_m)

    def __len__(self) -> int:
        return len(self.points)

    @cached_property
    def depth_step(self) -> float:
        """q of the depth quantisation step(z) = q z^2 in the points' z (the sensor's depths in a camera
        frame), 0 when they are not so quantised (:func:`~wba_rules.input.quantisation.depth_step`).
        Computed once: the world frame and the noise model both ask."""
        return depth_step(self.points[:, 2])
