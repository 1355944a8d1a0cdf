"""Per-pad contacts: MuJoCo's contact points aggregated into the paper's hard-finger contacts.

A box pad touching an edge of the block produces several MuJoCo contact points (two, one at each
end of the touching segment). The Instrumented Talon's tactile pad reports one contact location
per pad, so the bridge aggregates every active point of a (pad, block) pair into one contact:

* ``force``: the sum of the points' forces, world frame, the force the *hand applies on the
  block* (the paper's ``t``; pushing means ``force . normal > 0``);
* ``position``: the normal-force-weighted centroid of the points [m];
* ``normal``: the normal-force-weighted mean of the points' normals, unit, pointing *into the
  block*;
* ``stiffness``: the pad's normal stiffness [N/m], the sum over its points (springs in parallel)
  of MuJoCo's static soft-contact stiffness ``k = K * I / R`` (see :func:`normal_stiffness`).

MuJoCo facts used (mujoco >= 3): ``contact.frame`` rows are the normal and the two tangents in
world coordinates, the normal points from ``geom[0]`` to ``geom[1]`` and ``mj_contactForce`` gives
the force ``geom[0]`` exerts on ``geom[1]`` in that frame; which geom comes first is decided by
geom type, so the side of the block is checked for each point. Points with ``efc_address < 0``
are excluded from the solver and skipped.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

__all__ = [
    "PadContact",
    "PadContactReader",
    "MIN_NORMAL_FORCE",
    "aggregate_pad_contacts",
    "normal_stiffness",
]

MIN_NORMAL_FORCE = 1e-9
"""A pad whose summed normal force is at most this is reported inactive (detached) [N]."""


@dataclass(frozen=True, eq=False)
class PadContact:
    """One pad's contact with the block, in the paper's conventions (world frame, SI units).

    Attributes:
        pad: Pad geom name, e.g. ``"thumb_inner_pad"``.
        index: Pad index 0..5 in the paper's contact order.
        position: Contact point, normal-force-weighted centroid. Shape (3,) [m].
        normal: Unit normal pointing into the block. Shape (3,) [-].
        force: Force of the hand on the block (summed over points). Shape (3,) [N].
        friction: Sliding friction coefficient MuJoCo uses for the pair [-].
        stiffness: Normal stiffness of the pad measured from MuJoCo's solver [N/m].
        points: Number of MuJoCo contact points aggregated [-].
        penetration: Normal-force-weighted penetration depth (positive when overlapping) [m].
    """

    pad: str
    index: int
    position: np.ndarray
    normal: np.ndarray
    force: np.ndarray
    friction: float
    stiffness: float = float("nan")
    points: int = 1
    penetration: float = 0.0

    @property
    def normal_force(self) -> float:
        """Component of the force along the inward normal (the paper's ``p_z``) [N]."""
        return float(self.force @ self.normal)

    @property
    def tangential_force(self) -> np.ndarray:
        """Force component in the pad's tangent plane. Shape (3,) [N]."""
        return self.force - self.normal_force * self.normal


def normal_stiffness(data: mujoco.MjData, efc_row: int) -> float:
    """Static normal stiffness of one MuJoCo contact point [N/m].

    At rest MuJoCo's soft constraint gives ``R f = a_ref = -K I (pos - margin)`` for the normal
    row (``K`` the solref stiffness [1/s^2], ``I`` the solimp impedance at the current
    penetration, ``R`` the row's regulariser [1/kg]), so the point acts as a spring of stiffness
    ``K I / R``. It scales with the contact's effective mass through ``R``.
    """
    K, _, I, _ = data.efc_KBIP[efc_row]
    return float(K * I / data.efc_R[efc_row])


class PadContactReader:
    """Aggregates a model's contact points into per-pad contacts, vectorised over points.

    Args:
        model: The MuJoCo model.
        pad_geoms: Geom id of each pad, in pad-index order.
        object_geoms: Geom ids of the grasped object.
        pad_names: Names reported in ``PadContact.pad`` (default: the geom names).
        min_normal_force: Pads with a summed normal force at most this are skipped [N].
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        pad_geoms: Sequence[int],
        object_geoms: Sequence[int],
        pad_names: Sequence[str] | None = None,
        min_normal_force: float = MIN_NORMAL_FORCE,
    ) -> None:
        self.model = model
        self.n_pads = len(pad_geoms)
        self._pad_of = np.full(model.ngeom, -1, dtype=int)  # (ngeom,) pad index or -1
        self._pad_of[np.asarray(pad_geoms, dtype=int)] = np.arange(self.n_pads)
        self._is_object = np.zeros(model.ngeom, dtype=bool)  # (ngeom,)
        self._is_object[np.asarray(object_geoms, dtype=int)] = True
        self.names = (
            list(pad_names)
            if pad_names is not None
            else [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, int(g)) for g in pad_geoms]
        )
        self.min_normal_force = min_normal_force
        self._elliptic = model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC

    def read(self, data: mujoco.MjData) -> list[PadContact]:
        """The active pads now (after ``mj_forward`` or ``mj_step``), in pad-index order."""
        ncon = data.ncon
        if ncon == 0:
            return []
        con = data.contact
        geom = con.geom  # (ncon, 2)
        adr = con.efc_address  # (ncon,)
        pad0, pad1 = self._pad_of[geom[:, 0]], self._pad_of[geom[:, 1]]
        obj0, obj1 = self._is_object[geom[:, 0]], self._is_object[geom[:, 1]]
        side = np.where(obj1 & (pad0 >= 0), 1.0, np.where(obj0 & (pad1 >= 0), -1.0, 0.0))
        use = np.flatnonzero((adr >= 0) & (side != 0.0))
        if use.size == 0:
            return []
        side = side[use]
        pad = np.where(side > 0, pad0[use], pad1[use])  # (m,)
        local = self._local_forces(data, use, adr[use], con.dim[use])  # (m, 3) normal, t1, t2
        frame = con.frame[use].reshape(-1, 3, 3)  # (m, 3, 3) rows: normal, t1, t2
        force = side[:, None] * np.einsum("ck,ckj->cj", local, frame)  # (m, 3) on the object
        normal = side[:, None] * frame[:, 0]  # (m, 3) into the object
        fn = np.maximum(local[:, 0], 0.0)  # (m,)
        a = adr[use]
        k = data.efc_KBIP[a, 0] * data.efc_KBIP[a, 2] / data.efc_R[a]  # (m,) [N/m], see normal_stiffness
        n = self.n_pads
        count = np.bincount(pad, minlength=n)
        fn_sum = np.bincount(pad, fn, minlength=n)
        k_sum = np.bincount(pad, k, minlength=n)
        pen = np.bincount(pad, fn * -con.dist[use], minlength=n)
        f_sum, pos_w, nrm_w = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
        np.add.at(f_sum, pad, force)
        np.add.at(pos_w, pad, fn[:, None] * con.pos[use])
        np.add.at(nrm_w, pad, fn[:, None] * normal)
        friction = np.zeros(n)
        friction[pad] = con.friction[use, 0]
        out = []
        for p in np.flatnonzero((count > 0) & (fn_sum > self.min_normal_force)):
            out.append(
                PadContact(
                    pad=self.names[p],
                    index=int(p),
                    position=pos_w[p] / fn_sum[p],
                    normal=nrm_w[p] / np.linalg.norm(nrm_w[p]),
                    force=f_sum[p],
                    friction=float(friction[p]),
                    stiffness=float(k_sum[p]),
                    points=int(count[p]),
                    penetration=float(pen[p] / fn_sum[p]),
                )
            )
        return out

    def _local_forces(self, data, use, adr, dim) -> np.ndarray:
        """Contact-frame forces [normal, t1, t2] of the used points. Shape (m, 3) [N]."""
        if self._elliptic and np.all(dim >= 3):
            # Elliptic cones: the solver's rows are the contact-frame force itself.
            return data.efc_force[adr[:, None] + np.arange(3)]
        out = np.zeros((use.size, 3))
        buf = np.zeros(6)
        for row, i in enumerate(use):
            mujoco.mj_contactForce(self.model, data, int(i), buf)
            out[row] = buf[:3]
        return out


def aggregate_pad_contacts(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    pad_geoms: Sequence[int],
    object_geoms: Sequence[int],
    pad_names: Sequence[str] | None = None,
    min_normal_force: float = MIN_NORMAL_FORCE,
) -> list[PadContact]:
    """Aggregate the current contact points into one :class:`PadContact` per touching pad.

    A one-off :class:`PadContactReader`; build the reader once to aggregate every step.

    Returns:
        Active pads only, in pad-index order.
    """
    return PadContactReader(model, pad_geoms, object_geoms, pad_names, min_normal_force).read(data)
