"""CMU ASF/AMC reader: forward kinematics checked against the BVH twin of trial 01_01."""

from __future__ import annotations

import numpy as np
import pytest

import hrc
from hrc.sim import cmu


def _bvh_positions(path, frame_indices):
    """Plain BVH forward kinematics (independent oracle): joint name -> (len(frames), 3)."""
    tokens = path.read_text().split()
    i = 0
    joints = []  # (name, parent index, offset, channels)
    stack = []
    while tokens[i] != "MOTION":
        t = tokens[i]
        if t in ("ROOT", "JOINT"):
            joints.append([tokens[i + 1], stack[-1] if stack else -1, None, []])
            i += 2
        elif t == "End":
            joints.append(["_end", stack[-1], None, []])
            i += 2
        elif t == "{":
            stack.append(len(joints) - 1)
            i += 1
        elif t == "}":
            stack.pop()
            i += 1
        elif t == "OFFSET":
            joints[stack[-1]][2] = np.array([float(v) for v in tokens[i + 1 : i + 4]])
            i += 4
        elif t == "CHANNELS":
            n = int(tokens[i + 1])
            joints[stack[-1]][3] = tokens[i + 2 : i + 2 + n]
            i += 2 + n
        else:
            i += 1
    n_frames = int(tokens[i + 2])
    data = np.array([float(v) for v in tokens[i + 6 :]]).reshape(n_frames, -1)

    def r(axis, deg):
        c, s = np.cos(np.deg2rad(deg)), np.sin(np.deg2rad(deg))
        return {
            "X": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "Y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "Z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]),
        }[axis]

    out = {j[0]: [] for j in joints}
    for f in frame_indices:
        col = 0
        glob = []
        for name, parent, offset, channels in joints:
            t = offset.copy()
            rot = np.eye(3)
            for ch in channels:
                v = data[f, col]
                col += 1
                if ch.endswith("position"):
                    t = t + v * np.eye(3)["XYZ".index(ch[0])]
                else:
                    rot = rot @ r(ch[0], v)  # intrinsic, in the listed order
            if parent < 0:
                glob.append((rot, t))
            else:
                pr, pt = glob[parent]
                glob.append((pr @ rot, pt + pr @ t))
            out[name].append(glob[-1][1])
    return {k: np.array(v) for k, v in out.items()}


def test_fk_matches_bvh_twin(real_data):
    base = real_data / "human_motion" / "cmu"
    skel = cmu.read_asf(base / "01.asf")
    frames = cmu.read_amc(base / "01_01.amc")
    assert len(frames) == 2751
    picks = [0, 400, 1234, 2750]
    bvh = _bvh_positions(base / "01_01.bvh", [p + 1 for p in picks])  # BVH frame 0 is a T-pose
    # The BVH twin (a common CMU conversion) drops the length of the ``thorax`` bone: its
    # ``Neck`` and ``RightShoulder``/``LeftShoulder`` sit at ``Spine1`` with zero offset.
    # Lower-body joints must match as they are; upper-body joints must match once the
    # thorax vector (as our FK rotates it) is removed, which still checks every rotation of
    # the arm chains.
    lower = {"root": "Hips", "lfemur": "LeftLeg", "ltibia": "LeftFoot", "rtibia": "RightFoot",
             "lowerback": "Spine", "upperback": "Spine1"}
    upper = {"rclavicle": "RightArm", "rhumerus": "RightForeArm", "rradius": "RightHand",
             "lhumerus": "LeftForeArm", "lradius": "LeftHand", "upperneck": "Head"}
    for k, p in enumerate(picks):
        fk = cmu.forward_kinematics(skel, frames[p])
        thorax = fk["thorax"] - fk["upperback"]
        assert np.linalg.norm(thorax) == pytest.approx(2.06488 * skel.scale, rel=1e-6)
        for bone, joint in lower.items():
            theirs = bvh[joint][k] * skel.scale
            assert np.linalg.norm(fk[bone] - theirs) < 1e-3, (bone, p, fk[bone], theirs)
        for bone, joint in upper.items():
            theirs = bvh[joint][k] * skel.scale
            assert np.linalg.norm(fk[bone] - thorax - theirs) < 1e-3, (bone, p, fk[bone], theirs)


