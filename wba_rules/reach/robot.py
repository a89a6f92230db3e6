"""A robot's arm as a kinematic chain of its URDF: forward kinematics and inverse kinematics through Pinocchio.

:func:`load_robot` reads a URDF (a file or its text), picks the chain from a base link to an end
effector link and locks every other joint at its zero position (clipped to its limits), which is
the pose the other arm and the head keep while this one moves. Defaults: the base is the URDF's
root link; the end effector is the tip of the longest chain below the base (the most movable
joints; a tie goes to the tip written first in the file).

Frames. The root link is the robot's *floor frame*: it stands on the floor (z = 0, z up) and
moves with the robot, so a base pose on the floor is a pose of the root link. Positions of the
end effector are given in the base link's frame; :attr:`RobotChain.floor_from_base` is the
base's fixed pose in the floor frame. The end effector's *approach axis* is a unit vector in its
own frame (+z unless told otherwise): the direction the hand moves in to take hold.

Pinocchio builds the model and solves the inverse kinematics; :meth:`RobotChain.forward_batch`
evaluates many configurations at once in numpy from the joint placements and axes Pinocchio
gives (the capability maps sample hundreds of thousands), and agrees with Pinocchio to 1e-12 m.
"""

from __future__ import annotations

import difflib
import hashlib
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wba_rules.errors import RobotModelError

__all__ = ["SHIPPED_URDF", "Footprint", "RobotChain", "IkResult", "load_robot", "read_urdf", "check_urdf",
           "urdf_sha256"]

SHIPPED_ROBOTS_DIR = Path(__file__).resolve().parent / "robots"  # a ruleset's body.model may name one by its stem
SHIPPED_URDF = SHIPPED_ROBOTS_DIR / "armar3_upper_body.urdf"
"""wba-rules' ARMAR-III-like humanoid upper body (docs/guide/reach.md lists its dimensions)."""

_MOVABLE = ("revolute", "continuous", "prismatic")
_STALL_ITERATIONS = 20
_KNOWN_TYPES = (*_MOVABLE, "fixed", "floating", "planar")


