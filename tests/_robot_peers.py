"""Peers for the robot and safety tests: pinocchio (kinematics) and coal (distances) built from
the same URDF, parsed here independently of hrc (xml.etree for the collision elements)."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

pin = __import__("pytest").importorskip("pinocchio")
coal = __import__("pytest").importorskip("coal")


def strip_collisions(xml: str) -> str:
    """The URDF without <collision> and <visual> (urdfdom knows no <capsule>)."""
    xml = re.sub(r"<collision\b.*?</collision>", "", xml, flags=re.S)
    return re.sub(r"<visual\b.*?</visual>", "", xml, flags=re.S)


def pin_model(urdf: Path):
    return pin.buildModelFromXML(strip_collisions(Path(urdf).read_text()))


def rpy_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def coal_shapes(urdf: Path):
    """[(link, 4x4 link->shape, coal geometry)] in document order, meshes as convex hulls."""
    root = ET.parse(urdf).getroot()
    out = []
    for link in root.findall("link"):
        for col in link.findall("collision"):
            o = col.find("origin")
            xyz = [float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
            rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
            t = np.eye(4)
            t[:3, :3] = rpy_matrix(rpy)
            t[:3, 3] = xyz
            g = col.find("geometry")[0]
            if g.tag == "capsule":
                geom = coal.Capsule(float(g.get("radius")), float(g.get("length")))
            elif g.tag == "cylinder":
                geom = coal.Cylinder(float(g.get("radius")), float(g.get("length")))
            elif g.tag == "sphere":
                geom = coal.Sphere(float(g.get("radius")))
            elif g.tag == "box":
                geom = coal.Box(*[float(v) for v in g.get("size").split()])
            elif g.tag == "mesh":
                path = (Path(urdf).parent / g.get("filename")).resolve()
                mesh = coal.MeshLoader().load(str(path), np.ones(3))
                mesh.buildConvexHull(True, "Qt")
                geom = mesh.convex
            else:
                raise ValueError(g.tag)
            out.append((link.get("name"), t, geom))
    return out


def transform(m: np.ndarray):
    return coal.Transform3s(m[:3, :3].copy(), m[:3, 3].copy())


def coal_distance(g1, m1: np.ndarray, g2, m2: np.ndarray) -> float:
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    req.gjk_tolerance = 1e-10
    req.epa_tolerance = 1e-10
    res = coal.DistanceResult()
    return coal.distance(g1, transform(m1), g2, transform(m2), req, res)


def capsule_pose(p0: np.ndarray, p1: np.ndarray) -> tuple[np.ndarray, float]:
    """A coal capsule frame (z along p0->p1, origin at the midpoint) and its length."""
    d = p1 - p0
    length = float(np.linalg.norm(d))
    z = d / length
    a = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
    x = np.cross(a, z)
    x /= np.linalg.norm(x)
    m = np.eye(4)
    m[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    m[:3, 3] = 0.5 * (p0 + p1)
    return m, length


def random_configs(limits: dict, n: int, rng: np.random.Generator) -> np.ndarray:
    lo = np.maximum(limits["lower"], -np.pi)
    hi = np.minimum(limits["upper"], np.pi)
    return rng.uniform(lo, hi, size=(n, len(lo)))
