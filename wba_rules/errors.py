"""One exception root for the library, with one subclass per area.

Each error carries what it concerns (a file, a parameter) and its ``str()`` is the single
line the command line prints. Subclasses also inherit the matching builtin, so callers that
already catch ``ValueError`` or ``FileNotFoundError`` keep working.
"""

from __future__ import annotations

__all__ = [
    "WbaError",
    "WbaWarning",
    "UnitsWarning",
    "PlausibilityWarning",
    "SearchCapWarning",
    "FrameWarning",
    "CloudError",
    "CloudNotFoundError",
    "ParameterError",
    "FrameError",
    "DegenerateGeometryError",
    "FormatError",
    "KnowledgeBaseError",
    "OutputError",
    "QueryError",
    "QuerySyntaxError",
    "UnsupportedQueryError",
    "RulesetError",
    "ObservationError",
    "RegistrationError",
    "ReachError",
    "RobotModelError",
    "ReachMapError",
    "PlacementError",
]


class WbaError(Exception):
    """Root of every error raised on purpose by wba-rules.

    Parameters
    ----------
    message : str
        What is wrong, in one line.
    source : str, optional
        The file, parameter or record the error concerns; it prefixes the message.
    """

    def __init__(self, message: str, *, source: str | None = None) -> None:
        self.message = message
        self.source = source
        super().__init__(f"{source}: {message}" if source else message)


class WbaWarning(UserWarning):
    """Root of the warnings wba-rules emits."""


class UnitsWarning(WbaWarning):
    """The data look as if they were read in the wrong unit."""


class FrameWarning(WbaWarning):
    """``--up auto`` is unsure of up: another direction comes close, or the chosen plane faces the sensor."""


class SearchCapWarning(WbaWarning):
    """A RANSAC round stopped at ``max_hypotheses`` before its stopping rule held: a shape may have been missed."""


class PlausibilityWarning(WbaWarning):
    """A ruleset value outside its plausible range: often a unit slip, sometimes a real robot.

    The message is ``file:line:col: key.path: ...``; ``plausible: false`` on the value silences it.
    """


class CloudError(WbaError, ValueError):
    """A point cloud that cannot be read or used: broken file, no valid points, too few."""


class CloudNotFoundError(CloudError, FileNotFoundError):
    """The cloud file does not exist."""


class ParameterError(WbaError, ValueError):
    """A parameter value outside its declared constraint (the source is its name)."""


class FrameError(WbaError, ValueError):
    """An up vector or sensor pose that does not define a world frame."""


class DegenerateGeometryError(WbaError, ValueError):
    """Points that define no surface: too few, coincident, or all on one line."""


class FormatError(WbaError, ValueError):
    """A wba-rules data file (e.g. primitives JSON) that is malformed or of a newer version."""


class KnowledgeBaseError(WbaError, ValueError):
    """A knowledge base that cannot be opened or written: not a KB, a newer format, locked."""


class OutputError(WbaError, OSError):
    """An output path that cannot be written: no such folder, a directory, no permission, disk full."""


class QueryError(WbaError, ValueError):
    """A malformed SPARQL query or update (the message gives line and column), or an unknown prefix."""


class QuerySyntaxError(QueryError):
    """A query or update that is not SPARQL 1.1 (syntax, or a static error such as a reused variable)."""


class UnsupportedQueryError(QueryError):
    """Valid SPARQL that this store does not run by design (named graphs, SERVICE, LOAD in the embedded KB)."""


class RulesetError(WbaError, ValueError):
    """A ruleset that does not lint: ``problems`` lists every ``file:line:col: key: message``."""

    def __init__(self, problems: list[str]) -> None:
        self.problems = list(problems)
        extra = f" (and {len(problems) - 1} more problems)" if len(problems) > 1 else ""
        super().__init__(problems[0] + extra)


class ObservationError(WbaError, ValueError):
    """A validation observation that cannot be recorded: an unknown hypothesis, a reading that is not a
    finite number, a negative duration, or a strategy that does not test the hypothesis' affordance."""


class RegistrationError(WbaError, ValueError):
    """Frames that cannot be registered into one cloud: a pair with too little overlap or an implausible motion
    (named by its frame indices), or a trajectory that does not match the frames."""


class ReachError(WbaError, ValueError):
    """Root of the reachability errors (:mod:`wba_rules.reach`)."""


class RobotModelError(ReachError):
    """A URDF that does not parse, a link that is not in it (naming the near ones), or a base that is not an
    ancestor of the end effector; the source is the URDF file."""


class ReachMapError(ReachError):
    """A reachability map file that cannot be used: not a map, a newer format, or built for another URDF
    (refused by its sha256)."""


class PlacementError(ReachError):
    """A grasp point no base pose reaches (the message says how far it is from the reachable set), or whose
    every reaching base pose collides with the scene."""
