"""The robot description hrc ships: the FANUC LR Mate 200iD/7L.

The URDF lives inside the package (``hrc/urdf/lrmate200id7l.urdf``) so that a non-editable
``pip install`` carries it; the repository's top-level ``urdf/lrmate200id7l.urdf`` is a symlink
to it (the wheel does not need the symlink, the repository keeps the documented path).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from hrc._core import Robot

#: File name of the shipped LR Mate 200iD/7L description.
LRMATE_URDF = "lrmate200id7l.urdf"


def lrmate200id7l_urdf() -> Path:
    """Path of the shipped LR Mate 200iD/7L URDF (capsule collision geometry).

    Returns
    -------
    pathlib.Path
        A real file inside the installed package.
    """
    return Path(str(resources.files("hrc") / "urdf" / LRMATE_URDF))


def lrmate200id7l() -> Robot:
    """The LR Mate 200iD/7L loaded from :func:`lrmate200id7l_urdf` (6 dof, 8 capsules enclosing the arm's meshes).

    Returns
    -------
    hrc.Robot
        A new robot model on every call.

    Raises
    ------
    hrc.UrdfError, hrc.FileReadError
        Only for a broken installation (the shipped file missing or altered), as
        :meth:`hrc.Robot.from_urdf`.
    """
    return Robot.from_urdf(lrmate200id7l_urdf())
