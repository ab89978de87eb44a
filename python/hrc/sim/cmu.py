"""CMU motion capture: ASF skeleton + AMC frames -> joint positions in metres (§4.4.1).

Forward kinematics follows the ASF/AMC convention of the CMU Graphics Lab database: each
bone has a global ``direction`` (unit vector), a ``length`` and an ``axis`` (Euler angles of
its local frame, order given after the angles, e.g. ``XYZ``). With ``C`` the axis rotation and
``L`` the AMC rotation of the bone's degrees of freedom (applied about x, then y, then z), the
bone's global rotation is ``R = R_parent · C · L · C⁻¹`` and its end point is
``p = p_parent + length · scale · R · direction``; the root carries the AMC translation and
rotation. The ASF ``:units length`` value ``u`` means one file unit is ``1/u`` inch, so
positions in metres are ``value · 0.0254 / u`` (≈ 0.056444 m for ``u = 0.45``).

The wrist is the end point of the ``rradius`` (``lradius``) bone, i.e. the joint between the
forearm and the ``rwrist`` bone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from numbers import Real
from pathlib import Path
from typing import Optional, Union

import numpy as np

from hrc import FileReadError, InvalidArgumentError, NonFiniteError, ShapeError, UnknownNameError

PathLike = Union[str, Path]

_AXIS = {"x": 0, "y": 1, "z": 2}
# The forward kinematics animates bone rotations only; a translation or stretch (``l``) dof,
# legal in the ASF spec but absent from CMU files, would be silently ignored, so it is refused.
_BONE_DOFS = ("rx", "ry", "rz")
_ROOT_ORDER = ("tx", "ty", "tz", "rx", "ry", "rz")


def _rot(axis: str, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    if axis == "x":
        return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def euler(angles: dict[str, float], order: str = "xyz") -> np.ndarray:
    """Rotation applying the angles (rad) about fixed axes in ``order``: ``R = R_n ··· R_1``."""
    r = np.eye(3)
    for ax in order.lower():
        r = _rot(ax, angles.get(ax, 0.0)) @ r
    return r


@dataclass
class Bone:
    """One ASF bone: name, unit direction (global), length (file units), axis rotation, dofs."""

    name: str
    direction: np.ndarray
    length: float
    axis: np.ndarray  # C (3, 3)
    dof: list[str] = field(default_factory=list)
    children: list[str] = field(default_factory=list)


@dataclass
class Skeleton:
    """An ASF skeleton. ``scale`` converts file units to metres."""

    bones: dict[str, Bone]
    scale: float
    root_order: list[str]
    root_axis: np.ndarray
    root_children: list[str]
    angle_deg: bool = True

    def parent_first(self) -> list[tuple[Optional[str], str]]:
        """(parent, bone) pairs, every parent before its children (``None`` = root).

        Raises
        ------
        hrc.InvalidArgumentError
            If the hierarchy is not a tree (a bone is reached twice: a cycle or two parents).
        hrc.UnknownNameError
            If the hierarchy names a bone that is not in ``bones``.
        """
        out: list[tuple[Optional[str], str]] = []
        seen: set[str] = set()  # a cycle would otherwise make this loop endless
        stack: list[tuple[Optional[str], str]] = [(None, c) for c in reversed(self.root_children)]
        while stack:
            parent, name = stack.pop()
            if name in seen:
                raise InvalidArgumentError(
                    f"skeleton hierarchy: bone '{name}' reached twice (again under "
                    f"'{parent or 'root'}'); expected a tree: no cycle, one parent per bone"
                )
            if name not in self.bones:
                raise UnknownNameError(
                    f"skeleton hierarchy: unknown bone '{name}' under '{parent or 'root'}'"
                )
            seen.add(name)
            out.append((parent, name))
            stack.extend((name, c) for c in reversed(self.bones[name].children))
        return out


def _read(path: PathLike) -> list[str]:
    try:
        return Path(path).read_text(encoding="utf-8").splitlines()
    except OSError as err:
        raise FileReadError(f"cannot read {path}: {err}") from err
    except UnicodeDecodeError as err:
        raise FileReadError(f"cannot read {path}: expected UTF-8 (or ASCII) text ({err})") from err


def _numbers(tokens: list[str], what: str, count: Optional[int] = None) -> list[float]:
    """``tokens`` as finite floats, exactly ``count`` of them if given.

    Raises ``ValueError``; the readers add the file and line.
    """
    if count is not None and len(tokens) != count:
        raise ValueError(f"'{what}' needs {count} number(s), got {len(tokens)}: "
                         f"'{' '.join(tokens)}'")
    try:
        values = [float(t) for t in tokens]
    except ValueError:
        raise ValueError(f"'{what}' needs numbers, got '{' '.join(tokens)}'") from None
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"'{what}' needs finite numbers, got '{' '.join(tokens)}'")
    return values


def _names(tokens: list[str], allowed: tuple[str, ...], what: str) -> list[str]:
    """``tokens`` lower-cased, each one of ``allowed`` and none twice (raises ``ValueError``)."""
    names = [t.lower() for t in tokens]
    bad = [n for n in names if n not in allowed]
    if bad or len(set(names)) != len(names):
        raise ValueError(
            f"'{what}' needs distinct tokens among {' '.join(allowed)}, got '{' '.join(tokens)}'"
        )
    return names


def _axis_matrix(values: list[float], order: str, deg: bool) -> np.ndarray:
    ang = [float(v) for v in values]
    if deg:
        ang = list(np.deg2rad(ang))
    return euler(dict(zip("xyz", ang)), order)


def _bone_field(cur: dict, parts: list[str], bones: dict[str, Bone], deg: bool) -> None:
    """Store one line of a ``:bonedata`` block in ``cur`` (raises ``ValueError``)."""
    key, args = parts[0], parts[1:]
    if key == "name":
        if len(args) != 1 or args[0] == "root" or args[0] in bones:
            raise ValueError(f"'name' needs one new bone name, got '{' '.join(args)}'")
        cur["name"] = args[0]
    elif key == "direction":
        cur["direction"] = np.array(_numbers(args, "direction", 3))
    elif key == "length":
        (cur["length"],) = _numbers(args, "length", 1)
        # the spec does not forbid a 0-length (degenerate) bone; a negative one would flip it
        if cur["length"] < 0:
            raise ValueError(f"bone 'length' must be >= 0, got {args[0]}")
    elif key == "axis":
        # 3 angles, then the rotation order (XYZ when left out)
        named = bool(args) and args[-1].isalpha() and args[-1].lower() not in ("nan", "inf")
        order = args[-1] if named else "XYZ"
        if sorted(order.lower()) != ["x", "y", "z"]:
            raise ValueError(f"'axis' order must be a permutation of XYZ, got '{order}'")
        cur["axis"] = _axis_matrix(_numbers(args[:-1] if named else args, "axis", 3), order, deg)
    elif key == "dof":
        cur["dof"] = _names(args, _BONE_DOFS, "dof")


def read_asf(path: PathLike) -> Skeleton:
    """Parse an ASF skeleton file.

    Numbers must be finite, ``:units length`` positive and bone lengths non-negative; the
    ``:hierarchy`` must be a tree from ``root`` over exactly the bones of ``:bonedata``.

    Raises
    ------
    hrc.FileReadError
        If the file cannot be read (or is not UTF-8 text) or is not a valid ASF file; the
        message names the line and what was expected.
    """
    lines = [ln.split("#")[0].strip() for ln in _read(path)]
    section = ""
    length_unit = 1.0
    deg = True
    bones: dict[str, Bone] = {}
    root_order: list[str] = []
    root_axis = np.eye(3)
    root_children: list[str] = []
    parent_of: dict[str, str] = {}
    cur: Optional[dict] = None
    number = 0
    try:
        for number, ln in enumerate(lines, 1):
            if not ln:
                continue
            if ln.startswith(":"):
                parts = ln.split()
                section = parts[0][1:]
                continue
            parts = ln.split()
            if section == "units":
                if parts[0] == "length":
                    (length_unit,) = _numbers(parts[1:], "length", 1)
                    # a tiny u (say 1e-320) is positive yet overflows the scale 0.0254 / u
                    if not (length_unit > 0 and math.isfinite(0.0254 / length_unit)):
                        raise ValueError(f"units 'length' (file units per inch) must be > 0 "
                                         f"and give a finite scale 0.0254 / length, got {parts[1]}")
                elif parts[0] == "angle":
                    unit = parts[1].lower() if len(parts) > 1 else ""
                    if not unit.startswith(("deg", "rad")):
                        raise ValueError(f"units 'angle' must be deg or rad, "
                                         f"got '{' '.join(parts[1:])}'")
                    deg = unit.startswith("deg")
            elif section == "root":
                if parts[0] == "order":
                    root_order = _names(parts[1:], _ROOT_ORDER, "order")
                elif parts[0] == "axis":
                    root_axis = np.eye(3)  # orientation is 0 in CMU files; order only
            elif section == "bonedata":
                if parts[0] == "begin":
                    if cur is not None:
                        raise ValueError("'begin' inside a bone; expected 'end' first")
                    cur = {"dof": []}
                elif parts[0] == "end":
                    if cur is None:
                        raise ValueError("'end' without 'begin'")
                    missing = [k for k in ("name", "direction", "length", "axis") if k not in cur]
                    if missing:
                        raise ValueError(f"bone ends without {', '.join(missing)}")
                    bones[cur["name"]] = Bone(
                        cur["name"], cur["direction"], cur["length"], cur["axis"], cur["dof"]
                    )
                    cur = None
                elif cur is not None:
                    _bone_field(cur, parts, bones, deg)
            elif section == "hierarchy":
                if parts[0] in ("begin", "end"):
                    continue
                parent, children = parts[0], parts[1:]
                if parent != "root" and parent not in bones:
                    raise ValueError(f"hierarchy names '{parent}'; expected root or a bone "
                                     f"of :bonedata")
                for c in children:
                    if c not in bones:
                        raise ValueError(f"hierarchy names '{c}' as a child; expected a bone "
                                         f"of :bonedata")
                    # one parent per bone rules out every cycle through the root; cycles cut
                    # off from it are found below as unreachable bones
                    if c in parent_of:
                        raise ValueError(f"bone '{c}' already has parent '{parent_of[c]}' (now "
                                         f"'{parent}'); expected one parent per bone")
                    parent_of[c] = parent
                (root_children if parent == "root" else bones[parent].children).extend(children)
    except ValueError as err:
        raise FileReadError(f"cannot read {path}: line {number}: {err}") from err
    if cur is not None:
        raise FileReadError(f"cannot read {path}: the file ends inside a bone (no 'end')")
    if not bones or not root_children:
        raise FileReadError(f"cannot read {path}: no bones or no hierarchy")
    skel = Skeleton(bones, 0.0254 / length_unit, root_order, root_axis, root_children, deg)
    reached = {b for _, b in skel.parent_first()}
    lost = [b for b in bones if b not in reached]
    if lost:
        raise FileReadError(f"cannot read {path}: bones not connected to the root by :hierarchy "
                            f"(missing from it, or in a cycle): {', '.join(lost)}")
    return skel


def read_amc(path: PathLike) -> list[dict[str, np.ndarray]]:
    """Parse AMC frames: a list (one per frame) of bone name -> values (file units / degrees).

    Frame numbers must count up by one, and every frame must list the bones of the first
    (CMU files are fully specified), each once, with finite values.

    Raises
    ------
    hrc.FileReadError
        If the file cannot be read (or is not UTF-8 text), holds no frame or is not a valid
        AMC file; the message names the line or frame and what was expected.
    """
    frames: list[dict[str, np.ndarray]] = []
    cur: Optional[dict[str, np.ndarray]] = None
    first = last = 0
    for number, ln in enumerate(_read(path), 1):
        ln = ln.strip()
        if not ln or ln.startswith("#") or ln.startswith(":"):
            continue
        try:
            if ln.isascii() and ln.isdigit():  # str.isdigit alone admits '²' and '٢'
                n = int(ln)
                if not frames:
                    first = n
                elif n != last + 1:  # a dropped or shuffled frame would break the resampling
                    raise ValueError(f"frame {n} follows frame {last}; expected frame {last + 1}")
                last = n
                cur = {}
                frames.append(cur)
                continue
            if cur is None:
                raise ValueError("bone values before the first frame number")
            name, *tokens = ln.split()
            if name in cur:
                raise ValueError(f"bone '{name}' listed twice in frame {last}")
            if not tokens:
                raise ValueError(f"bone '{name}' has no values")
            cur[name] = np.array(_numbers(tokens, name))
        except ValueError as err:
            raise FileReadError(f"cannot read {path}: line {number}: {err}") from err
    if not frames:
        raise FileReadError(f"cannot read {path}: no frames")
    want = frames[0].keys()
    if not want:
        raise FileReadError(f"cannot read {path}: frame {first} has no bone values")
    for k, f in enumerate(frames):
        if f.keys() != want:
            lacks, extra = sorted(want - f.keys()), sorted(f.keys() - want)
            raise FileReadError(f"cannot read {path}: frame {first + k} lacks {lacks} and adds "
                                f"{extra}; expected the bones of frame {first}")
    return frames


def _check_count(where: str, name: str, values, dof: list[str]) -> None:
    """Raise ``hrc.ShapeError`` unless bone ``name`` has one value per dof."""
    if len(values) != len(dof):
        raise ShapeError(f"AMC {where}: bone '{name}' has {len(values)} values; expected "
                         f"{len(dof)} for its dofs ({' '.join(dof) or 'none'})")


def _check_root(where: str, frame: dict[str, np.ndarray], order: list[str]) -> None:
    """Raise ``hrc.ShapeError`` unless the frame has one root value per ASF root ``order``."""
    if "root" not in frame:
        raise ShapeError(f"AMC {where}: no root values; expected {len(order)} ({' '.join(order)})")
    _check_count(where, "root", frame["root"], order)


def forward_kinematics(skel: Skeleton, frame: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Global end-point positions (m) of every bone, plus ``"root"``, for one AMC frame.

    Raises
    ------
    hrc.ShapeError
        If the frame lacks the root's values, or gives a bone other than one value per dof.
    """
    deg = np.deg2rad if skel.angle_deg else (lambda v: v)
    _check_root("frame", frame, skel.root_order)
    root = frame["root"]
    vals = dict(zip(skel.root_order, root))
    pos = {"root": np.array([vals.get("tx", 0.0), vals.get("ty", 0.0), vals.get("tz", 0.0)]) * skel.scale}
    rot_order = "".join(k[1] for k in skel.root_order if k.startswith("r"))
    rot = {"root": euler({k[1]: float(deg(v)) for k, v in vals.items() if k.startswith("r")}, rot_order)}
    for parent, name in skel.parent_first():
        bone = skel.bones[name]
        p = parent or "root"
        values = frame.get(name, np.zeros(0))
        if name in frame:
            _check_count("frame", name, values, bone.dof)
        angles = {d[1]: float(deg(v)) for d, v in zip(bone.dof, values) if d.startswith("r")}
        local = bone.axis @ euler(angles, "xyz") @ bone.axis.T
        r = rot[p] @ local
        rot[name] = r
        pos[name] = pos[p] + bone.length * skel.scale * (r @ bone.direction)
    return pos


