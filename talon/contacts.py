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

__all__ = ["PadContact", "MIN_NORMAL_FORCE", "aggregate_pad_contacts", "normal_stiffness"]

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


def aggregate_pad_contacts(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    pad_geoms: Sequence[int],
    object_geoms: Sequence[int],
    pad_names: Sequence[str] | None = None,
    min_normal_force: float = MIN_NORMAL_FORCE,
) -> list[PadContact]:
    """Aggregate the current contact points into one :class:`PadContact` per touching pad.

    Args:
        model, data: MuJoCo model and data after ``mj_forward`` or ``mj_step``.
        pad_geoms: Geom id of each pad, in pad-index order.
        object_geoms: Geom ids of the grasped object.
        pad_names: Names reported in ``PadContact.pad`` (default: the geom names).
        min_normal_force: Pads with a summed normal force at most this are skipped [N].

    Returns:
        Active pads only, in pad-index order.
    """
    pad_index = {int(g): i for i, g in enumerate(pad_geoms)}
    objects = {int(g) for g in object_geoms}
    n = len(pad_index)
    fn_sum = np.zeros(n)
    f_sum = np.zeros((n, 3))
    pos_w = np.zeros((n, 3))
    nrm_w = np.zeros((n, 3))
    pen_w = np.zeros(n)
    k_sum = np.zeros(n)
    count = np.zeros(n, dtype=int)
    friction = np.zeros(n)
    buf = np.zeros(6)
    for i in range(data.ncon):
        con = data.contact[i]
        if con.efc_address < 0:
            continue
        g0, g1 = int(con.geom[0]), int(con.geom[1])
        if g1 in objects and g0 in pad_index:
            side, p = 1.0, pad_index[g0]
        elif g0 in objects and g1 in pad_index:
            side, p = -1.0, pad_index[g1]
        else:
            continue
        mujoco.mj_contactForce(model, data, i, buf)
        frame = con.frame.reshape(3, 3)  # rows: normal, t1, t2 (world)
        force = side * (buf[:3] @ frame)  # (3,) hand on object, world
        normal = side * frame[0]  # (3,) into the object
        fn = max(float(buf[0]), 0.0)
        fn_sum[p] += fn
        f_sum[p] += force
        pos_w[p] += fn * con.pos
        nrm_w[p] += fn * normal
        pen_w[p] += fn * -con.dist
        k_sum[p] += normal_stiffness(data, con.efc_address)
        count[p] += 1
        friction[p] = con.friction[0]
    names = (
        list(pad_names)
        if pad_names is not None
        else [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, int(g)) for g in pad_geoms]
    )
    out = []
    for p in range(n):
        if count[p] == 0 or fn_sum[p] <= min_normal_force:
            continue
        normal = nrm_w[p] / np.linalg.norm(nrm_w[p])
        out.append(
            PadContact(
                pad=names[p],
                index=p,
                position=pos_w[p] / fn_sum[p],
                normal=normal,
                force=f_sum[p].copy(),
                friction=float(friction[p]),
                stiffness=float(k_sum[p]),
                points=int(count[p]),
                penetration=float(pen_w[p] / fn_sum[p]),
            )
        )
    return out