def urdf_sha256(text: str) -> str:
    """The sha256 of a URDF's text (UTF-8): the key a reachability map is built and checked with."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def read_urdf(urdf: str | Path) -> tuple[str, str]:
    """A URDF's text and the name errors give it: a path (``str`` or ``Path``), or the XML text itself.

    A ``str`` that starts with ``<`` (after blanks) is the text; anything else is a path.
    RobotModelError when the file cannot be read.
    """
    if isinstance(urdf, str) and urdf.lstrip().startswith("<"):
        return urdf, "<URDF text>"
    path = Path(urdf)
    try:
        return path.read_text(encoding="utf-8"), str(urdf)
    except FileNotFoundError:
        raise RobotModelError("no such URDF file", source=str(urdf)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotModelError(f"cannot read the URDF: {getattr(exc, 'strerror', None) or exc}",
                              source=str(urdf)) from None


def check_urdf(urdf: str | Path) -> None:
    """RobotModelError (naming the file) unless ``urdf`` reads and is a tree of links and joints.

    The checks :func:`load_robot` makes before it builds anything: a command calls it first, so
    that a broken URDF is reported as such, not as a map built for another URDF.
    """
    _parse_tree(*read_urdf(urdf))


@dataclass(frozen=True)
class Footprint:
    """The outline of the robot's base on the floor, in its floor frame (metres).

    Attributes
    ----------
    shape : {"circle", "rectangle"}
    radius_m : float
        Circle only.
    length_m, width_m : float
        Rectangle only: its sides along its own x and y.
    center : (x, y)
        Where the outline's centre is in the floor frame.
    yaw : float
        Rectangle only: its x side's angle from the floor frame's x axis, radians.
    """

    shape: str
    radius_m: float = 0.0
    length_m: float = 0.0
    width_m: float = 0.0
    center: tuple[float, float] = (0.0, 0.0)
    yaw: float = 0.0

    def __post_init__(self) -> None:
        if self.shape not in ("circle", "rectangle"):
            raise ValueError(f"footprint shape must be 'circle' or 'rectangle', got {self.shape!r}")

    def to_dict(self) -> dict:
        if self.shape == "circle":
            return {"shape": "circle", "radius_m": self.radius_m, "center": list(self.center)}
        return {"shape": "rectangle", "length_m": self.length_m, "width_m": self.width_m,
                "center": list(self.center), "yaw": self.yaw}

    @classmethod
    def from_dict(cls, data: dict) -> "Footprint":
        return cls(shape=data["shape"], radius_m=float(data.get("radius_m", 0.0)),
                   length_m=float(data.get("length_m", 0.0)), width_m=float(data.get("width_m", 0.0)),
                   center=tuple(float(c) for c in data.get("center", (0.0, 0.0))), yaw=float(data.get("yaw", 0.0)))

    def describe(self) -> str:
        if self.shape == "circle":
            return f"circle of radius {self.radius_m:.3g} m"
        return f"rectangle {self.length_m:.3g} x {self.width_m:.3g} m"


@dataclass(frozen=True)
class IkResult:
    """What :meth:`RobotChain.solve_ik` found.

    Attributes
    ----------
    joints : (dof,) float64 array
        The chain's joint values (radians, metres for prismatic joints), within their limits.
    position_error_m : float
        Distance from the end effector to the target position.
    approach_error_deg : float
        Angle between the end effector's approach axis and the target approach (0 without one).
    iterations : int
    converged : bool
        Both errors within the tolerances asked for.
    """

    joints: np.ndarray
    position_error_m: float
    approach_error_deg: float
    iterations: int
    converged: bool


# --- the URDF's tree ------------------------------------------------------------------------------------------

def _floats(text: str | None, count: int, default: float, where: str, source: str) -> np.ndarray:
    if text is None:
        return np.full(count, default)
    try:
        values = np.array([float(v) for v in text.split()], dtype=np.float64)
    except ValueError:
        raise RobotModelError(f"{where}: {text!r} is not {count} numbers", source=source) from None
    if values.shape != (count,) or not np.all(np.isfinite(values)):
        raise RobotModelError(f"{where}: {text!r} is not {count} finite numbers", source=source)
    return values


def _rotation_rpy(rpy: np.ndarray) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    (cr, cp, cy), (sr, sp, sy) = np.cos(rpy), np.sin(rpy)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _origin(element, where: str, source: str) -> np.ndarray:
    transform = np.eye(4)
    origin = element.find("origin") if element is not None else None
    if origin is not None:
        transform[:3, :3] = _rotation_rpy(_floats(origin.get("rpy"), 3, 0.0, f"{where} origin rpy", source))
        transform[:3, 3] = _floats(origin.get("xyz"), 3, 0.0, f"{where} origin xyz", source)
    return transform


@dataclass(frozen=True)
class _Shape:
    kind: str          # box, cylinder or sphere
    size: np.ndarray   # box: 3 sides; cylinder: radius, length; sphere: radius
    pose: np.ndarray   # 4x4 in the link's frame

    def corners(self) -> np.ndarray:
        """The corners of its bounding box, (8, 3), in the link's frame."""
        if self.kind == "box":
            half = self.size / 2
        elif self.kind == "cylinder":
            half = np.array([self.size[0], self.size[0], self.size[1] / 2])
        else:
            half = np.full(3, self.size[0])
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64)
        return (signs * half) @ self.pose[:3, :3].T + self.pose[:3, 3]


@dataclass(frozen=True)
class _Tree:
    name: str
    links: tuple[str, ...]                          # in the file's order
    parent_joint: dict                              # child link -> (joint, parent link, type)
    shapes: dict                                    # link -> list of _Shape (collision, else visual)
    root: str
    origins: dict                                   # child link -> its joint's origin in the parent link, 4x4


def _shapes(link, source: str) -> list[_Shape]:
    name = link.get("name")
    found = []
    for tag in ("collision", "visual"):  # collision geometry is the body's extent; visual only without it
        for element in link.findall(tag):
            geometry = element.find("geometry")
            if geometry is None or len(geometry) == 0:
                continue
            shape = geometry[0]
            where = f"link {name!r} {tag}"
            if shape.tag == "box":
                size = _floats(shape.get("size"), 3, np.nan, f"{where} box size", source)
            elif shape.tag == "cylinder":
                size = np.array([_floats(shape.get("radius"), 1, np.nan, f"{where} radius", source)[0],
                                 _floats(shape.get("length"), 1, np.nan, f"{where} length", source)[0]])
            elif shape.tag == "sphere":
                size = _floats(shape.get("radius"), 1, np.nan, f"{where} radius", source)
            else:
                continue  # a mesh: its extent is unknown without the file; the link counts by its origin only
            found.append(_Shape(shape.tag, size, _origin(element, where, source)))
        if found:
            return found
    return found


