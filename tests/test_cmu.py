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
