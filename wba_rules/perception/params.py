"""Parameters of primitive extraction, with their defaults in metres and the reasons for them."""

from __future__ import annotations

from dataclasses import dataclass

from wba_rules.errors import ParameterError
from wba_rules.params import Interval, OptionOrNumber, Options, Subset, check_params, param

__all__ = ["ExtractionParams", "SHAPES"]

SHAPES = ("plane", "cylinder", "sphere")

# Lengths from 0.1 mm, finer than any depth sensor that sees a room resolves, to 10 m. Grids
# are indexed by extent / length: a 1e-300 m voxel overflows that cast to int64, while from
# 0.1 mm it fits for any cloud the loader accepts (coordinates within 1e9 m).
_LENGTH_M = Interval(float, 1e-4, 10.0)
_COUNT = Interval(int, 1, None)


@dataclass(frozen=True)
class ExtractionParams:
    """Every tunable of :func:`wba_rules.perception.extract_primitives`.

    The defaults suit a Kinect-class RGB-D frame of a room or a table top seen from 0.5 to
    4 m: its depth noise is a few millimetres there, and the smallest parts a humanoid hand
    acts on (handles, mugs, rails) are 1-5 cm in radius.
    """

    voxel_size_m: float = param(0.005, _LENGTH_M, "edge of the voxel grid the cloud is averaged on "
                                "before fitting; sets the working resolution", "m")
    cells: str = param("noise", Options(("noise", "voxels")), "what Algorithm 1 works on: 'noise' averages the "
                       "voxels further where twice their noise exceeds voxel_size_m, on cells of the sensor's "
                       "geometry one to two sigma wide and as deep as a surface's slab along the rays "
                       "(wba_rules.perception.cells); 'voxels' keeps the voxel grid everywhere")
    normal_radius_m: float = param(0.02, _LENGTH_M, "radius of the neighbourhood for normal "
                                 "estimation; a point with fewer than 3 neighbours in it uses up to 10 within "
                                 "3x the radius, and with fewer still gets no normal and fits nothing", "m")
    normal_max_nn: int = param(30, Interval(int, 3, 1000), "most neighbours used for one normal", "points")
    noise: str = param("auto", OptionOrNumber(("none", "auto", "kinect"), Interval(float, 0.0, 0.5)),
                       "depth noise the thresholds follow (see wba_rules.perception.noise): 'none' keeps the fixed "
                       "thresholds, 'auto' estimates sigma(range) from the cloud, 'kinect' is the published quadratic "
                       "model, a number is a constant sigma in metres; the values used are recorded", "")
    segment_eps_m: float = param(0.02, _LENGTH_M, "neighbour distance of the euclidean clustering that "
                                 "splits the cloud into segments", "m")
    segmentation: str = param("euclidean", Options(("lccp", "euclidean", "none")), "how the cloud is cut into "
                              "the segments Algorithm 1 decomposes one by one: LCCP's locally convex parts (Stein "
                              "et al. 2014, the paper's), euclidean clusters (segment_eps_m), or one segment")
    lccp_voxel_m: float = param(0.0075, _LENGTH_M, "LCCP: edge of the voxels supervoxels are built on (PCL's "
                                "example default); raised to 1.5 point spacings where the points are sparser, "
                                "so that a surface's voxels touch", "m")
    lccp_seed_m: float = param(0.03, _LENGTH_M, "LCCP: spacing of the supervoxel seeds (PCL's example default), "
                               "at least twice lccp_voxel_m; scaled with it", "m")
    lccp_concavity_deg: float = param(10.0, Interval(float, 0.0, 180.0), "LCCP: a concave edge still joins two "
                                      "supervoxels whose normals differ by less than this (Stein et al.'s and "
                                      "PCL's 10)", "deg")
    origin: str = param("auto", Options(("auto", "floor", "sensor")), "where z = 0 is: 'floor' moves it onto "
                        "the floor when one is found (the lowest upward plane of 0.25 m^2 or more with almost no "
                        "point below it), 'sensor' keeps it at the sensor's height, 'auto' is floor unless the "
                        "frame came from a pose")
    tau_min: int = param(100, Interval(int, 3, None), "Algorithm 1's tau_min: a segment is decomposed "
                         "while more than this many of its working points (cells) remain unexplained; fewer valid "
                         "points in the whole cloud is an error", "points")
    tau_max: int = param(5_000_000, Interval(int, 4, None), "Algorithm 1's tau_max: a segment is decomposed "
                         "only while fewer than this many points remain (bounds the work on one "
                         "segment; larger ones are reported as skipped)", "points")
    distance_threshold_m: float = param(0.01, _LENGTH_M, "largest point-to-surface distance of an inlier", "m")
    normal_threshold_deg: float = param(25.0, Interval(float, 0.0, 90.0, closed="right"),
                                        "largest angle between a point's normal and the surface normal "
                                        "for an inlier", "deg")
    min_cylinder_radius_m: float = param(0.01, _LENGTH_M, "smallest cylinder radius accepted", "m")
    max_cylinder_radius_m: float = param(0.5, _LENGTH_M, "largest cylinder radius accepted; wider "
                                         "curved surfaces are better described as planes", "m")
    min_sphere_radius_m: float = param(0.02, _LENGTH_M, "smallest sphere radius accepted", "m")
    max_sphere_radius_m: float = param(0.5, _LENGTH_M, "largest sphere radius accepted", "m")
    min_inliers: int = param(50, _COUNT, "fewest inliers (working points: cells) for a model to be found, "
                             "and for one euclidean cluster of its inliers to become a primitive", "cells")
    hypotheses: int = param(200, Interval(int, 1, 100_000), "RANSAC hypotheses drawn and scored together, "
                            "per shape; a round draws batches until the stopping rule holds", "")
    search_confidence: float = param(0.99, Interval(float, 0.0, 1.0, closed="neither"), "a round stops once a "
                                     "shape as large as its best one would have been found with this probability "
                                     "(Schnabel et al. 2007), and comes back empty when no shape of min_inliers "
                                     "points was found at this confidence", "")
    max_hypotheses: int = param(20_000, Interval(int, 1, None), "most hypotheses per shape in one round, "
                                "whatever the stopping rule asks for", "")
    score_sample_size: int = param(1000, Interval(int, 10, None), "random points all hypotheses are first "
                                   "scored on; the best refine_top are rescored on ten times as many", "points")
    refine_top: int = param(3, Interval(int, 1, 100), "hypotheses per shape rescored on the wider "
                             "sample; only the winner across shapes is scored on every point", "")
    sample_radius_m: float = param(0.15, _LENGTH_M, "edge of the largest cell the companions of a sample's "
                                   "first point are drawn from (local sampling)", "m")
    sample_levels: int = param(4, Interval(int, 1, 12), "cell sizes companions are drawn from: "
                               "sample_radius_m, half that, and so on (the levels of an octree)", "")
    cluster_eps_m: float = param(0.02, _LENGTH_M, "neighbour distance of the euclidean clustering that "
                                 "splits one model's inliers into separate primitives", "m")
    area_cell_m: float = param(0.01, _LENGTH_M, "cell edge of the grid on which a primitive's "
                               "footprint area is counted", "m")
    curved_fit: str = param("debiased", Options(("auto", "orthogonal", "rays", "debiased")), "how a cylinder's or "
                            "sphere's final fit measures a point's error: as its distance to the surface "
                            "('orthogonal'), or along its ray from the sensor ('rays': a depth sensor's range error, "
                            "whose noise the orthogonal fit turns into a radius too small); 'auto' fits along the "
                            "rays a primitive most of whose working points are cells coarser than the voxels (where "
                            "the noise exceeds half a voxel), orthogonally the others; 'debiased' (the default) is "
                            "'auto' with the orthogonal fits less the bias that independent range noise of the noise "
                            "model gives them, fitted without the points they share with a plane they touch, where "
                            "the points show range noise (their squared distances grow with the cosine squared of "
                            "their rays' incidence, and their silhouette is sharp): on ray-cast clouds; on the real "
                            "frames tried, hardly anywhere")
    sphere_sampler: str = param("normals", Options(("normals", "four_points")),
                                "minimal sample of a sphere: two points with normals, or four points")
    shapes: str = param(",".join(SHAPES), Subset(SHAPES), "shapes RANSAC may fit")
    max_rounds: int = param(100, Interval(int, 1, 100_000), "most RANSAC rounds on one segment", "")

    def __post_init__(self) -> None:
        check_params(self)
        for low, high in (("min_cylinder_radius_m", "max_cylinder_radius_m"),
                          ("min_sphere_radius_m", "max_sphere_radius_m"), ("tau_min", "tau_max")):
            if getattr(self, low) >= getattr(self, high):
                raise ParameterError(f"The {low!r} parameter ({getattr(self, low)!r}) must be smaller than "
                                     f"{high!r} ({getattr(self, high)!r}).", source="ExtractionParams")
        if self.lccp_seed_m < 2 * self.lccp_voxel_m:
            raise ParameterError(f"The 'lccp_seed_m' parameter ({self.lccp_seed_m!r}) must be at least twice "
                                 f"'lccp_voxel_m' ({self.lccp_voxel_m!r}).", source="ExtractionParams")

    @property
    def shape_list(self) -> tuple[str, ...]:
        return tuple(s.strip() for s in self.shapes.split(","))