def _parse_tree(text: str, source: str) -> _Tree:
    try:
        robot = ET.fromstring(text)
    except ET.ParseError as exc:
        raise RobotModelError(f"not a URDF: the XML does not parse ({exc})", source=source) from None
    if robot.tag != "robot":
        raise RobotModelError(f"not a URDF: the root element is <{robot.tag}>, not <robot>", source=source)
    links = tuple(link.get("name") for link in robot.findall("link"))
    if not links or any(not name for name in links):
        raise RobotModelError("not a URDF: no links, or a link without a name", source=source)
    if len(set(links)) != len(links):
        twice = sorted({n for n in links if links.count(n) > 1})
        raise RobotModelError(f"link {twice[0]!r} is defined twice", source=source)
    parent_joint, origins = {}, {}
    for joint in robot.findall("joint"):
        name, kind = joint.get("name"), joint.get("type")
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            raise RobotModelError(f"joint {name!r} lacks a parent or a child link", source=source)
        parent, child = parent.get("link"), child.get("link")
        for end in (parent, child):
            if end not in links:
                raise RobotModelError(f"joint {name!r} names link {end!r}, which is not in the URDF"
                                      + _near(end, links), source=source)
        if kind not in _KNOWN_TYPES:
            raise RobotModelError(f"joint {name!r} has type {kind!r}; URDF knows {', '.join(_KNOWN_TYPES)}",
                                  source=source)
        if child in parent_joint:
            raise RobotModelError(f"link {child!r} is the child of two joints", source=source)
        parent_joint[child] = (name, parent, kind)
        origins[child] = _origin(joint, f"joint {name!r}", source)
    roots = [name for name in links if name not in parent_joint]
    if len(roots) != 1:
        raise RobotModelError(f"not one tree: the links {', '.join(roots[:5]) or '(none)'} have no parent "
                              "joint" if roots else "not a tree: every link has a parent (a loop)", source=source)
    shapes = {link.get("name"): _shapes(link, source) for link in robot.findall("link")}
    tree = _Tree(robot.get("name") or Path(source).stem, links, parent_joint, shapes, roots[0], origins)
    for link in links:  # a loop would make the walk to the root endless
        seen = set()
        while link in parent_joint:
            if link in seen:
                raise RobotModelError(f"not a tree: a loop through link {link!r}", source=source)
            seen.add(link)
            link = parent_joint[link][1]
    return tree


def _near(name: str, links) -> str:
    close = difflib.get_close_matches(name, list(links), n=3, cutoff=0.5)
    if close:
        return f" (near: {', '.join(close)})"
    listed = ", ".join(list(links)[:6]) + (f" and {len(links) - 6} more" if len(links) > 6 else "")
    return f" (its links: {listed})"


def _ancestors(tree: _Tree, link: str) -> list[str]:
    """The links from ``link``'s parent up to the root."""
    path = []
    while link in tree.parent_joint:
        link = tree.parent_joint[link][1]
        path.append(link)
    return path


def _movable_between(tree: _Tree, base: str, ee: str) -> list[str]:
    """The movable joints from ``base`` down to ``ee``, in that order."""
    joints = []
    link = ee
    while link != base:
        name, parent, kind = tree.parent_joint[link]
        if kind in _MOVABLE:
            joints.append(name)
        link = parent
    return joints[::-1]


def _default_ee(tree: _Tree, base: str) -> str:
    parents = {parent for _, parent, _ in tree.parent_joint.values()}
    below = [link for link in tree.links if link not in parents and base in _ancestors(tree, link)]  # the tips
    if not below:
        raise RobotModelError(f"link {base!r} has no links below it: it cannot be a base", source=None)
    counts = {link: len(_movable_between(tree, base, link)) for link in below}
    best = max(counts.values())
    return next(link for link in tree.links if counts.get(link, -1) == best)  # ties: first in the file


# --- Pinocchio ------------------------------------------------------------------------------------------------