def test_units_and_wrist_trajectory(real_data):
    base = real_data / "human_motion" / "cmu"
    skel = cmu.read_asf(base / "02.asf")
    assert skel.scale == pytest.approx(0.056444, rel=1e-4)
    w = cmu.wrist_trajectory(base / "02.asf", base / "02_01.amc")
    assert w.shape == (len(range(0, 343, 6)), 3)
    # a walking adult: the wrist moves at under 5 m/s between 20 Hz samples, and its height
    # (CMU y is up) stays between 0.3 m and 1.8 m
    speed = np.linalg.norm(np.diff(w, axis=0), axis=1) * 20.0
    assert speed.max() < 5.0
    assert 0.3 < w[:, 1].min() and w[:, 1].max() < 1.8
    # the forearm keeps its length in every frame
    frames = cmu.read_amc(base / "02_01.amc")[:50]
    for f in frames:
        fk = cmu.forward_kinematics(skel, f)
        assert np.linalg.norm(fk["rradius"] - fk["rhumerus"]) == pytest.approx(
            skel.bones["rradius"].length * skel.scale, rel=1e-9
        )


def test_bad_files(tmp_path):
    with pytest.raises(hrc.FileReadError):
        cmu.read_asf(tmp_path / "missing.asf")
    bad = tmp_path / "bad.amc"
    bad.write_text("no frames here\n")
    with pytest.raises(hrc.FileReadError):
        cmu.read_amc(bad)
    asf = tmp_path / "x.asf"
    asf.write_text(":units\n  length 0.45\n:bonedata\n  begin\n     name a\n     direction 1 0 zz\n  end\n")
    with pytest.raises(hrc.HrcError):
        cmu.read_asf(asf)


def test_unknown_joint(real_data):
    base = real_data / "human_motion" / "cmu"
    skel = cmu.read_asf(base / "01.asf")
    with pytest.raises(hrc.UnknownNameError):
        cmu.joint_trajectory(skel, cmu.read_amc(base / "01_01.amc")[:2], "tail")


@pytest.mark.parametrize("asf, amc", [("01.asf", "01_01.amc"), ("02.asf", "02_01.amc")])
def test_joint_trajectory_is_the_per_frame_kinematics(real_data, asf, amc):
    """The batched chain against forward_kinematics frame by frame, for every bone."""
    base = real_data / "human_motion" / "cmu"
    skel = cmu.read_asf(base / asf)
    frames = cmu.read_amc(base / amc)[::37]
    per_frame = [cmu.forward_kinematics(skel, f) for f in frames]
    for joint in ("root", *skel.bones):
        want = np.array([fk[joint] for fk in per_frame])
        np.testing.assert_allclose(cmu.joint_trajectory(skel, frames, joint), want, rtol=0, atol=1e-12)
    # a frame without a bone's values (its dofs at zero) and one without the root
    partial = [{k: v for k, v in frames[0].items() if k != "rhumerus"}]
    np.testing.assert_allclose(cmu.joint_trajectory(skel, partial, "rradius"),
                               cmu.forward_kinematics(skel, partial[0])["rradius"][None], atol=1e-12)
    with pytest.raises(hrc.ShapeError, match="root"):
        cmu.joint_trajectory(skel, [{"rhumerus": np.zeros(3)}], "rradius")
    assert cmu.joint_trajectory(skel, [], "rradius").shape == (0, 3)


# ---- bad input: small synthetic ASF/AMC files -----------------------------------------------

# root -> rhumerus (2) -> rradius (1) -> rwrist (0.5), all along +x at rest; ``length 0.0254``
# makes one file unit one metre, so the wrist (end of rradius) is at root + (3, 0, 0).
ASF = """\
# synthetic skeleton
:version 1.10
:name test
:units
  mass 1.0
  length 0.0254
  angle deg
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name rhumerus
     direction 1 0 0
     length 2
     axis 0 0 0  XYZ
    dof rx ry rz
    limits (-180.0 180.0)
           (-180.0 180.0)
           (-180.0 180.0)
  end
  begin
     id 2
     name rradius
     direction 1 0 0
     length 1
     axis 0 0 0  XYZ
    dof rx
    limits (-10.0 170.0)
  end
  begin
     id 3
     name rwrist
     direction 1 0 0
     length 0.5
     axis 0 0 0  XYZ
    dof ry
    limits (-180.0 0.0)
  end
:hierarchy
  begin
    root rhumerus
    rhumerus rradius
    rradius rwrist
  end
"""