def _rot_batch(axis: str, angle: np.ndarray) -> np.ndarray:
    """(T, 3, 3) rotations about ``axis`` by the angles (T,) (rad); :func:`_rot` per row."""
    c, s = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(angle), np.zeros_like(angle)
    rows = {"x": ((one, zero, zero), (zero, c, -s), (zero, s, c)),
            "y": ((c, zero, s), (zero, one, zero), (-s, zero, c)),
            "z": ((c, -s, zero), (s, c, zero), (zero, zero, one))}[axis]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def _euler_batch(angles: dict[str, np.ndarray], order: str, count: int) -> np.ndarray:
    """(T, 3, 3) :func:`euler` for angle arrays (T,) per axis."""
    r = np.broadcast_to(np.eye(3), (count, 3, 3))
    for ax in order.lower():
        if ax in angles:
            r = _rot_batch(ax, angles[ax]) @ r
    return r


def _values(frames: list[dict[str, np.ndarray]], name: str, dof: list[str]) -> np.ndarray:
    """(T, len(dof)) values of bone ``name`` per frame: zeros where a frame leaves it out.

    Raises ``hrc.ShapeError`` if a frame gives the bone other than one value per dof.
    """
    out = np.zeros((len(frames), len(dof)))
    for i, f in enumerate(frames):
        v = f.get(name)
        if v is not None:
            _check_count(f"frame index {i}", name, v, dof)
            out[i] = v
    return out