def _build_pinocchio(text: str, source: str):
    """Pinocchio's model of the URDF; urdfdom's complaint (printed on stderr by C++) becomes the error."""
    import pinocchio as pin

    with tempfile.TemporaryFile(mode="w+b") as captured:
        saved = os.dup(2)
        try:
            os.dup2(captured.fileno(), 2)
            try:
                return pin.buildModelFromXML(text)
            except (ValueError, RuntimeError) as exc:
                failure = str(exc)
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        captured.seek(0)
        said = [line.strip() for line in captured.read().decode("utf-8", "replace").splitlines()
                if line.strip().startswith("Error:")]
    detail = said[0].removeprefix("Error:").strip() if said else failure
    raise RobotModelError(f"not a URDF Pinocchio can build: {detail}", source=source)


def _se3_matrix(placement) -> np.ndarray:
    return np.asarray(placement.homogeneous, dtype=np.float64).copy()


def _skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


class RobotChain:
    """The arm of a URDF from a base link to an end effector link (see the module doc); made by :func:`load_robot`.

    Attributes
    ----------
    name : str
        The URDF's robot name.
    source : str
        The URDF's file, or ``"<URDF text>"``.
    urdf_sha256 : str
        Of the URDF's text: the key of its reachability maps.
    base, ee : str
        The base and end effector links.
    joint_names : tuple of str
        The chain's movable joints, from the base outwards.
    lower, upper : (dof,) float64 arrays
        Their limits (radians, or metres for prismatic joints); a continuous joint spans -pi to pi.
    floor_from_base : (4, 4) float64 array
        The base link's pose in the floor frame (the root link), with the other joints locked.
    footprint : Footprint or None
        The outline on the floor of the root's body (the root link and the links fixed to it), from
        its collision geometry (else its visual geometry): a cylinder or sphere gives a circle, a box
        a rectangle; None when it has none of these.
    height_m : float
        The top of the robot above the floor at the zero pose: the highest corner of any link's
        geometry's bounding box (link origins for links without geometry).
    model, data : pinocchio.Model, pinocchio.Data
        Pinocchio's model of the chain alone (the other joints locked into it) and its data.
    """

    def __init__(self, text: str, source: str, base: str | None = None, ee: str | None = None) -> None:
        import pinocchio as pin

        tree = _parse_tree(text, source)
        for role, link in (("base", base), ("end effector", ee)):
            if link is not None and link not in tree.links:
                raise RobotModelError(f"no link {link!r} (the {role}) in the URDF" + _near(link, tree.links),
                                      source=source)
        base = base or tree.root
        if ee is None:
            try:
                ee = _default_ee(tree, base)
            except RobotModelError as exc:
                raise RobotModelError(exc.message, source=source) from None
        if ee == base or base not in _ancestors(tree, ee):
            above = _ancestors(tree, ee)
            listed = ", ".join(above[:6]) + (f" and {len(above) - 6} more" if len(above) > 6 else "")
            raise RobotModelError(f"the base {base!r} is not an ancestor of the end effector {ee!r} (its "
                                  f"ancestors: {listed or 'none'})", source=source)
        chain = _movable_between(tree, base, ee)
        if not chain:
            raise RobotModelError(f"no movable joint between {base!r} and {ee!r}", source=source)
        full = _build_pinocchio(text, source)
        reference = pin.neutral(full)
        for j in range(1, full.njoints):  # the locked joints stay at zero, or at the limit nearest to it
            if full.joints[j].nq == 1:
                k = full.joints[j].idx_q
                reference[k] = np.clip(reference[k], full.lowerPositionLimit[k], full.upperPositionLimit[k])
        locked = [j for j in range(1, full.njoints) if full.names[j] not in chain]
        model = pin.buildReducedModel(full, locked, reference) if locked else full
        self._pin = pin
        self.name = tree.name
        self.source = source
        self.urdf_sha256 = urdf_sha256(text)
        self.base, self.ee = base, ee
        self.model, self.data = model, model.createData()
        self.joint_names = tuple(model.names[j] for j in range(1, model.njoints))
        if list(self.joint_names) != chain:
            raise RobotModelError(f"Pinocchio ordered the chain {list(self.joint_names)}, not {chain}", source=source)
        self._ee_frame = model.getFrameId(ee)
        self._base_frame = model.getFrameId(base)
        self._spec = self._chain_spec()
        self.lower = np.array([s[3] for s in self._spec])
        self.upper = np.array([s[4] for s in self._spec])
        self.floor_from_base = self._base_placement()
        self._base_from_floor = np.linalg.inv(self.floor_from_base)
        self.footprint = _footprint(tree)
        self.height_m = _height(tree, full, reference)

    @property
    def dof(self) -> int:
        """The number of movable joints in the chain."""
        return len(self.joint_names)

    def _chain_spec(self) -> list:
        """Per joint: its placement in its parent joint (4x4), kind ("R" or "P"), unit axis, lower, upper."""
        pin, model = self._pin, self.model
        spec = []
        data = model.createData()
        for j in range(1, model.njoints):
            joint = model.joints[j]
            if model.parents[j] != j - 1 or joint.nv != 1:
                raise RobotModelError(f"joint {model.names[j]!r} is not a one-axis joint of a serial chain",
                                      source=self.source)
            kind = joint.shortname()
            if kind.startswith("JointModelR"):
                revolute = True
            elif kind.startswith("JointModelP"):
                revolute = False
            else:
                raise RobotModelError(f"joint {model.names[j]!r} is a {kind}: only revolute, continuous and "
                                      "prismatic joints are supported in a chain", source=self.source)
            # The axis from a small motion of this joint alone: X = M^-1 (parent^-1 joint) = exp(S theta).
            v = np.zeros(model.nv)
            v[joint.idx_v] = 0.5
            pin.forwardKinematics(model, data, self._configuration(v))
            motion = (model.jointPlacements[j].inverse() * data.oMi[model.parents[j]].inverse()
                      * data.oMi[j])
            twist = pin.log6(motion).vector / 0.5
            axis = twist[3:] if revolute else twist[:3]
            axis = axis / np.linalg.norm(axis)
            if joint.nq == 1:
                lower, upper = model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q]
            else:  # continuous: (cos, sin) in Pinocchio, an angle here
                lower, upper = -np.pi, np.pi
            spec.append((_se3_matrix(model.jointPlacements[j]), "R" if revolute else "P", axis,
                         float(lower), float(upper)))
        return spec

    def _base_placement(self) -> np.ndarray:
        frame = self.model.frames[self._base_frame]
        if frame.parentJoint != 0:
            raise RobotModelError(f"the base {self.base!r} moves with the chain's joints", source=self.source)
        return _se3_matrix(frame.placement)

    def _configuration(self, joints: np.ndarray) -> np.ndarray:
        """Pinocchio's q from joint values (they differ for continuous joints, which Pinocchio keeps as cos, sin)."""
        if self.model.nq == self.model.nv:
            return np.asarray(joints, dtype=np.float64)
        return self._pin.integrate(self.model, self._pin.neutral(self.model), np.asarray(joints, dtype=np.float64))

    def check_joints(self, joints) -> np.ndarray:
        """``joints`` as a (dof,) float64 array; ValueError naming the expected length otherwise."""
        array = np.asarray(joints, dtype=np.float64)
        if array.shape != (self.dof,):
            raise ValueError(f"joints must have shape ({self.dof},) for the chain {self.base} -> {self.ee}, "
                             f"got {array.shape}")
        return array

    def forward(self, joints) -> np.ndarray:
        """The end effector's pose in the base frame, (4, 4), by Pinocchio's forward kinematics.

        Parameters
        ----------
        joints : (dof,) array_like
            Joint values in :attr:`joint_names` order (radians, metres).
        """
        pin = self._pin
        pin.forwardKinematics(self.model, self.data, self._configuration(self.check_joints(joints)))
        placement = pin.updateFramePlacement(self.model, self.data, self._ee_frame)
        return self._base_from_floor @ _se3_matrix(placement)

    def forward_batch(self, joints: np.ndarray) -> np.ndarray:
        """:meth:`forward` of many configurations at once, in numpy: (N, dof) in, (N, 4, 4) out."""
        joints = np.asarray(joints, dtype=np.float64)
        if joints.ndim != 2 or joints.shape[1] != self.dof:
            raise ValueError(f"joints must have shape (N, {self.dof}), got {joints.shape}")
        n = len(joints)
        pose = np.broadcast_to(self._base_from_floor, (n, 4, 4)).copy()
        motion = np.zeros((n, 4, 4))
        motion[:, 3, 3] = 1.0
        for k, (placement, kind, axis, _, _) in enumerate(self._spec):
            theta = joints[:, k]
            if kind == "R":  # Rodrigues: R = I + sin(t) K + (1 - cos(t)) K^2
                skew = _skew(axis)
                motion[:, :3, :3] = (np.eye(3) + np.sin(theta)[:, None, None] * skew
                                     + (1 - np.cos(theta))[:, None, None] * (skew @ skew))
                motion[:, :3, 3] = 0.0
            else:
                motion[:, :3, :3] = np.eye(3)
                motion[:, :3, 3] = theta[:, None] * axis
            pose = pose @ placement @ motion
        return pose @ _se3_matrix(self.model.frames[self._ee_frame].placement)

    def solve_ik(self, position, approach=None, *, seed=None, approach_axis=(0.0, 0.0, 1.0),
                 tolerance_m: float = 1e-3, approach_tolerance_deg: float = 5.0, approach_weight: float = 0.5,
                 max_iterations: int = 200, damping: float = 0.02) -> IkResult:
        """Joint values that put the end effector at ``position`` (and its approach axis along ``approach``).

        Damped least squares (Levenberg-Marquardt) on Pinocchio's frame Jacobian: each step solves
        ``dq = J^T (J J^T + damping^2 I)^-1 e`` for the error ``e`` (position, and the rotation that
        turns the approach axis onto ``approach``, weighted by ``approach_weight``), at most 0.3
        rad per joint, clipped to the limits. It stops when both errors are within their
        tolerances, after ``max_iterations``, or when 20 steps in a row have not lowered the
        error (a local minimum); the result is the best configuration it passed.

        Parameters
        ----------
        position : (3,) array_like
            The target, metres, in the base frame.
        approach : (3,) array_like, optional
            The direction the approach axis should point in, base frame; None: position only.
        seed : (dof,) array_like, optional
            Where to start (default: the middle of the limits).
        approach_axis : (3,) array_like
            The approach axis in the end effector's frame.
        """
        pin, model, data = self._pin, self.model, self.data
        target = self.floor_from_base[:3, :3] @ np.asarray(position, dtype=np.float64) + self.floor_from_base[:3, 3]
        wanted = None
        if approach is not None:
            wanted = self.floor_from_base[:3, :3] @ _unit(approach)
        axis = _unit(approach_axis)
        joints = np.clip(self.check_joints(seed) if seed is not None else (self.lower + self.upper) / 2,
                         self.lower, self.upper)
        reference = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        best, best_key, lowest, stalled = None, None, np.inf, 0
        for iteration in range(max_iterations + 1):
            q = self._configuration(joints)
            jacobian = pin.computeFrameJacobian(model, data, q, self._ee_frame, reference)
            placement = pin.updateFramePlacement(model, data, self._ee_frame)
            error_p = target - placement.translation
            angle = 0.0
            if wanted is not None:
                current = placement.rotation @ axis
                angle = float(np.arccos(np.clip(current @ wanted, -1.0, 1.0)))
            distance = float(np.linalg.norm(error_p))
            converged = distance <= tolerance_m and np.degrees(angle) <= approach_tolerance_deg
            cost = distance + 0.01 * angle  # a centimetre per radian (57 deg) off the approach
            key = (distance > tolerance_m, np.degrees(angle) > approach_tolerance_deg, cost)
            if best_key is None or key < best_key:
                best, best_key = (joints.copy(), distance, angle), key
            stalled = 0 if cost < lowest - 1e-9 else stalled + 1
            lowest = min(lowest, cost)
            # A local minimum (a joint at its limit, the target just out of reach) stops improving: give up there.
            if converged or stalled >= _STALL_ITERATIONS or iteration == max_iterations:
                break
            if wanted is None:
                task, error = jacobian[:3], error_p
            else:
                turn = np.cross(current, wanted)
                norm = np.linalg.norm(turn)
                if norm < 1e-9:  # parallel or opposite: any axis across the approach turns it
                    turn = np.cross(current, [1.0, 0.0, 0.0] if abs(current[0]) < 0.9 else [0.0, 1.0, 0.0])
                    norm = np.linalg.norm(turn)
                error_r = turn / norm * angle if angle > 1e-12 else np.zeros(3)
                across = np.eye(3) - np.outer(current, current)  # a turn about the approach axis changes nothing
                task = np.vstack([jacobian[:3], approach_weight * across @ jacobian[3:]])
                error = np.concatenate([error_p, approach_weight * error_r])
            step = task.T @ np.linalg.solve(task @ task.T + damping ** 2 * np.eye(len(task)), error)
            step *= min(1.0, 0.3 / max(float(np.abs(step).max()), 1e-12))
            joints = np.clip(joints + step, self.lower, self.upper)
        joints, distance, angle = best
        return IkResult(joints=joints, position_error_m=distance, approach_error_deg=float(np.degrees(angle)),
                        iterations=iteration, converged=bool(distance <= tolerance_m
                                                             and np.degrees(angle) <= approach_tolerance_deg))

    def __repr__(self) -> str:
        return f"RobotChain({self.name!r}, base={self.base!r}, ee={self.ee!r}, dof={self.dof})"


