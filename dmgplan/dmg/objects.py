"""The collision geometry (FCL) of the objects on a tray: an :class:`~dmgplan.dmg.obstacles.Obstacle` per object.

:mod:`dmgplan.model.objects` describes an object's shape with plain arrays; this module makes the
obstacle the grippers must not sweep through, once per geometry (kept while the geometry lives).
"""

from __future__ import annotations

import weakref

from dmgplan.dmg.obstacles import Obstacle
from dmgplan.model.objects import ObjectGeometry, TrayObject

_MADE: weakref.WeakKeyDictionary[ObjectGeometry, dict[str, Obstacle]] = weakref.WeakKeyDictionary()


def geometry_obstacle(geometry: ObjectGeometry, name: str) -> Obstacle:
    """The obstacle of a box or mesh geometry (tray frame), made once per (geometry, name)."""
    by_name = _MADE.setdefault(geometry, {})
    ob = by_name.get(name)
    if ob is None:
        if geometry.kind == "box":
            ob = Obstacle.box(geometry.center, geometry.size, rotation=geometry.rotation, name=name)
        else:
            ob = Obstacle._from_arrays(geometry.vertices, geometry.faces, name, "mesh",
                                       {"type": "mesh", "faces": int(len(geometry.faces))})
        by_name[name] = ob
    return ob


def object_obstacle(obj: TrayObject) -> Obstacle:
    """The obstacle of an object on the tray (its geometry, named after it)."""
    return geometry_obstacle(obj.geometry, obj.name)