def _chain(skel: Skeleton, joint: str) -> list[str]:
    """The bones from the root's child down to ``joint`` (empty for ``"root"``).

    Raises ``hrc.UnknownNameError`` if ``joint`` is not a bone hanging from the root.
    """
    if joint != "root" and joint not in skel.bones:
        raise UnknownNameError(
            f"unknown joint '{joint}'; expected one of: root, {', '.join(skel.bones)}"
        )
    parent_of = {b: p for p, b in skel.parent_first()}
    if joint != "root" and joint not in parent_of:
        raise UnknownNameError(f"joint '{joint}' is not connected to the root by the hierarchy")
    chain: list[str] = []
    bone: Optional[str] = None if joint == "root" else joint
    while bone is not None:
        chain.append(bone)
        bone = parent_of[bone]
    return chain[::-1]


def joint_trajectory(skel: Skeleton, frames: list[dict[str, np.ndarray]], joint: str) -> np.ndarray:
    """End-point trajectory (T, 3) in metres of bone ``joint`` (``"root"`` allowed).

    The same kinematics as :func:`forward_kinematics`, for the bones from the root to ``joint``
    only and for all frames at once.

    Raises
    ------
    hrc.UnknownNameError
        If ``joint`` is not a bone of the skeleton connected to the root.
    hrc.ShapeError
        If a frame lacks the root's values, or gives a bone of the chain other than one value
        per dof.
    hrc.NonFiniteError
        If a position is not finite (non-finite frame values, or an overflow).
    """
    chain = _chain(skel, joint)
    for i, f in enumerate(frames):
        _check_root(f"frame index {i}", f, skel.root_order)
    if not frames:
        return np.zeros((0, 3))
    count = len(frames)
    deg = np.deg2rad if skel.angle_deg else (lambda v: v)
    root = dict(zip(skel.root_order, _values(frames, "root", skel.root_order).T))
    zero = np.zeros(count)
    pos = np.stack([root.get(k, zero) for k in ("tx", "ty", "tz")], axis=-1) * skel.scale
    rot_order = "".join(k[1] for k in skel.root_order if k.startswith("r"))
    rot = _euler_batch({k[1]: deg(v) for k, v in root.items() if k.startswith("r")}, rot_order, count)
    for name in chain:
        bone = skel.bones[name]
        values = _values(frames, name, bone.dof)
        angles = {d[1]: deg(values[:, i]) for i, d in enumerate(bone.dof) if d.startswith("r")}
        rot = rot @ (bone.axis @ _euler_batch(angles, "xyz", count) @ bone.axis.T)
        pos = pos + bone.length * skel.scale * (rot @ bone.direction)
    if not np.isfinite(pos).all():
        raise NonFiniteError(f"joint '{joint}': non-finite positions; expected finite frame "
                             f"values and bone lengths that do not overflow")
    return pos


