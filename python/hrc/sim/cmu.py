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

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Union

import numpy as np

from hrc import FileReadError, ShapeError, UnknownNameError

PathLike = Union[str, Path]

_AXIS = {"x": 0, "y": 1, "z": 2}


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
        """(parent, bone) pairs, every parent before its children (``None`` = root)."""
        out: list[tuple[Optional[str], str]] = []
        stack: list[tuple[Optional[str], str]] = [(None, c) for c in reversed(self.root_children)]
        while stack:
            parent, name = stack.pop()
            out.append((parent, name))
            stack.extend((name, c) for c in reversed(self.bones[name].children))
        return out


def _read(path: PathLike) -> list[str]:
    try:
        return Path(path).read_text().splitlines()
    except OSError as err:
        raise FileReadError(f"cannot read {path}: {err}") from err


def _axis_matrix(values: list[str], order: str, deg: bool) -> np.ndarray:
    ang = [float(v) for v in values]
    if deg:
        ang = list(np.deg2rad(ang))
    return euler(dict(zip("xyz", ang)), order)


def read_asf(path: PathLike) -> Skeleton:
    """Parse an ASF skeleton file.

    Raises
    ------
    hrc.FileReadError
        If the file cannot be read or is not a valid ASF file.
    """
    lines = [ln.split("#")[0].strip() for ln in _read(path)]
    section = ""
    length_unit = 1.0
    deg = True
    bones: dict[str, Bone] = {}
    root_order: list[str] = []
    root_axis = np.eye(3)
    root_children: list[str] = []
    cur: Optional[dict] = None
    try:
        for ln in lines:
            if not ln:
                continue
            if ln.startswith(":"):
                parts = ln.split()
                section = parts[0][1:]
                continue
            parts = ln.split()
            if section == "units":
                if parts[0] == "length":
                    length_unit = float(parts[1])
                elif parts[0] == "angle":
                    deg = parts[1].lower().startswith("deg")
            elif section == "root":
                if parts[0] == "order":
                    root_order = [p.lower() for p in parts[1:]]
                elif parts[0] == "axis":
                    root_axis = np.eye(3)  # orientation is 0 in CMU files; order only
            elif section == "bonedata":
                if parts[0] == "begin":
                    cur = {"dof": []}
                elif parts[0] == "end" and cur is not None:
                    bones[cur["name"]] = Bone(
                        cur["name"], cur["direction"], cur["length"], cur["axis"], cur["dof"]
                    )
                    cur = None
                elif cur is not None:
                    if parts[0] == "name":
                        cur["name"] = parts[1]
                    elif parts[0] == "direction":
                        cur["direction"] = np.array([float(v) for v in parts[1:4]])
                    elif parts[0] == "length":
                        cur["length"] = float(parts[1])
                    elif parts[0] == "axis":
                        cur["axis"] = _axis_matrix(parts[1:4], parts[4] if len(parts) > 4 else "XYZ", deg)
                    elif parts[0] == "dof":
                        cur["dof"] = [p.lower() for p in parts[1:]]
            elif section == "hierarchy":
                if parts[0] in ("begin", "end"):
                    continue
                parent, children = parts[0], parts[1:]
                if parent == "root":
                    root_children.extend(children)
                else:
                    bones[parent].children.extend(children)
    except (KeyError, IndexError, ValueError) as err:
        raise FileReadError(f"cannot read {path}: not a valid ASF file ({err!r})") from err
    if not bones or not root_children:
        raise FileReadError(f"cannot read {path}: no bones or no hierarchy")
    return Skeleton(bones, 0.0254 / length_unit, root_order, root_axis, root_children, deg)


def read_amc(path: PathLike) -> list[dict[str, np.ndarray]]:
    """Parse AMC frames: a list (one per frame) of bone name -> values (file units / degrees).

    Raises
    ------
    hrc.FileReadError
        If the file cannot be read or holds no frame.
    """
    frames: list[dict[str, np.ndarray]] = []
    cur: Optional[dict[str, np.ndarray]] = None
    try:
        for ln in _read(path):
            ln = ln.strip()
            if not ln or ln.startswith("#") or ln.startswith(":"):
                continue
            if ln.isdigit():
                cur = {}
                frames.append(cur)
                continue
            if cur is None:
                continue
            parts = ln.split()
            cur[parts[0]] = np.array([float(v) for v in parts[1:]])
    except ValueError as err:
        raise FileReadError(f"cannot read {path}: not a valid AMC file ({err!r})") from err
    if not frames:
        raise FileReadError(f"cannot read {path}: no frames")
    return frames


