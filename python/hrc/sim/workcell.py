"""The desktop-assembly work cell (§3.3.1, §3.3.3): layout, objects, hand-over point, camera.

World frame: origin on the table top in front of the person, x away from the person (towards
the robot), y to the person's left, z up; metres. The person stands at x < 0 and works with the
right hand. The part area (the two fans) is on the right, the desktop case in the middle, the
tool area (screwdrivers, scissors) on the robot's side, and the robot hands tools over at a
fixed point above the table. A Kinect-like colour camera (1920 x 1080, pinhole, f = 1050 px)
looks at the table from the robot's side.

Objects have two places: where they lie before the person acts on them (``pickup``) and where
the work on them happens afterwards (``work``): a fan is fetched from the part area and screwed
at its mount on the case; a tool lies in the tool area until the robot brings it to the
hand-over point. The target-object filter is given each object's *interaction point* at every
frame (see :meth:`WorkCell.object_positions`), which a perception system with an object
tracker and the task's knowledge provides.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import numpy as np

from hrc._arrays import finite_position, real_array
from hrc.sim.desktop_task import OBJECTS


@dataclass(frozen=True)
class PinholeCamera:
    """A pinhole camera: world point p -> pixel (u, v) = (f x/z + cx, f y/z + cy).

    The camera frame has z along the optical axis, x to the image right and y to the image
    bottom; ``rotation`` maps world vectors into the camera frame (p_c = R (p_w - position)).

    Parameters
    ----------
    focal
        Focal length in pixels (both axes).
    cx, cy
        Principal point in pixels.
    position
        (3,) optical centre in the world frame, metres.
    rotation
        (3, 3) world-to-camera rotation.
    width, height
        Image size in pixels.
    """

    focal: float
    cx: float
    cy: float
    position: np.ndarray
    rotation: np.ndarray
    width: int = 1920
    height: int = 1080

    @staticmethod
    def look_at(
        position: np.ndarray,
        target: np.ndarray,
        *,
        up: np.ndarray = np.array([0.0, 0.0, 1.0]),
        focal: float = 1050.0,
        width: int = 1920,
        height: int = 1080,
    ) -> "PinholeCamera":
        """A camera at ``position`` whose optical axis points at ``target``.

        Raises
        ------
        hrc.ShapeError, hrc.NonFiniteError
            ``position``, ``target`` or ``up`` not 3 finite real numbers (complex, text,
            ragged or masked values, another shape).
        hrc.InvalidArgumentError
            ``target`` at ``position``, or ``up`` parallel to the optical axis.
        """
        from hrc import InvalidArgumentError

        position = finite_position(position, "position")
        z = finite_position(target, "target") - position
        if np.linalg.norm(z) == 0.0:
            raise InvalidArgumentError("camera target coincides with its position")
        z = z / np.linalg.norm(z)
        x = np.cross(z, finite_position(up, "up"))
        if np.linalg.norm(x) < 1e-9:
            raise InvalidArgumentError("camera 'up' is parallel to the optical axis")
        x = x / np.linalg.norm(x)
        y = np.cross(z, x)
        return PinholeCamera(
            focal=focal,
            cx=width / 2.0,
            cy=height / 2.0,
            position=position,
            rotation=np.stack([x, y, z]),
            width=width,
            height=height,
        )

    def project(self, points: np.ndarray) -> np.ndarray:
        """Project world points (..., 3) to pixels (..., 2); points behind the camera are NaN.

        Raises
        ------
        hrc.ShapeError
            ``points`` not real numbers (complex, text, ragged or masked values) or not of
            shape (..., 3).
        hrc.NonFiniteError
            A point that is not finite (its NaN pixel would read as "behind the camera").
        """
        from hrc import NonFiniteError, ShapeError

        p = real_array(points, "points")
        if p.ndim < 1 or p.shape[-1] != 3:
            raise ShapeError(f"points: expected shape (..., 3), points in the world frame (m), got {p.shape}")
        if not np.isfinite(p).all():
            raise NonFiniteError("points: expected finite points (m)")
        pc = (p - self.position) @ self.rotation.T
        z = pc[..., 2:3]
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = self.focal * pc[..., :2] / z + np.array([self.cx, self.cy])
        return np.where(z > 1e-6, uv, np.nan)


@dataclass(frozen=True)
class WorkCell:
    """The layout of the desktop-assembly work cell.

    Attributes
    ----------
    pickup
        Object name -> (3,) position where it lies before the person acts on it.
    work
        Object name -> (3,) position where the person works on it afterwards.
    handover
        (3,) the robot's hand-over point.
    rest
        (3,) the person's right-hand rest position.
    cable_axis
        (3,) unit direction of the cable bundle (taping circles are normal to it).
    camera
        The Kinect-like colour camera.
    """

    pickup: dict[str, np.ndarray]
    work: dict[str, np.ndarray]
    handover: np.ndarray
    rest: np.ndarray
    cable_axis: np.ndarray
    camera: PinholeCamera = field(
        default_factory=lambda: PinholeCamera.look_at(
            np.array([1.25, 0.05, 0.85]), np.array([0.3, 0.0, 0.1])
        )
    )

    @property
    def objects(self) -> tuple[str, ...]:
        return OBJECTS

    def object_positions(self, acted: dict[str, bool], delivered: dict[str, bool]) -> np.ndarray:
        """(n_o, 3) interaction points of the objects in :data:`OBJECTS` order.

        Parameters
        ----------
        acted
            Object -> whether the person has already picked it up (fans) or been handed it
            (tools): its interaction point is then its work place.
        delivered
            Tool -> whether the robot holds it at the hand-over point now.
        """
        out = np.empty((len(OBJECTS), 3))
        for i, name in enumerate(OBJECTS):
            if delivered.get(name, False):
                out[i] = self.handover
            elif acted.get(name, False):
                out[i] = self.work[name]
            else:
                out[i] = self.pickup[name]
        return out


def default_workcell() -> WorkCell:
    """The work cell used by the simulated subjects (a table 1 m deep, 1.2 m wide)."""
    cables = np.array([0.30, 0.14, 0.12])
    pickup = {
        "cpu_fan": np.array([0.14, -0.46, 0.03]),
        "system_fan": np.array([0.50, -0.32, 0.03]),
        "cables": cables,
        # The tape's loose end hangs on the cable bundle, a hand's width from the bundle's centre.
        "tape": cables + np.array([0.0, 0.13, 0.0]),
        # The tool area lies by the robot, away from the hand-over point on the person's left.
        "screwdriver_a": np.array([0.85, -0.05, 0.02]),
        "screwdriver_b": np.array([0.85, -0.15, 0.02]),
        "scissors": np.array([0.85, -0.25, 0.02]),
    }
    work = dict(pickup)
    work["cpu_fan"] = np.array([0.30, -0.08, 0.16])
    work["system_fan"] = np.array([0.45, 0.00, 0.12])
    # A handed-over tool is in the person's hand, at the place of the work it serves.
    work["screwdriver_a"] = work["cpu_fan"]
    work["screwdriver_b"] = work["system_fan"]
    work["scissors"] = pickup["tape"]
    return WorkCell(
        pickup=pickup,
        work=work,
        handover=np.array([0.48, 0.34, 0.28]),
        rest=np.array([0.05, -0.18, 0.10]),
        cable_axis=np.array([1.0, 0.0, 0.0]),
    )