def _check_rate(what: str, value: float) -> None:
    """Raise ``hrc.InvalidArgumentError`` unless ``value`` is a finite rate > 0."""
    if not (isinstance(value, Real) and math.isfinite(value) and value > 0):
        raise InvalidArgumentError(f"{what} must be a finite number > 0 (Hz), got {value!r}")


def wrist_trajectory(
    asf: PathLike, amc: PathLike, *, side: str = "r", rate: float = 120.0, target_rate: float = 20.0
) -> np.ndarray:
    """Wrist positions (T, 3) in metres (end of the ``{side}radius`` bone), resampled from
    ``rate`` to ``target_rate`` Hz by keeping every ``round(rate / target_rate)``-th frame.

    Raises
    ------
    hrc.UnknownNameError
        If ``side`` is not ``"r"`` or ``"l"``, or the skeleton has no such wrist.
    hrc.InvalidArgumentError
        If a rate is not a finite number > 0, or ``target_rate`` exceeds ``rate`` (frames
        are only kept, never made up).
    hrc.FileReadError
        If a file is not valid (see :func:`read_asf`, :func:`read_amc`).
    hrc.ShapeError
        If the frames lack, or give the wrong number of values for, a bone of the wrist chain.
    """
    if side not in ("r", "l"):
        raise UnknownNameError(f"unknown side '{side}'; expected one of: r, l")
    _check_rate("rate", rate)
    _check_rate("target_rate", target_rate)
    if target_rate > rate:
        raise InvalidArgumentError(
            f"target_rate ({target_rate} Hz) must not exceed rate ({rate} Hz)"
        )
    skel = read_asf(asf)
    frames = read_amc(amc)
    joint = f"{side}radius"
    # joint_trajectory takes a left-out bone as zero angles; from a file (every frame lists
    # the same bones) that means a skeleton/motion mismatch
    lacking = [b for b in _chain(skel, joint) if skel.bones[b].dof and b not in frames[0]]
    if lacking:
        raise ShapeError(f"{amc}: the frames give no values for {', '.join(lacking)}; expected "
                         f"every bone with dofs on the {joint} chain")
    step = max(1, int(round(rate / target_rate)))
    return joint_trajectory(skel, frames[::step], joint)
