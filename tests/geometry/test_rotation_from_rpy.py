"""``rotation_from_rpy`` is scipy's extrinsic x-y-z rotation (the URDF convention), and hand-derived turns."""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from dmgplan.geometry.frames import rotation_from_rpy


def test_it_is_scipys_extrinsic_xyz_rotation():
    rng = np.random.default_rng(3)
    for rpy in rng.uniform(-math.pi, math.pi, size=(200, 3)):
        assert np.allclose(rotation_from_rpy(rpy), Rotation.from_euler("xyz", rpy).as_matrix(), atol=1e-15)


def test_hand_derived_turns():
    # yaw 90 deg: x -> y, y -> -x
    assert np.allclose(rotation_from_rpy([0, 0, math.pi / 2]), [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    # roll 90 deg then yaw 90 deg (extrinsic: Rz @ Rx): z -> -y -> x
    R = rotation_from_rpy([math.pi / 2, 0, math.pi / 2])
    assert np.allclose(R @ [0, 0, 1], [1, 0, 0], atol=1e-15)
    # pitch 90 deg: x -> -z
    assert np.allclose(rotation_from_rpy([0, math.pi / 2, 0]) @ [1, 0, 0], [0, 0, -1], atol=1e-15)