AMC = """\
:FULLY-SPECIFIED
:DEGREES
1
root 1 0 0 0 0 0
rhumerus 0 0 0
rradius 0
rwrist 0
2
root 1 0 0 0 0 0
rhumerus 0 0 90
rradius 10
rwrist 0
"""


def _edit(text, subs):
    for old, new in subs:
        assert old in text, old  # guards the test itself against a typo
        text = text.replace(old, new)
    return text


def _files(tmp_path, asf=(), amc=()):
    """The synthetic ASF/AMC pair with the (old, new) substitutions applied."""
    a, m = tmp_path / "t.asf", tmp_path / "t.amc"
    a.write_text(_edit(ASF, asf))
    m.write_text(_edit(AMC, amc))
    return a, m


class _Budget(dict):
    """A bones dict that stops a runaway traversal, so a cycle fails the test instead of hanging
    it (the unchecked ``parent_first`` looped for ever on one)."""

    left = 1000

    def __getitem__(self, key):
        self.left -= 1
        if self.left < 0:
            raise RuntimeError("hierarchy traversal does not stop")
        return super().__getitem__(key)


@pytest.mark.parametrize("hierarchy, match", [
    ("rradius rwrist rhumerus", "parent"),                    # a loop back up the chain
    ("rradius rwrist rradius", "parent"),                     # a bone its own descendant
    ("rradius rwrist\n    rwrist rradius", "parent"),         # ... two lines down
    ("rradius\n    rwrist rwrist", "not connected"),          # a loop cut off from the root
])
def test_hierarchy_cycle_is_refused(tmp_path, hierarchy, match):
    asf, amc = _files(tmp_path, asf=[("rradius rwrist", hierarchy)])
    with pytest.raises(hrc.FileReadError, match=match):
        cmu.read_asf(asf)
    with pytest.raises(hrc.FileReadError, match=match):
        cmu.wrist_trajectory(asf, amc)  # read_asf refuses it at once: no FK loop is entered


def test_hierarchy_two_parents_is_refused(tmp_path):
    asf, _ = _files(tmp_path, asf=[("root rhumerus", "root rhumerus rwrist")])
    with pytest.raises(hrc.FileReadError, match="rwrist.*parent"):
        cmu.read_asf(asf)
    asf, _ = _files(tmp_path, asf=[("root rhumerus", "root rhumerus rhumerus")])
    with pytest.raises(hrc.FileReadError, match="rhumerus.*parent"):
        cmu.read_asf(asf)


def test_parent_first_detects_a_cycle_in_a_built_skeleton(tmp_path):
    asf, amc = _files(tmp_path)
    skel = cmu.read_asf(asf)
    skel.bones = _Budget(skel.bones)
    skel.bones["rwrist"].children.append("rhumerus")
    with pytest.raises(hrc.InvalidArgumentError, match="rhumerus.*twice"):
        skel.parent_first()
    with pytest.raises(hrc.InvalidArgumentError):
        cmu.joint_trajectory(skel, cmu.read_amc(amc), "rradius")


@pytest.mark.parametrize("data", [
    ASF.replace("synthetic", "synth\xe9tic").encode("latin-1"),
    ASF.encode("utf-16"),
    bytes(range(256)) * 4,
], ids=["latin-1", "utf-16", "binary"])
def test_non_utf8_files(tmp_path, data):
    for name, read in (("t.asf", cmu.read_asf), ("t.amc", cmu.read_amc)):
        (tmp_path / name).write_bytes(data)
        with pytest.raises(hrc.FileReadError, match="UTF-8"):
            read(tmp_path / name)


def test_hierarchy_names_an_undefined_bone(tmp_path):
    asf, amc = _files(tmp_path, asf=[("rradius rwrist", "rradius rwrist ghost")])
    with pytest.raises(hrc.FileReadError, match="'ghost'.*expected a bone"):
        cmu.wrist_trajectory(asf, amc)
    asf, amc = _files(tmp_path, asf=[("rradius rwrist", "ghost rwrist")])
    with pytest.raises(hrc.FileReadError, match="'ghost'"):
        cmu.read_asf(asf)


