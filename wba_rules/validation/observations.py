"""One validation observation: what the robot did and what it measured, checked before it is stored."""

from __future__ import annotations

import datetime as dt
import math
import re
from dataclasses import dataclass, replace

import numpy as np

from wba_rules.errors import ObservationError
from wba_rules.validation.strategies import STRATEGIES

__all__ = ["Observation", "SOURCE_KINDS", "check_iri"]

_IRI = re.compile(r'^[A-Za-z][A-Za-z0-9+.-]*:[^\s<>"{}|^`\\]*$')
# Who ran the validation: the PROV agent's kind.
SOURCE_KINDS = ("robot", "simulator", "person")


@dataclass(frozen=True)
class Observation:
    """A reading of one validation strategy on one hypothesis.

    Attributes
    ----------
    strategy : str
        1a, 1b, 2a, 2b or 3 (:data:`~wba_rules.validation.strategies.STRATEGIES`).
    force_n : float, optional
        The resistance measured along the tested direction, in newtons; required by 1a to 2b.
    direction : (3,) tuple, optional
        The tested direction in the world frame (normalised when stored).
    applied_force_n : float, optional
        The magnitude of the force applied along that direction.
    displacement_m : float, optional
        For strategy 3: how far the primitive moved, perceived from the clouds before and after
        (for example its inliers' point-to-plane distance, or ICP).
    contact_point : (3,) tuple, optional
        Where the robot touched or grasped, world frame, metres.
    base_pose : (3,) tuple, optional
        Where the robot's base stood for it: x, y (world frame, metres) and yaw (radians about z).
        The OAC of a hypothesis it validates acts from there.
    duration_s : float, optional
        How long the action lasted.
    time : str, optional
        When it started, ISO 8601 (with a time zone); the time of recording by default.
    source : str
        ``KIND`` or ``KIND:NAME`` with KIND one of robot, simulator, person.
    """

    strategy: str
    force_n: float | None = None
    direction: tuple[float, float, float] | None = None
    applied_force_n: float | None = None
    displacement_m: float | None = None
    contact_point: tuple[float, float, float] | None = None
    base_pose: tuple[float, float, float] | None = None
    duration_s: float | None = None
    time: str | None = None
    source: str = "person"

    @property
    def source_kind(self) -> str:
        return self.source.split(":", 1)[0]

    @property
    def source_name(self) -> str:
        return self.source.split(":", 1)[1] if ":" in self.source else self.source_kind

    def checked(self, where: str = "observation") -> "Observation":
        """This observation with its direction normalised and its time filled in, or ObservationError."""
        if self.strategy not in STRATEGIES:
            raise ObservationError(f"unknown strategy {self.strategy!r}; expected one of {', '.join(STRATEGIES)}",
                                   source=where)
        moves = STRATEGIES[self.strategy].expects == "move"
        if not moves and self.force_n is None:
            raise ObservationError(f"strategy {self.strategy} reads a force: give the resistance measured (force_n)",
                                   source=where)
        if moves and self.displacement_m is None:
            raise ObservationError("strategy 3 reads a displacement: give how far the primitive moved "
                                   "(displacement_m)", source=where)
        for name in ("force_n", "applied_force_n", "displacement_m", "duration_s"):
            value = getattr(self, name)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) \
                    or not math.isfinite(float(value)):
                raise ObservationError(f"{name} must be a finite number, got {value!r}", source=where)
            if float(value) < 0:
                raise ObservationError(f"{name} must not be negative, got {float(value):g}", source=where)
        direction = _vector(self.direction, "direction", where)
        if direction is not None:
            norm = float(np.linalg.norm(direction))
            if norm == 0:
                raise ObservationError("direction must not be the zero vector", source=where)
            direction = tuple(float(v) for v in np.asarray(direction) / norm)
        contact = _vector(self.contact_point, "contact_point", where)
        base = _vector(self.base_pose, "base_pose", where, "X,Y,YAW")
        kind = self.source_kind
        if kind not in SOURCE_KINDS or (":" in self.source and not self.source_name.strip()):
            raise ObservationError(f"source must be KIND or KIND:NAME with KIND one of {', '.join(SOURCE_KINDS)}, "
                                   f"got {self.source!r}", source=where)
        time = self.time or dt.datetime.now(dt.timezone.utc).replace(microsecond=0).isoformat()
        try:
            parsed = dt.datetime.fromisoformat(time)
        except (TypeError, ValueError):
            raise ObservationError(f"time must be ISO 8601 (e.g. 2026-12-15T10:00:00+00:00), got {time!r}",
                                   source=where) from None
        if parsed.tzinfo is None:
            raise ObservationError(f"time must give its time zone (e.g. +00:00), got {time!r}", source=where)
        return replace(self, direction=direction, contact_point=contact, base_pose=base, time=parsed.isoformat(),
                       **{k: None if getattr(self, k) is None else float(getattr(self, k))
                          for k in ("force_n", "applied_force_n", "displacement_m", "duration_s")})

    def ended(self) -> str | None:
        """When the action ended: ``time`` plus ``duration_s``, or None without a duration."""
        if self.duration_s is None or self.time is None:
            return None
        return (dt.datetime.fromisoformat(self.time) + dt.timedelta(seconds=self.duration_s)).isoformat()


def _vector(value, name: str, where: str, form: str = "X,Y,Z") -> tuple[float, float, float] | None:
    if value is None:
        return None
    try:
        vector = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ObservationError(f"{name} must be three numbers {form}, got {value!r}", source=where) from None
    if vector.shape != (3,) or not np.isfinite(vector).all():
        raise ObservationError(f"{name} must be three finite numbers {form}, got {value!r}", source=where)
    return tuple(float(v) for v in vector)


def check_iri(text: str, what: str = "hypothesis") -> str:
    """``text`` if it is an absolute IRI that can be written between angle brackets, else ObservationError."""
    if not isinstance(text, str) or not _IRI.match(text):
        raise ObservationError(f"not an IRI: {text!r}", source=what)
    return text
