"""Perception: clouds to planes, cylinders and spheres (Algorithm 1 of the seed paper).

The names below are imported when first used (PEP 562): ``wba_rules.perception.params``, which the
command line reads to build its options, then does not import the extraction, SciPy and Open3D.
"""

from typing import TYPE_CHECKING

from wba_rules._lazy import lazy_module

if TYPE_CHECKING:
    from wba_rules.perception.extraction import Extraction, SkippedSegment, extract_primitives
    from wba_rules.perception.fitting import fit_cylinder, fit_plane, fit_sphere
    from wba_rules.perception.lccp import LCCPParams, lccp_segments
    from wba_rules.perception.noise import NoiseModel
    from wba_rules.perception.params import SHAPES, ExtractionParams
    from wba_rules.perception.primitive import MODEL_KEYS, PRIMITIVE_TYPES, GraspPoint, Primitive
    from wba_rules.perception.segmentation import Segmentation, segment_cloud, write_segments

_LAZY = {**dict.fromkeys(["Extraction", "SkippedSegment", "extract_primitives"], "extraction"),
         **dict.fromkeys(["fit_cylinder", "fit_plane", "fit_sphere"], "fitting"),
         **dict.fromkeys(["LCCPParams", "lccp_segments"], "lccp"), "NoiseModel": "noise",
         **dict.fromkeys(["SHAPES", "ExtractionParams"], "params"),
         **dict.fromkeys(["MODEL_KEYS", "PRIMITIVE_TYPES", "GraspPoint", "Primitive"], "primitive"),
         **dict.fromkeys(["Segmentation", "segment_cloud", "write_segments"], "segmentation")}

__all__ = ["Extraction", "SkippedSegment", "extract_primitives", "ExtractionParams", "SHAPES", "Primitive",
           "GraspPoint", "PRIMITIVE_TYPES", "MODEL_KEYS", "fit_plane", "fit_sphere", "fit_cylinder", "NoiseModel",
           "Segmentation", "segment_cloud", "write_segments", "LCCPParams", "lccp_segments"]

__getattr__, __dir__ = lazy_module(globals(), _LAZY)