def test_wrist_chain_bone_missing_from_hierarchy(tmp_path):
    asf, amc = _files(tmp_path, asf=[("rhumerus rradius\n", ""), ("rradius rwrist\n", "")])
    with pytest.raises(hrc.FileReadError, match="not connected.*rradius, rwrist"):
        cmu.wrist_trajectory(asf, amc)
    # the same for a skeleton built (or edited) in code
    skel = cmu.read_asf(_files(tmp_path)[0])
    skel.bones["rhumerus"].children.clear()
    with pytest.raises(hrc.UnknownNameError, match="rradius.*not connected"):
        cmu.joint_trajectory(skel, cmu.read_amc(amc), "rradius")
    skel.bones["rhumerus"].children.append("ghost")
    with pytest.raises(hrc.UnknownNameError, match="ghost"):
        cmu.forward_kinematics(skel, cmu.read_amc(amc)[0])


@pytest.mark.parametrize("old, new, match", [
    ("length 0.0254", "length 0", "units 'length'"),
    ("length 0.0254", "length -0.45", "units 'length'"),
    ("length 0.0254", "length 1e-320", "units 'length'"),       # scale 0.0254 / u overflows
    ("length 0.0254", "length nan", "finite"),
    ("length 0.0254", "length", "needs 1 number"),
    ("length 1\n", "length nan\n", "finite"),
    ("length 1\n", "length inf\n", "finite"),
    ("length 1\n", "length -1\n", "'length' must be >= 0"),
    ("direction 1 0 0\n     length 1\n", "direction nan inf -inf\n     length 1\n", "finite"),
    ("axis 0 0 0  XYZ\n    dof rx\n", "axis 0 nan 0  XYZ\n    dof rx\n", "finite"),
    ("axis 0 0 0  XYZ\n    dof rx\n", "axis 0 0 inf\n    dof rx\n", "finite"),
])
def test_bad_numbers_in_asf(tmp_path, old, new, match):
    asf, amc = _files(tmp_path, asf=[(old, new)])
    with pytest.raises(hrc.FileReadError, match=match):
        cmu.read_asf(asf)
    with pytest.raises(hrc.FileReadError, match=match):
        cmu.wrist_trajectory(asf, amc)


def test_zero_length_bone_is_kept_and_amc_non_finite_refused(tmp_path):
    # the spec allows a 0-length bone: the wrist then sits at the elbow
    asf, amc = _files(tmp_path, asf=[("length 1\n", "length 0\n")])
    np.testing.assert_allclose(cmu.wrist_trajectory(asf, amc, target_rate=120.0),
                               [[3.0, 0, 0], [1.0, 2.0, 0]], atol=1e-12)
    for old, new in (("rradius 10", "rradius nan"), ("root 1 0 0 0 0 0\nrhumerus 0 0 90",
                                                      "root 1e999 0 0 0 0 0\nrhumerus 0 0 90")):
        asf, amc = _files(tmp_path, amc=[(old, new)])
        with pytest.raises(hrc.FileReadError, match="line .*finite"):
            cmu.read_amc(amc)


def test_non_finite_frames_built_in_code(tmp_path):
    asf, amc = _files(tmp_path)
    skel = cmu.read_asf(asf)
    frame = {"root": np.array([np.nan, 0, 0, 0, 0, 0])}
    with pytest.raises(hrc.NonFiniteError, match="rradius"):
        cmu.joint_trajectory(skel, [frame], "rradius")


@pytest.mark.parametrize("direction", ["1 0", "1 0 0 0"])
def test_direction_needs_three_components(tmp_path, direction):
    asf, amc = _files(tmp_path, asf=[("direction 1 0 0\n     length 1\n",
                                      f"direction {direction}\n     length 1\n")])
    with pytest.raises(hrc.FileReadError, match="'direction' needs 3"):
        cmu.wrist_trajectory(asf, amc)


@pytest.mark.parametrize("kwargs, match", [
    (dict(target_rate=0), "target_rate must be a finite number > 0"),
    (dict(target_rate=-20.0), "target_rate must be"),
    (dict(rate=float("nan")), "rate must be"),
    (dict(rate=float("inf")), "rate must be"),
    (dict(rate=-120.0), "rate must be"),
    (dict(rate="120"), "rate must be"),
    (dict(target_rate=240.0), "must not exceed rate"),
])
def test_rates_are_checked(tmp_path, kwargs, match):
    asf, amc = _files(tmp_path)
    with pytest.raises(hrc.InvalidArgumentError, match=match):
        cmu.wrist_trajectory(asf, amc, **kwargs)