def forward_kinematics(skel: Skeleton, frame: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Global end-point positions (m) of every bone, plus ``"root"``, for one AMC frame."""
    deg = np.deg2rad if skel.angle_deg else (lambda v: v)
    root = frame.get("root")
    if root is None or len(root) != len(skel.root_order):
        raise ShapeError(f"AMC frame: expected root values for {skel.root_order}")
    vals = dict(zip(skel.root_order, root))
    pos = {"root": np.array([vals.get("tx", 0.0), vals.get("ty", 0.0), vals.get("tz", 0.0)]) * skel.scale}
    rot_order = "".join(k[1] for k in skel.root_order if k.startswith("r"))
    rot = {"root": euler({k[1]: float(deg(v)) for k, v in vals.items() if k.startswith("r")}, rot_order)}
    for parent, name in skel.parent_first():
        bone = skel.bones[name]
        p = parent or "root"
        values = frame.get(name, np.zeros(0))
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


def _values(frames: list[dict[str, np.ndarray]], name: str, n: int) -> np.ndarray:
    """(T, n) values of bone ``name`` per frame: zeros where a frame leaves it out, cut or padded
    to ``n`` as :func:`forward_kinematics` pairs them with the bone's dofs."""
    out = np.zeros((len(frames), n))
    for i, f in enumerate(frames):
        v = f.get(name)
        if v is not None:
            m = min(n, len(v))
            out[i, :m] = v[:m]
    return out


def _chain(skel: Skeleton, joint: str) -> list[str]:
    """The bones from the root's child down to ``joint`` (empty for ``"root"``)."""
    parent_of = {b: p for p, b in skel.parent_first()}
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
        If ``joint`` is not a bone of the skeleton.
    hrc.ShapeError
        If a frame lacks the root's values.
    """
    if joint != "root" and joint not in skel.bones:
        raise UnknownNameError(
            f"unknown joint '{joint}'; expected one of: root, {', '.join(skel.bones)}"
        )
    if any(len(f.get("root", ())) != len(skel.root_order) for f in frames):
        raise ShapeError(f"AMC frame: expected root values for {skel.root_order}")
    if not frames:
        return np.zeros((0, 3))
    count = len(frames)
    deg = np.deg2rad if skel.angle_deg else (lambda v: v)
    root = dict(zip(skel.root_order, _values(frames, "root", len(skel.root_order)).T))
    zero = np.zeros(count)
    pos = np.stack([root.get(k, zero) for k in ("tx", "ty", "tz")], axis=-1) * skel.scale
    rot_order = "".join(k[1] for k in skel.root_order if k.startswith("r"))
    rot = _euler_batch({k[1]: deg(v) for k, v in root.items() if k.startswith("r")}, rot_order, count)
    for name in _chain(skel, joint):
        bone = skel.bones[name]
        values = _values(frames, name, len(bone.dof))
        angles = {d[1]: deg(values[:, i]) for i, d in enumerate(bone.dof) if d.startswith("r")}
        rot = rot @ (bone.axis @ _euler_batch(angles, "xyz", count) @ bone.axis.T)
        pos = pos + bone.length * skel.scale * (rot @ bone.direction)
    return pos


def wrist_trajectory(
    asf: PathLike, amc: PathLike, *, side: str = "r", rate: float = 120.0, target_rate: float = 20.0
) -> np.ndarray:
    """Wrist positions (T, 3) in metres (end of the ``{side}radius`` bone), resampled from
    ``rate`` to ``target_rate`` Hz by keeping every ``round(rate / target_rate)``-th frame."""
    if side not in ("r", "l"):
        raise UnknownNameError(f"unknown side '{side}'; expected one of: r, l")
    skel = read_asf(asf)
    frames = read_amc(amc)
    step = max(1, int(round(rate / target_rate)))
    return joint_trajectory(skel, frames[::step], f"{side}radius")
