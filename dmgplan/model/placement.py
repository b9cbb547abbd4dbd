"""Where a tray config places its tray for a robot: the ``robot`` block of a tray YAML.

A tray whose frame is not at its middle (the L plate's is at the hole in its elbow) or whose start
grasps need the arms to come from above (the handle tray's handle bars) is not reachable at a
robot's one default tray pose. Its config may then name its own placement::

    robot:
      tray_pose: {xyz: [240, 0, 250], rpy: [0, 0, -45]}   # the tray frame in the robot base frame
      arms: [right, left]                                  # the arms of gripper 1 and 2

``tray_pose`` is a pose as the config's ``pose`` (lengths in the file's ``units``, angles in
degrees, extrinsic x-y-z); ``arms`` names the arm of gripper 1 and of gripper 2 (the robot's own
names; YuMi: ``right``, ``left``). Both are optional. The block is for the bundled robot (a URDF's
base and arms are not the ones it was written for). ``dmgplan joints`` and ``balance --robot`` use it
where the user gives neither a tray pose nor arms (a pose is written for its arms), say so, and
record it (``tray_pose.source: tray config``); a given tray pose always wins.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

PLACEMENT_KEYS = {"tray_pose", "arms"}


@dataclass(frozen=True)
class RobotPlacement:
    """A tray config's placement for a robot.

    Attributes
    ----------
    tray_pose : ndarray, shape (4, 4), or None
        The tray frame in the robot base frame (m).
    arms : (str, str) or None
        The arm of gripper 1 and of gripper 2.
    source : str
        The config file.
    """

    tray_pose: np.ndarray | None = None
    arms: tuple[str, str] | None = None
    source: str = field(default="", compare=False)

    def to_dict(self) -> dict[str, Any]:
        return {**({} if self.tray_pose is None else {"tray_pose": self.tray_pose.tolist()}),
                **({} if self.arms is None else {"arms": list(self.arms)}), "source": self.source}


def read_placement(reader, length_scale: float) -> RobotPlacement | None:
    """The ``robot`` block of a tray config (a :class:`~dmgplan.model.reader.ConfigReader`), or None."""
    r = reader.sub("robot", required=False)
    if r is None:
        return None
    r.check_keys(PLACEMENT_KEYS)
    pose = r.pose("tray_pose", length_scale) if r.has("tray_pose") else None
    arms = None
    if r.has("arms"):
        v = r.raw("arms")
        if not (isinstance(v, list) and len(v) == 2 and all(isinstance(a, str) and a for a in v) and v[0] != v[1]):
            raise r.fail("arms", "two different arm names, of gripper 1 and 2 (e.g. [right, left])", v)
        arms = (v[0], v[1])
    return RobotPlacement(pose, arms, reader.source)