def _unit(vector) -> np.ndarray:
    array = np.asarray(vector, dtype=np.float64)
    if array.shape != (3,) or not np.all(np.isfinite(array)) or np.linalg.norm(array) < 1e-12:
        raise ValueError(f"a direction must be 3 finite numbers, not all zero, got {vector!r}")
    return array / np.linalg.norm(array)


def _rigid_with_root(tree: _Tree) -> list[tuple[str, np.ndarray]]:
    """The root and the links fixed to it, each with its pose in the root's frame (file order)."""
    found = [(tree.root, np.eye(4))]
    poses = {tree.root: np.eye(4)}
    changed = True
    while changed:
        changed = False
        for link in tree.links:
            if link in poses or link not in tree.parent_joint:
                continue
            _, parent, kind = tree.parent_joint[link]
            if kind == "fixed" and parent in poses:
                poses[link] = poses[parent] @ tree.origins[link]
                found.append((link, poses[link]))
                changed = True
    return found


def _footprint(tree: _Tree) -> Footprint | None:
    for link, pose in _rigid_with_root(tree):
        for shape in tree.shapes.get(link, []):
            placed = pose @ shape.pose
            center = (float(placed[0, 3]), float(placed[1, 3]))
            if shape.kind in ("cylinder", "sphere"):
                return Footprint("circle", radius_m=float(shape.size[0]), center=center)
            yaw = float(np.arctan2(placed[1, 0], placed[0, 0]))
            return Footprint("rectangle", length_m=float(shape.size[0]), width_m=float(shape.size[1]),
                             center=center, yaw=yaw)
    return None


