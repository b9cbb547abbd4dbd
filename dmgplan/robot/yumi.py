"""The bundled ABB YuMi (IRB 14000): its URDF, end-effector frames, tool offset and tray pose.

``trays/robots/yumi.urdf`` (package ``dmgplan_trays``) is a kinematics-only model written for
dmgplan: the joint origins, axes and limits of the public YuMi description (the
``yumi_description`` package), the root link ``yumi_body``, two 7-joint arms (``yumi_joint_1_r``
... ``yumi_joint_7_r``, ``yumi_joint_1_l`` ... ``yumi_joint_7_l``; in chain order 1, 2, 7, 3, 4, 5,
6), the wrist links ``yumi_link_7_r/l`` and the gripper bases ``gripper_r_base/l_base`` mounted
on them.

Tool offset
-----------
The grasp frame of a plan (origin at finger 1's contact, ``z`` the outward normal, ``x`` towards
the palm) in the wrist link ``yumi_link_7_*``, derived from the description's gripper mounting and
dmgplan's finger model (``trays/grippers/yumi.yaml``):

- the gripper base sits on link 7 at ``z = 0.007 m``, turned by pi about ``z``;
- the finger joints sit on the gripper base at ``z = 0.0837 m`` (the palm face); the fingers
  close along the gripper base's ``x`` axis;
- the contact lies ``reach = 0.035 m`` beyond the palm face along the fingers (the gripper model's
  contact-to-palm distance, :meth:`dmgplan.model.gripper.GripperModel.reach`), half the pinched
  width ``w`` off the gripper's centre plane, on the side of finger ``gripper_r_finger_r``.

So ``tool = (w/2, 0, 0.007 + 0.0837 + 0.035) m = (w/2, 0, 0.1257) m``, ``rpy = (0, pi/2, 0)``
(the grasp ``x`` is ``-z`` of link 7, its ``z`` is ``+x`` of link 7); for the 5 mm paper tray
``w/2 = 0.0025 m``.

Tray pose
---------
:data:`DEFAULT_TRAY_POSE`: the tray's centre 0.40 m in front of the body origin, on its centre
line, 0.10 m above it, turned by +90 deg about the vertical so that the tray's ``-x`` end (gripper 1
in the bundled trays) faces the right arm and its ``+x`` end the left arm.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np

NAME = "yumi"
ROOT = "yumi_body"
EE = {"right": "yumi_link_7_r", "left": "yumi_link_7_l"}
"""End-effector frame of each arm."""
DEFAULT_ARMS = ("right", "left")
"""Arms of gripper 1 and 2."""

GRIPPER_BASE_Z = 0.007
"""Gripper base on link 7 (m, description's mounting)."""
FINGER_JOINT_Z = 0.0837
"""Finger joints on the gripper base (m, description)."""

DEFAULT_TRAY_POSE = (0.40, 0.0, 0.10, 0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5))
"""Tray pose in ``yumi_body`` (x y z qx qy qz qw) at which the bundled examples are reachable."""


def urdf_path() -> Path:
    """Absolute path of the bundled YuMi URDF."""
    import dmgplan_trays

    return (Path(dmgplan_trays.__file__).parent / "robots" / "yumi.urdf").resolve()


@functools.lru_cache(maxsize=1)
def bundled_reach() -> float:
    """Contact-to-palm distance (m) of the bundled YuMi gripper model (``trays/grippers/yumi.yaml``)."""
    from dmgplan.model.gripper import load_gripper

    return load_gripper("yumi").reach()


def tool_offset(half_width: float, reach: float | None = None) -> tuple[float, ...]:
    """The tool offset ``X Y Z R P Y`` (m, rad) of the grasp frame in ``yumi_link_7_*``.

    Parameters
    ----------
    half_width : float
        Half the pinched width (m): the contact's distance from the gripper's centre plane.
    reach : float, optional
        Contact-to-palm distance (m); default the bundled YuMi gripper model's.
    """
    if reach is None:
        reach = bundled_reach()
    return (float(half_width), 0.0, GRIPPER_BASE_Z + FINGER_JOINT_Z + float(reach), 0.0, math.pi / 2, 0.0)


def plan_half_width(plan) -> float:
    """Half the pinched width of a plan (m): the start contact's distance to its grasp point."""
    s = plan.get("start", {}).get("1", {})
    try:
        p, g, n = (np.asarray(s[k], dtype=float) for k in ("position", "grasp_point", "normal"))
    except (KeyError, TypeError, ValueError):
        return 0.0025
    return float(abs((p - g) @ (n / np.linalg.norm(n))))
