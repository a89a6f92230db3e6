"""The points a cylinder or sphere shares with a plane it touches, left out of its fit.

A pipe lying on the floor or against a box, a ball resting on a table: along the line where
the curved surface meets the plane the two are tangent, so points of the plane there lie on
the curved surface within the noise, and their normals agree with it. RANSAC gives them to
whichever round comes first, and the inlier test cannot tell them apart. They sit at the edge
of the curved surface's visible arc, where a few points move a radius most: in a ray-cast room
in 10 mm of noise a 5.4 cm pipe against a box took 28 points of the box front and 10 of the
floor with its 1,053, and its orthogonal fit came 5.50 cm, against 5.13 cm from its own points.

A member of a curved primitive is *shared* when it lies within the inlier distance of the
surface of a plane primitive it touches, and is linked to a point of that plane (within the
clustering's link distance) through members that lie on that surface too: the band along a
contact line can be wider than one link. The shared points stay members (they are on the
primitive too); the model is fitted to the others, as long as they are at least half of the
members. :func:`~wba_rules.perception.extraction.extract_primitives` does this for the debiased
fits (``curved_fit="debiased"``), whose bias model is range noise alone.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from wba_rules._columns import column_max, column_min, take_rows
from wba_rules.perception.cells import link_m
from wba_rules.perception.merging import Piece
from wba_rules.perception.params import ExtractionParams
from wba_rules.perception.ransac import inlier_distance, residuals_of

__all__ = ["fitted_members"]

# The members left to fit must be at least this share of them; else all are fitted.
_MIN_OWN_SHARE = 0.5


def fitted_members(pieces: list[Piece], points: np.ndarray, params: ExtractionParams,
                   tolerance: np.ndarray | None = None, level: np.ndarray | None = None,
                   wanted: list[bool] | None = None) -> list[np.ndarray]:
    """For each piece, the members its model is fitted to: a plane's all of them; a cylinder's or sphere's
    those it does not share with a plane it touches (see the module). ``tolerance`` is each working point's
    inlier distance (the fixed threshold if None), ``level`` its cell's size; ``wanted`` says which curved
    pieces to look at (all by default), the others keep all their members."""
    planes = [k for k, piece in enumerate(pieces) if piece.model.shape == "plane"]
    curved = [k for k, piece in enumerate(pieces) if piece.model.shape != "plane" and (wanted is None or wanted[k])]
    result = [piece.members for piece in pieces]
    if not planes or not curved:
        return result
    plane_points = np.concatenate([pieces[k].members for k in planes])
    plane_of = np.concatenate([np.full(len(pieces[k].members), k) for k in planes])
    # only the plane points within a link of the curved pieces' bounding box can touch them
    near = take_rows(points, np.concatenate([pieces[k].members for k in curved]))
    margin = float(np.max(link_m(params.cluster_eps_m, None if level is None else level)))
    on_planes = take_rows(points, plane_points)
    inside = np.all((on_planes >= column_min(near) - margin) & (on_planes <= column_max(near) + margin), axis=1)
    plane_points, plane_of = plane_points[inside], plane_of[inside]
    if not len(plane_points):
        return result
    tree = cKDTree(take_rows(on_planes, inside), balanced_tree=False)
    for k in curved:
        members = pieces[k].members
        shared = _shared(members, points, tree, plane_of, pieces, params, tolerance, level)
        if (~shared).sum() >= _MIN_OWN_SHARE * len(members):
            result[k] = members[~shared]
    return result


def _shared(members: np.ndarray, points: np.ndarray, tree: cKDTree, plane_of: np.ndarray, pieces: list[Piece],
            params: ExtractionParams, tolerance: np.ndarray | None, level: np.ndarray | None) -> np.ndarray:
    """Which ``members`` lie on the surface of a plane piece they touch: within its inlier distance, and
    linked to one of its points through such members (a band along the contact line is wider than a link)."""
    reach = np.broadcast_to(link_m(params.cluster_eps_m, None if level is None else level[members]), members.shape)
    limit = np.broadcast_to(inlier_distance(params, None if tolerance is None else take_rows(tolerance, members)),
                            members.shape)
    gap, nearest = tree.query(take_rows(points, members), distance_upper_bound=float(reach.max()), workers=-1)
    touching = np.isfinite(gap) & (gap <= reach)
    shared = np.zeros(len(members), dtype=bool)
    if not touching.any():
        return shared
    own = cKDTree(take_rows(points, members), balanced_tree=False)
    pairs = own.query_pairs(float(reach.max()), output_type="ndarray")
    pairs = pairs[np.linalg.norm(points[members[pairs[:, 0]]] - points[members[pairs[:, 1]]], axis=1)
                  <= np.minimum(reach[pairs[:, 0]], reach[pairs[:, 1]])]
    for plane in np.unique(plane_of[nearest[touching]]):
        distance, _ = residuals_of(pieces[int(plane)].model, take_rows(points, members), np.zeros((len(members), 3)))
        on = distance[0] <= limit
        seeds = on & touching & (plane_of[np.minimum(nearest, len(plane_of) - 1)] == plane)
        if not seeds.any():
            continue
        # the members on the plane's surface linked to a seed through members on it
        both = on[pairs[:, 0]] & on[pairs[:, 1]]
        graph = coo_matrix((np.ones(int(both.sum())), (pairs[both, 0], pairs[both, 1])),
                           shape=(len(members), len(members)))
        _, component = connected_components(graph, directed=False)
        shared |= on & np.isin(component, np.unique(component[seeds]))
    return shared