def _height(tree: _Tree, full, reference: np.ndarray) -> float:
    import pinocchio as pin

    data = full.createData()
    pin.forwardKinematics(full, data, reference)
    pin.updateFramePlacements(full, data)
    top = 0.0
    for link in tree.links:
        if not full.existFrame(link):
            continue
        pose = _se3_matrix(data.oMf[full.getFrameId(link)])
        shapes = tree.shapes.get(link, [])
        corners = np.vstack([s.corners() for s in shapes]) if shapes else np.zeros((1, 3))
        top = max(top, float((corners @ pose[:3, :3].T + pose[:3, 3])[:, 2].max()))
    return top


def load_robot(urdf: str | Path = SHIPPED_URDF, *, base: str | None = None, ee: str | None = None) -> RobotChain:
    """The chain of a URDF from ``base`` to ``ee`` (see the module doc for the defaults).

    Parameters
    ----------
    urdf : str or Path
        A URDF file, or its XML text (a ``str`` starting with ``<``). Default: the shipped
        ARMAR-III-like upper body (:data:`SHIPPED_URDF`).
    base, ee : str, optional
        Link names.

    Raises
    ------
    RobotModelError
        The URDF does not parse (or Pinocchio cannot build it), ``base`` or ``ee`` is not one of
        its links (the message lists near names), or ``base`` is not an ancestor of ``ee``.

    Examples
    --------
    >>> arm = load_robot()
    >>> arm.base, arm.ee, arm.dof
    ('platform', 'right_hand', 10)
    """
    text, source = read_urdf(urdf)
    return RobotChain(text, source, base=base, ee=ee)
