"""DMGs of curved surfaces: one component per pinchable smooth region, edges along the curvature.

Test objects from trimesh.creation (millimetres), with the bundled YuMi gripper (50 mm opening,
35 mm reach, symmetric fingers): a round plate (r 150, h 6, 96 sections), a thick disc (r 20,
h 20: its side and its caps) and a 40 mm sphere. The checks are geometric facts of the shapes: a
pinch on a cylinder's side or on a sphere goes through the axis or the centre (the normal is
radial, the opposite contact is diametrically opposite), its width is the diameter of the faceted
shape (between ``2 r cos(pi / sections)`` and ``2 r``), and the nodes of one ring of the side are
joined ring-wise.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
import yaml
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from dmgplan.dmg.build import build_dmg
from dmgplan.dmg.curved import revolution_fit
from dmgplan.model.tray import Tray

STEP = 0.005


def shape(name: str) -> trimesh.Trimesh:
    if name == "round_plate":
        m = trimesh.creation.cylinder(radius=150.0, height=6.0, sections=96)
    elif name == "thick_disc":
        m = trimesh.creation.cylinder(radius=20.0, height=20.0, sections=96)
    else:
        m = trimesh.creation.icosphere(subdivisions=3, radius=20.0)
    m.apply_translation([0.0, 0.0, -m.bounds[0][2]])  # resting on z = 0
    return m


def tray_of(name: str, folder) -> Tray:
    m = shape(name)
    path = folder / f"{name}.stl"
    m.export(path)
    (x0, y0, _), (x1, y1, _) = m.bounds.tolist()
    cfg = {"name": name, "mesh": str(path), "units": "mm", "mass": 0.1, "gripper": "yumi",
           "regions": {1: {"rect": [x0, y0, (x0 + x1) / 2, y1]}, 2: {"rect": [(x0 + x1) / 2, y0, x1, y1]}},
           "start": {1: [x0 + 5, 0.0], 2: [x1 - 5, 0.0]}, "limits": {"payload_kg": 0.5, "torque": 0.3}}
    (folder / f"{name}.yaml").write_text(yaml.safe_dump(cfg))
    return Tray.load(folder / f"{name}.yaml")


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = {}
    folder = tmp_path_factory.mktemp("curved")
    for name in ("round_plate", "thick_disc", "sphere"):
        t = tray_of(name, folder)
        out[name] = (t, build_dmg(t, STEP, math.radians(5)))
    return out


def components(dmg) -> dict[int, np.ndarray]:
    return {int(c): np.flatnonzero(dmg.component == c) for c in np.unique(dmg.component)}


def connected(nodes: np.ndarray, edges: np.ndarray) -> bool:
    """Whether the nodes form one connected subgraph with the edges among them."""
    idx = {int(n): i for i, n in enumerate(nodes)}
    e = np.array([(idx[a], idx[b]) for a, b in edges.tolist() if a in idx and b in idx]).reshape(-1, 2)
    g = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(len(nodes), len(nodes)))
    return connected_components(g, directed=False)[0] == 1


def test_round_plate_one_component_on_the_top_cap_annulus(built):
    tray, dmg = built["round_plate"]
    assert dmg.n_components() == 1
    # symmetric gripper: the cap-to-cap pinch is kept on the top cap; the side (300 mm across) has none
    assert np.allclose(dmg.normals, [0.0, 0.0, 1.0], atol=1e-9)
    assert np.allclose(dmg.positions[:, 2], 0.006, atol=1e-9)
    assert np.allclose(dmg.widths, 0.006, atol=1e-9)
    rho = np.linalg.norm(dmg.positions[:, :2], axis=1)
    # within reach + step of the rim (the 96-gon's inscribed radius is 150 cos(pi/96) mm)
    assert rho.min() >= 0.150 * math.cos(math.pi / 96) - 0.035 - STEP - 1e-9
    # the annulus goes all the way round: nodes in every 10 degree sector
    sector = np.floor(np.degrees(np.arctan2(dmg.positions[:, 1], dmg.positions[:, 0])) % 360 / 10).astype(int)
    assert set(sector.tolist()) == set(range(36))


def test_thick_disc_side_and_caps_are_one_component_each(built):
    tray, dmg = built["thick_disc"]
    comps = components(dmg)
    assert len(comps) == 2
    side = [c for c, n in comps.items() if np.all(np.abs(dmg.normals[n, 2]) < 1e-9)]
    cap = [c for c, n in comps.items() if np.allclose(dmg.normals[n], [0, 0, 1], atol=1e-9)]
    assert len(side) == 1 and len(cap) == 1
    s, c = comps[side[0]], comps[cap[0]]
    # the cap pinch: 20 mm across the caps
    assert np.allclose(dmg.widths[c], 0.020, atol=1e-9) and np.allclose(dmg.positions[c, 2], 0.020)
    # the side pinch goes through the axis: radial normal, diametrically opposite contact
    p = dmg.positions[s]
    radial = p[:, :2] / np.linalg.norm(p[:, :2], axis=1, keepdims=True)
    assert np.allclose(dmg.normals[s, :2], radial, atol=1e-9)
    r_in = 0.020 * math.cos(math.pi / 96)
    assert np.all(np.linalg.norm(p[:, :2], axis=1) >= r_in - 1e-9)
    assert np.all(np.linalg.norm(p[:, :2], axis=1) <= 0.020 + 1e-9)
    assert np.all((dmg.widths[s] >= 2 * r_in - 1e-9) & (dmg.widths[s] <= 0.040 + 1e-9))
    opposite = p - dmg.normals[s] * dmg.widths[s][:, None]
    assert np.allclose(opposite[:, :2], -p[:, :2], atol=2 * (0.020 - r_in))


def test_thick_disc_side_edges_run_round_each_ring(built):
    """Edges along the curvature: each ring of side nodes (one height) is joined all the way round."""
    tray, dmg = built["thick_disc"]
    side = np.flatnonzero(np.abs(dmg.normals[:, 2]) < 1e-9)
    heights = np.round(dmg.positions[side, 2] * 1e6).astype(int)
    # 20 mm of side at 5 mm: 4 rings, each of round(2 pi 20 / 5) = 25 points
    assert len(set(heights.tolist())) == 4
    for h in set(heights.tolist()):
        ring = side[heights == h]
        assert len(np.unique(dmg.point[ring])) == 25
        assert connected(ring, dmg.edges)
        # and the edges join ring neighbours: chord 2 r sin(pi / 25) (about 5 mm), not across the disc
        e = dmg.edges[np.isin(dmg.edges[:, 0], ring) & np.isin(dmg.edges[:, 1], ring)]
        chord = np.linalg.norm(dmg.positions[e[:, 0]] - dmg.positions[e[:, 1]], axis=1)
        assert np.all(chord <= 2 * 0.020 * math.sin(math.pi / 25) + 1e-4)


def test_sphere_one_component_through_the_centre(built):
    tray, dmg = built["sphere"]
    assert dmg.n_components() == 1
    c = np.array([0.0, 0.0, 0.020])
    rel = dmg.positions - c
    r = np.linalg.norm(rel, axis=1)
    assert np.allclose(dmg.normals, rel / r[:, None], atol=1e-9)  # the pinch axis through the centre
    assert np.all(r <= 0.020 + 1e-9) and np.all(r >= 0.0195)
    assert np.all((dmg.widths >= 2 * r.min() - 1e-9) & (dmg.widths <= 0.040 + 1e-9))
    # about one point per step^2 of the sphere's area (4 pi 20^2 / 5^2 = 201)
    n_points = len(np.unique(dmg.point))
    assert abs(n_points - 4 * math.pi * 20**2 / 5**2) <= 0.1 * 201
    assert connected(np.arange(dmg.n_nodes), dmg.edges)


def test_edges_follow_the_surface_not_the_chord(built):
    """On the disc's side an edge's chord cuts 2 r sin^2(dphi / 4) = 0.16 mm into the material, more
    than the 0.1 mm finger clearance: the slide is checked on the surface, so the edges exist."""
    tray, dmg = built["thick_disc"]
    side = np.abs(dmg.normals[:, 2]) < 1e-9
    e = dmg.edges[side[dmg.edges[:, 0]] & side[dmg.edges[:, 1]]]
    same_ring = np.isclose(dmg.positions[e[:, 0], 2], dmg.positions[e[:, 1], 2])
    assert same_ring.sum() >= 4 * 25  # every ring closed


@pytest.mark.parametrize("name, kind", [("thick_disc", "cylinder"), ("sphere", "sphere")])
def test_revolution_fit_finds_the_axis(name, kind):
    m = shape(name)
    side = np.abs(m.face_normals[:, 2]) < 0.99 if kind == "cylinder" else np.ones(len(m.faces), bool)
    fit = revolution_fit(m.triangles_center[side], m.face_normals[side], m.area_faces[side], [0, 0, 1])
    assert fit is not None and fit["kind"] == kind
    assert np.allclose(fit["center"][:2], 0.0, atol=1e-9)
    # measured at the face centres: inside the circle by the facets' sagitta (96 sections: 0.011 mm;
    # icosphere edges of about 2.5 mm on r 20: under 0.1 mm)
    assert (20 * math.cos(math.pi / 96) if kind == "cylinder" else 19.9) - 1e-9 <= fit["radius"] <= 20.0
    if kind == "cylinder":
        assert np.allclose(fit["axis"], [0, 0, 1], atol=1e-9)


def test_a_box_face_is_no_revolution():
    m = trimesh.creation.box([10.0, 20.0, 30.0])
    assert revolution_fit(m.triangles_center, m.face_normals, m.area_faces, [0, 0, 1]) is None
