"""The visual geometry of a hand scene: what a viewer draws and where it is at each step.

:class:`VisualGeometry` lists a model's visible geoms (alpha > 0) once, with their static
description (:meth:`~VisualGeometry.describe`), and gives their world poses at any state in one
compiled call (:meth:`~VisualGeometry.poses`). :class:`talon.sim.TalonSim` exposes them as
``geometry()`` and ``geom_poses()``.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numba
import numpy as np

from .model import HandIds

__all__ = ["GEOM_TYPES", "VisualGeometry", "geom_quats"]

GEOM_TYPES = {
    int(mujoco.mjtGeom.mjGEOM_PLANE): "plane",
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
    int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "ellipsoid",
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
    int(mujoco.mjtGeom.mjGEOM_MESH): "mesh",
}
"""MuJoCo geom type code -> the name :meth:`VisualGeometry.describe` reports (others: the code)."""


@numba.njit(cache=True, nogil=True)
def geom_quats(xquat: np.ndarray, bodies: np.ndarray, local: np.ndarray) -> np.ndarray:
    """World orientation ``xquat[bodies[i]] * local[i]`` of each geom (Hamilton product, wxyz).

    Args:
        xquat: Every body's world orientation, wxyz (MuJoCo's ``data.xquat``). Shape (nbody, 4).
        bodies: Body id of each geom. Shape (k,) int64.
        local: Each geom's orientation in its body, wxyz (``model.geom_quat``). Shape (k, 4).

    Returns:
        Shape (k, 4), wxyz.
    """
    out = np.empty((bodies.shape[0], 4))
    for i in range(bodies.shape[0]):
        a = xquat[bodies[i]]
        b = local[i]
        out[i, 0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3]
        out[i, 1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2]
        out[i, 2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1]
        out[i, 3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]
    return out


class VisualGeometry:
    """The visible geoms of a model (``geom_rgba`` alpha > 0), in geom-id order.

    Args:
        model: The MuJoCo model.
        ids: The hand's elements in the model (for the pad index of each geom).
    """

    def __init__(self, model: mujoco.MjModel, ids: HandIds) -> None:
        self.model = model
        self.ids = ids
        self.geoms = np.flatnonzero(model.geom_rgba[:, 3] > 0.0)
        """Geom id of each visible geom. Shape (k,) int."""
        self._bodies = np.asarray(model.geom_bodyid[self.geoms], dtype=np.int64)
        self._local_quats = np.array(model.geom_quat[self.geoms], dtype=float)  # in the body, wxyz

    def describe(self) -> list[dict[str, Any]]:
        """Static description of every visible geom, in :meth:`poses` order.

        Each dict: ``body`` and ``name`` (MuJoCo names), ``type`` (``"box"``, ``"capsule"``,
        ``"cylinder"``, ...), ``size`` (MuJoCo's size: box half-extents; capsule/cylinder
        radius and half-length along the geom's z axis) [m], ``rgba``, ``geom_id`` and ``pad``
        (the pad index 0..5 or ``None``); a mesh also ``vertices`` (v, 3) [m, in the geom's frame,
        as MuJoCo stores them] and ``faces`` (f, 3) int (vertex indices of each triangle).
        """
        m = self.model
        pads = {g: i for i, g in enumerate(self.ids.pads)}
        out = []
        for g in self.geoms:
            g = int(g)
            out.append(
                {
                    "body": mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g])),
                    "name": mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}",
                    "type": GEOM_TYPES.get(int(m.geom_type[g]), str(int(m.geom_type[g]))),
                    "size": m.geom_size[g].copy(),
                    "rgba": m.geom_rgba[g].copy(),
                    "geom_id": g,
                    "pad": pads.get(g),
                }
            )
            mesh = int(m.geom_dataid[g])
            if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH and mesh >= 0:
                v0, nv = int(m.mesh_vertadr[mesh]), int(m.mesh_vertnum[mesh])
                f0, nf = int(m.mesh_faceadr[mesh]), int(m.mesh_facenum[mesh])
                out[-1]["vertices"] = np.array(m.mesh_vert[v0 : v0 + nv], dtype=np.float32)
                out[-1]["faces"] = np.array(m.mesh_face[f0 : f0 + nf], dtype=np.uint32)
        return out

    def poses(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """World poses of the :meth:`describe` geoms in ``data``: positions (k, 3) [m], quats wxyz (k, 4).

        A geom's orientation is its body's (``xquat``) times its constant one in the body
        (``geom_quat``), the product MuJoCo turns into ``geom_xmat``; one compiled call.
        """
        return data.geom_xpos[self.geoms], geom_quats(data.xquat, self._bodies, self._local_quats)
