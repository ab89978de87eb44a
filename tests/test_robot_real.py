"""The real ROS-Industrial FANUC LR Mate 200iD/7L description (binary STL collision meshes)
against pinocchio (kinematics) and coal (distances to the meshes' convex hulls)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import hrc
from hrc.safety import lrmate200id7l

from _robot_peers import capsule_pose, coal, coal_distance, coal_shapes, pin, pin_model, random_configs


@pytest.fixture(scope="module")
def fanuc(real_data):
    folder = real_data / "robots" / "fanuc_lrmate200id"
    return folder, hrc.Robot.from_urdf(folder / "urdf" / "lrmate200id7l_expanded.urdf")


def test_real_description_loads_with_its_published_numbers(fanuc):
    folder, robot = fanuc
    kin = json.loads((folder / "lrmate200id7l_kinematics.json").read_text())
    moving = [j for j in kin["joints"] if j["type"] != "fixed"]
    assert robot.joint_names == [j["name"] for j in moving]
    np.testing.assert_allclose(robot.limits["lower"], [j["limit_lower_rad"] for j in moving])
    np.testing.assert_allclose(robot.limits["velocity"], [j["velocity_rad_s"] for j in moving])
    assert len(robot.shape_names) == 7  # one convex hull per link mesh


def test_real_fk_matches_pinocchio_and_ours_matches_shipped(fanuc):
    folder, robot = fanuc
    urdf = folder / "urdf" / "lrmate200id7l_expanded.urdf"
    model = pin_model(urdf)
    data = model.createData()
    q = random_configs(robot.limits, 20, np.random.default_rng(8))
    ours = robot.fk(q)
    shipped = lrmate200id7l().fk(q)
    for b in range(len(q)):
        pin.forwardKinematics(model, data, q[b])
        pin.updateFramePlacements(model, data)
        for link in robot.link_names:
            np.testing.assert_allclose(ours[link][b], data.oMf[model.getFrameId(link)].homogeneous, atol=1e-9)
        # The shipped URDF is written from the same numbers: identical kinematics.
        for link in ("link_6", "flange", "tool0"):
            np.testing.assert_allclose(shipped[link][b], ours[link][b], atol=1e-12)


def test_real_mesh_hull_distances_match_coal(fanuc):
    folder, robot = fanuc
    urdf = folder / "urdf" / "lrmate200id7l_expanded.urdf"
    model = pin_model(urdf)
    data = model.createData()
    shapes = coal_shapes(urdf)
    rng = np.random.default_rng(9)
    checked = 0
    for q in random_configs(robot.limits, 8, rng):
        centre = rng.uniform([0.2, -0.5, 0.1], [0.9, 0.5, 1.0], size=(4, 3))
        half = rng.normal(size=(4, 3)) * 0.1
        caps = hrc.Capsules(centre - half, centre + half, rng.uniform(0.03, 0.1, 4))
        ours = robot.distance(q, caps).matrix
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        for s, (link, local, geom) in enumerate(shapes):
            m1 = data.oMf[model.getFrameId(link)].homogeneous @ local
            for h in range(4):
                m2, length = capsule_pose(caps.p0[h], caps.p1[h])
                ref = coal_distance(geom, m1, coal.Capsule(caps.radius[h], length), m2)
                if ref > 1e-4:
                    assert ours[s, h] == pytest.approx(ref, abs=1e-6)
                    checked += 1
                else:
                    assert ours[s, h] <= 1e-6
    assert checked > 100


def test_real_description_needs_its_meshes(real_data, tmp_path):
    src = (real_data / "robots" / "fanuc_lrmate200id" / "urdf" / "lrmate200id7l_expanded.urdf").read_text()
    (tmp_path / "moved.urdf").write_text(src)
    with pytest.raises(hrc.UrdfError, match="base_link"):
        hrc.Robot.from_urdf(tmp_path / "moved.urdf")