@pytest.mark.parametrize("old, new, match", [
    ("axis 0 0 0  XYZ\n    dof rx\n", "axis 0 0  XYZ\n    dof rx\n", "'axis' needs 3 number"),
    ("axis 0 0 0  XYZ\n    dof rx\n", "axis 0 0 0  QQQ\n    dof rx\n", "permutation of XYZ"),
    ("axis 0 0 0  XYZ\n    dof rx\n", "axis 0 0 0 0 XYZ\n    dof rx\n", "'axis' needs 3 number"),
    ("dof rx\n", "dof rq\n", "'dof' needs distinct tokens among rx ry rz"),
    ("dof rx\n", "dof rx rx\n", "'dof' needs distinct"),
    ("dof rx\n", "dof tx\n", "'dof' needs"),   # translations are not animated by the FK
    ("order TX TY TZ RX RY RZ", "order TX TY TZ RX RY RQ", "'order' needs"),
    ("order TX TY TZ RX RY RZ", "order TX TX TZ RX RY RZ", "'order' needs"),
    ("angle deg", "angle grad", "deg or rad"),
    ("name rwrist", "name rradius", "new bone name"),          # a duplicate bone name
    ("name rwrist", "name root", "new bone name"),
    ("  end\n  begin\n     id 3", "  begin\n     id 3", "'begin' inside a bone"),
    ("     axis 0 0 0  XYZ\n    dof ry", "    dof ry", "without axis"),
])
def test_bad_asf_lines(tmp_path, old, new, match):
    asf, amc = _files(tmp_path, asf=[(old, new)])
    with pytest.raises(hrc.FileReadError, match=match):
        cmu.read_asf(asf)


def test_truncated_asf(tmp_path):
    asf = tmp_path / "t.asf"
    asf.write_text(ASF[: ASF.index("    dof rx\n")])
    with pytest.raises(hrc.FileReadError, match="ends inside a bone"):
        cmu.read_asf(asf)


@pytest.mark.parametrize("old, new, match", [
    ("\n2\n", "\n3\n", "frame 3 follows frame 1; expected frame 2"),
    ("rradius 10\n", "", r"frame 2 lacks \['rradius'\]"),          # one frame misses a bone
    ("rwrist 0\n2\n", "rwrist 0\nrradius 0\n2\n", "'rradius' listed twice in frame 1"),
    ("rradius 10\n", "rradius\n", "'rradius' has no values"),
    (":DEGREES\n", ":DEGREES\nroot 0 0 0 0 0 0\n", "before the first frame"),
    ("rradius 10\n", "rradius 1O\n", "line 11: 'rradius' needs numbers"),
    ("\n2\n", "\n\u0662\n", "no values"),  # a non-ASCII digit is no frame number
])
def test_bad_amc(tmp_path, old, new, match):
    _, amc = _files(tmp_path, amc=[(old, new)])
    with pytest.raises(hrc.FileReadError, match=match):
        cmu.read_amc(amc)


def test_amc_values_do_not_match_the_skeleton(tmp_path):
    # a value count other than the bone's dofs (the old code cut or zero-padded it)
    asf, amc = _files(tmp_path, amc=[("rradius 10", "rradius 10 20")])
    with pytest.raises(hrc.ShapeError, match="'rradius' has 2 values; expected 1 .*rx"):
        cmu.wrist_trajectory(asf, amc, target_rate=120.0)
    skel, frames = cmu.read_asf(asf), cmu.read_amc(amc)
    with pytest.raises(hrc.ShapeError, match="'rradius' has 2 values"):
        cmu.forward_kinematics(skel, frames[1])
    # a wrist-chain bone absent from every frame (the old code took it as zero angles)
    asf, amc = _files(tmp_path, amc=[("rhumerus 0 0 0\n", ""), ("rhumerus 0 0 90\n", "")])
    with pytest.raises(hrc.ShapeError, match="no values for rhumerus"):
        cmu.wrist_trajectory(asf, amc)
    # root values other than the ASF root order
    asf, amc = _files(tmp_path, amc=[("root 1 0 0 0 0 0\nrhumerus 0 0 90",
                                      "root 1 0 0 0 0 0 5\nrhumerus 0 0 90")])
    with pytest.raises(hrc.ShapeError, match="frame index 1: bone 'root' has 7 values; expected 6"):
        cmu.joint_trajectory(cmu.read_asf(asf), cmu.read_amc(amc), "rradius")
