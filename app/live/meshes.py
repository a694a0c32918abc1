"""Triangle meshes of the MuJoCo model's own geoms, merged per body and colour.

The page draws exactly what the simulator simulates: each body's visible geoms (boxes,
spheres, capsules, cylinders, ellipsoids, and the meshes a URDF robot's visuals are) are
tessellated in the body frame and merged into one mesh per body and colour, so the scene
update is one pose per body. Geoms of the groups a robot does not draw (a URDF's collision
hulls, ``SimNames.drawn_groups``) are left out.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

G = mujoco.mjtGeom
CLUSTER_CELLS_M = (0.006, 0.009, 0.012, 0.018, 0.025)  # grids a drawn mesh's vertices are merged on [m], finest first
TRIANGLE_BUDGET = 25_000  # what Chromium's software renderer draws at a usable rate on 2 loaded cores


@dataclass(frozen=True)
class BodyMesh:
    """One body's merged geoms of one colour, vertices in the body frame [m]."""

    body: int
    name: str
    vertices: np.ndarray  # (V, 3) float32
    faces: np.ndarray  # (F, 3) uint32
    rgb: tuple[int, int, int]


def _sphere(n_lat: int = 10, n_lon: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """A unit UV sphere; rows of vertices from the north pole (z = 1) to the south pole."""
    theta = np.linspace(0.0, np.pi, n_lat + 1)
    phi = np.linspace(0.0, 2 * np.pi, n_lon, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    v = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1).reshape(-1, 3)
    return v, _grid_faces(n_lat + 1, n_lon)


def _grid_faces(rows: int, cols: int) -> np.ndarray:
    """Two triangles per cell of a grid of vertices wrapped around in the column direction."""
    f = []
    for i in range(rows - 1):
        for j in range(cols):
            a, b = i * cols + j, i * cols + (j + 1) % cols
            c, d = a + cols, b + cols
            f += [(a, c, b), (b, c, d)]
    return np.array(f)


def _box(half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    v = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float) * half
    f = np.array(
        [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
         (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    )  # fmt: skip
    return v, f


def _capsule(radius: float, half_length: float) -> tuple[np.ndarray, np.ndarray]:
    """A capsule along z: a sphere's hemispheres pulled apart; the band between is the side."""
    v, f = _sphere(10, 16)
    v = v * radius
    v[:, 2] += np.where(v[:, 2] > 1e-9, half_length, -half_length)
    return v, f


def _cylinder(radius: float, half_length: float) -> tuple[np.ndarray, np.ndarray]:
    """A capped cylinder along z: a four-row sphere whose two rings are moved onto the caps."""
    v, f = _sphere(3, 16)
    r = np.hypot(v[:, 0], v[:, 1])
    ring = r > 1e-9
    v[ring, :2] *= (radius / r[ring])[:, None]
    v[:, 2] = np.sign(v[:, 2]) * half_length
    return v, f


def geom_triangles(m: mujoco.MjModel, g: int, cell: float = CLUSTER_CELLS_M[0]) -> tuple[np.ndarray, np.ndarray] | None:
    """The geom's triangles in its own frame (a mesh's merged on a grid of ``cell`` [m]), or
    None for a type not drawn (plane, height field)."""
    t, size = m.geom_type[g], m.geom_size[g]
    if t == G.mjGEOM_MESH:
        k = m.geom_dataid[g]
        v = m.mesh_vert[m.mesh_vertadr[k] : m.mesh_vertadr[k] + m.mesh_vertnum[k]]
        f = m.mesh_face[m.mesh_faceadr[k] : m.mesh_faceadr[k] + m.mesh_facenum[k]]
        return cluster(v.astype(float), f.astype(np.int64), cell)
    if t == G.mjGEOM_BOX:
        return _box(size)
    if t == G.mjGEOM_SPHERE:
        v, f = _sphere()
        return v * size[0], f
    if t == G.mjGEOM_ELLIPSOID:
        v, f = _sphere()
        return v * size, f
    if t == G.mjGEOM_CAPSULE:
        return _capsule(float(size[0]), float(size[1]))
    if t == G.mjGEOM_CYLINDER:
        return _cylinder(float(size[0]), float(size[1]))
    return None


def cluster(v: np.ndarray, f: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """A lighter mesh for drawing: vertices merged on a grid of ``cell`` [m] (each cell's mean)
    and the triangles that collapsed dropped; the shape stays within ``cell`` of the original.
    On a 6 mm grid the G1's visual meshes go from 290 000 triangles to 64 000."""
    keys, inverse = np.unique(np.floor(v / cell).astype(np.int64), axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    merged = np.zeros((len(keys), 3))
    np.add.at(merged, inverse, v)
    merged /= np.bincount(inverse, minlength=len(keys))[:, None]
    faces = inverse[f]
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    faces = np.unique(faces[keep], axis=0)
    return merged, faces


def _rot(quat_wxyz: np.ndarray) -> np.ndarray:
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, quat_wxyz)
    return r.reshape(3, 3)


def body_meshes(
    m: mujoco.MjModel, drawn_groups: tuple[int, ...] = (0, 1, 2), budget: int = TRIANGLE_BUDGET
) -> list[BodyMesh]:
    """Every robot body's visible geoms (alpha > 0, in ``drawn_groups``), merged per body and
    colour, their meshes on the finest grid of :data:`CLUSTER_CELLS_M` that keeps the robot
    within ``budget`` triangles (the biped: 3 900 at 6 mm, the G1 14 500 at 18 mm, the Talos 24 600 at 25 mm)."""
    for cell in CLUSTER_CELLS_M:
        out = _body_meshes(m, drawn_groups, cell)
        if sum(len(b.faces) for b in out) <= budget:
            break
    return out


def _body_meshes(m: mujoco.MjModel, drawn_groups: tuple[int, ...], cell: float) -> list[BodyMesh]:
    groups: dict[tuple[int, tuple[int, int, int]], list[tuple[np.ndarray, np.ndarray]]] = {}
    for g in range(m.ngeom):
        b = int(m.geom_bodyid[g])
        rgba = m.geom_rgba[g]
        if b == 0 or rgba[3] <= 0.0 or int(m.geom_group[g]) not in drawn_groups:
            continue
        tri = geom_triangles(m, g, cell)
        if tri is None:
            continue
        v, f = tri
        v = v @ _rot(m.geom_quat[g]).T + m.geom_pos[g]
        rgb = tuple(round(float(c) * 255) for c in rgba[:3])
        groups.setdefault((b, rgb), []).append((v, f))
    out = []
    for (b, rgb), parts in groups.items():
        verts, faces, n = [], [], 0
        for v, f in parts:
            verts.append(v)
            faces.append(f + n)
            n += len(v)
        out.append(
            BodyMesh(
                b,
                m.body(b).name,
                np.concatenate(verts).astype(np.float32),
                np.concatenate(faces).astype(np.uint32),
                rgb,
            )
        )
    return out
