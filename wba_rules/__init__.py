"""wba-rules: whole-body affordances from point clouds.

The data flow, one subpackage each: :mod:`wba_rules.input` (files to clouds in a z-up world
frame) -> :mod:`wba_rules.perception` (planes, cylinders, spheres) -> :mod:`wba_rules.kb`
(OWL facts, SPARQL) -> :mod:`wba_rules.rules` (rulesets, hypotheses) -> :mod:`wba_rules.validation`
(observations, beliefs) -> OACs. The command line ``wba`` is a thin layer over these.
"""

from typing import TYPE_CHECKING

from wba_rules._lazy import lazy_module
from wba_rules.errors import (CloudError, CloudNotFoundError, DegenerateGeometryError, FormatError, FrameError,
                              FrameWarning, KnowledgeBaseError, ObservationError, OutputError, ParameterError,
                              PlausibilityWarning,
                              QueryError, QuerySyntaxError, RulesetError, SearchCapWarning, UnitsWarning,
                              UnsupportedQueryError, WbaError, WbaWarning)

if TYPE_CHECKING:
    from wba_rules.input import Cloud, WorldFrame, load_cloud, load_pose, world_frame
    from wba_rules.perception import Extraction, ExtractionParams, Primitive, extract_primitives
    from wba_rules.perception.records import read_primitives, write_primitives

# The rest of the API is imported when first used: `import wba_rules` alone (the pytest plugin every pytest run of
# an environment with wba-rules installed loads, a script that wants the errors) does not pay for the extraction
# and Open3D (PEP 562).
_LAZY = {**dict.fromkeys(["Cloud", "WorldFrame", "load_cloud", "load_pose", "world_frame"], "wba_rules.input"),
         **dict.fromkeys(["Extraction", "ExtractionParams", "Primitive", "extract_primitives"], "wba_rules.perception"),
         **dict.fromkeys(["read_primitives", "write_primitives"], "wba_rules.perception.records")}


# also the subpackages: `wba_rules.perception` without importing it first
__getattr__, __dir__ = lazy_module(globals(), _LAZY)


__version__ = "0.1.0"

__all__ = ["__version__", "Cloud", "WorldFrame", "load_cloud", "load_pose", "world_frame", "Extraction",
           "ExtractionParams", "Primitive", "extract_primitives", "read_primitives", "write_primitives",
           "WbaError", "WbaWarning", "UnitsWarning", "CloudError", "CloudNotFoundError", "ParameterError",
           "FrameError", "DegenerateGeometryError", "FormatError", "KnowledgeBaseError", "QueryError", "RulesetError",
           "OutputError", "PlausibilityWarning", "SearchCapWarning", "FrameWarning", "QuerySyntaxError",
           "UnsupportedQueryError", "ObservationError"]
