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
import numba
import numpy as np

__all__ = [
    "PadContact",
    "PadContactArrays",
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
        pad: Pad (contact geom) name, e.g. the talon's ``"thumb_inner_pad"``.
        index: Pad index in the hand description's contact order (the talon's 0..5: the paper's).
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


@dataclass(frozen=True, eq=False)
class PadContactArrays:
    """The active pads' contacts as arrays, one row per pad in pad-index order (SI units).

    The same values as the :class:`PadContact` list of the step (row ``r`` is ``contacts[r]``),
    for consumers that stack them anyway (the snapshot, the recorder).

    Attributes:
        index: Pad index of each row. Shape (k,) int.
        position: Normal-force-weighted centroids. Shape (k, 3) [m].
        normal: Unit normals into the block. Shape (k, 3) [-].
        force: Forces of the hand on the block. Shape (k, 3) [N].
        friction: Sliding friction coefficients. Shape (k,) [-].
        stiffness: Normal stiffness of each pad. Shape (k,) [N/m].
        points: MuJoCo contact points aggregated. Shape (k,) int.
        penetration: Normal-force-weighted penetration depths. Shape (k,) [m].
        checked: True when the reader checked that every value is finite and every friction and
            stiffness is > 0 (what a :class:`robustness.GraspSnapshot` requires of them).

    The arrays are read-only and C-contiguous.
    """

    index: np.ndarray
    position: np.ndarray
    normal: np.ndarray
    force: np.ndarray
    friction: np.ndarray
    stiffness: np.ndarray
    points: np.ndarray
    penetration: np.ndarray
    checked: bool = False

    def __len__(self) -> int:
        return self.index.shape[0]

    @classmethod
    def empty(cls) -> PadContactArrays:
        """No active pad."""
        return cls._readonly(np.zeros(0, dtype=np.int64), *(np.zeros((0, 3)) for _ in range(3)),
                             np.zeros(0), np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(0))  # fmt: skip

    @classmethod
    def _readonly(cls, *fields: np.ndarray) -> PadContactArrays:
        """Made of these arrays, made read-only (as the reader's: compiled consumers see one type)."""
        for a in fields:
            a.flags.writeable = False
        return cls(*fields)

    @classmethod
    def stack(cls, contacts: Sequence[PadContact]) -> PadContactArrays:
        """The arrays of a list of contacts (row ``r`` is ``contacts[r]``)."""
        k = len(contacts)

        def rows(name: str) -> np.ndarray:
            return np.array([getattr(c, name) for c in contacts], dtype=float).reshape(k, 3)

        def column(name: str, dtype: type) -> np.ndarray:
            return np.array([getattr(c, name) for c in contacts], dtype=dtype).reshape(k)

        return cls._readonly(
            column("index", np.int64),
            rows("position"),
            rows("normal"),
            rows("force"),
            column("friction", float),
            column("stiffness", float),
            column("points", np.int64),
            column("penetration", float),
        )


@numba.njit(cache=True, nogil=True)
def _aggregate(
    geom: np.ndarray,
    efc_address: np.ndarray,
    dim: np.ndarray,
    frame: np.ndarray,
    pos: np.ndarray,
    dist: np.ndarray,
    friction: np.ndarray,
    efc_force: np.ndarray,
    efc_kbip: np.ndarray,
    efc_r: np.ndarray,
    role: np.ndarray,
    n_pads: int,
    local: np.ndarray,
    min_normal_force: float,
) -> tuple:
    """Aggregate MuJoCo's contact points into one row per active pad (see the module docstring).

    ``role[g]`` is 0 for a geom that is neither a pad nor the object, ``1 + p`` for pad ``p``,
    ``n_pads + 1`` for the object. ``local`` holds the contact-frame forces [normal, t1, t2] of
    every point (from ``mj_contactForce``), or has no rows: then each point's are its first
    ``efc_force`` rows (elliptic cones; a frictionless point has its normal row only).

    Returns:
        The :class:`PadContactArrays` fields of the active pads (increasing pad index: index,
        position, normal, force, friction, stiffness, points, penetration), then whether every
        value is finite and every friction and stiffness > 0.
    """
    acc = np.zeros((n_pads, 12))  # force (3), fn * position (3), fn * dist, fn * normal (3), fn, K I / R
    count = np.zeros(n_pads, dtype=np.int64)
    mu = np.zeros(n_pads)
    given = local.shape[0] > 0
    obj = n_pads + 1
    for i in range(geom.shape[0]):
        adr = efc_address[i]
        if adr < 0:
            continue
        r0 = role[geom[i, 0]]
        r1 = role[geom[i, 1]]
        if 1 <= r0 <= n_pads and r1 == obj:
            p = r0 - 1
            side = 1.0  # MuJoCo's normal points from geom[0] (the pad) into geom[1] (the object)
        elif r0 == obj and 1 <= r1 <= n_pads:
            p = r1 - 1
            side = -1.0
        else:
            continue
        if given:
            f0, f1, f2 = local[i, 0], local[i, 1], local[i, 2]
        elif dim[i] >= 3:
            f0, f1, f2 = efc_force[adr], efc_force[adr + 1], efc_force[adr + 2]
        else:
            f0, f1, f2 = efc_force[adr], 0.0, 0.0
        fn = max(f0, 0.0)
        a = acc[p]
        for j in range(3):
            # frame rows: normal, t1, t2 (world); turned so that the normal points into the object
            a[j] += side * (f0 * frame[i, j] + f1 * frame[i, 3 + j] + f2 * frame[i, 6 + j])
            a[3 + j] += fn * pos[i, j]
            a[7 + j] += fn * side * frame[i, j]
        a[6] += fn * dist[i]
        a[10] += fn
        a[11] += efc_kbip[adr, 0] * efc_kbip[adr, 2] / efc_r[adr]  # see normal_stiffness
        count[p] += 1
        mu[p] = friction[i, 0]
    k = 0
    for p in range(n_pads):
        if count[p] > 0 and acc[p, 10] > min_normal_force:
            k += 1
    # One C-contiguous array per field, whatever k (the compiled consumers see the same types).
    index = np.empty(k, dtype=np.int64)
    points = np.empty(k, dtype=np.int64)
    position = np.empty((k, 3))
    normal = np.empty((k, 3))
    force = np.empty((k, 3))
    mu_out = np.empty(k)
    stiffness = np.empty(k)
    penetration = np.empty(k)
    r = 0
    valid = True
    for p in range(n_pads):
        a = acc[p]
        fn = a[10]
        if count[p] == 0 or not fn > min_normal_force:
            continue
        nn = np.sqrt(a[7] * a[7] + a[8] * a[8] + a[9] * a[9])
        for j in range(3):
            position[r, j] = a[3 + j] / fn
            normal[r, j] = a[7 + j] / nn
            force[r, j] = a[j]
            valid = valid and np.isfinite(position[r, j]) and np.isfinite(normal[r, j]) and np.isfinite(force[r, j])
        mu_out[r] = mu[p]
        stiffness[r] = a[11]
        penetration[r] = -a[6] / fn  # penetration = -dist
        valid = valid and np.isfinite(penetration[r]) and mu[p] > 0.0 and a[11] > 0.0 and np.isfinite(a[11])
        index[r] = p
        points[r] = count[p]
        r += 1
    return index, position, normal, force, mu_out, stiffness, points, penetration, valid


class PadContactReader:
    """Aggregates a model's contact points into per-pad contacts, in one compiled call per step.

    What depends on the model only is tabulated once here: each geom's role (a pad, the object,
    neither). :meth:`read_arrays` hands MuJoCo's contact arrays to a compiled loop over the
    points (:func:`_aggregate`), which sums each pad's points in MuJoCo's order.

    Args:
        model: The MuJoCo model.
        pad_geoms: Geom id of each pad, in pad-index order.
        object_geoms: Geom ids of the grasped object (none of them a pad).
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
        n = self.n_pads = len(pad_geoms)
        pads = np.asarray(pad_geoms, dtype=np.int64)
        objects = np.asarray(object_geoms, dtype=np.int64)
        if np.intersect1d(pads, objects).size:
            raise ValueError(f"pad_geoms {pads.tolist()} and object_geoms {objects.tolist()} must not overlap")
        # Role of each geom: 0 neither, 1 + p pad p, n + 1 the object.
        self._role = np.zeros(model.ngeom, dtype=np.int32)
        self._role[pads] = 1 + np.arange(n)
        self._role[objects] = n + 1
        self.names = (
            list(pad_names)
            if pad_names is not None
            else [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, int(g)) for g in pad_geoms]
        )
        self.min_normal_force = float(min_normal_force)
        # Elliptic cones: a point's first efc_force rows are its contact-frame force; otherwise
        # (pyramids) mj_contactForce decodes them.
        self._elliptic = model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        self._no_local = np.zeros((0, 3))
        self._empty = PadContactArrays.empty()

    def read(self, data: mujoco.MjData) -> list[PadContact]:
        """The active pads now (after ``mj_forward`` or ``mj_step``), in pad-index order."""
        return self.contacts(self.read_arrays(data))

    def contacts(self, arrays: PadContactArrays) -> list[PadContact]:
        """The :class:`PadContact` of each row of ``arrays``."""
        names = self.names
        return [
            PadContact(
                pad=names[p],
                index=p,
                position=position,
                normal=normal,
                force=force,
                friction=friction,
                stiffness=stiffness,
                points=points,
                penetration=penetration,
            )
            for p, position, normal, force, friction, stiffness, points, penetration in zip(
                arrays.index.tolist(),
                arrays.position,
                arrays.normal,
                arrays.force,
                arrays.friction.tolist(),
                arrays.stiffness.tolist(),
                arrays.points.tolist(),
                arrays.penetration.tolist(),
                strict=True,
            )
        ]

    def read_arrays(self, data: mujoco.MjData) -> PadContactArrays:
        """The active pads now as arrays (the rows of :meth:`read`), read-only."""
        if data.ncon == 0:
            return self._empty
        con = data.contact
        local = self._no_local if self._elliptic else self._contact_forces(data)
        *fields, checked = _aggregate(
            con.geom,
            con.efc_address,
            con.dim,
            con.frame,
            con.pos,
            con.dist,
            con.friction,
            data.efc_force,
            data.efc_KBIP,
            data.efc_R,
            self._role,
            self.n_pads,
            local,
            self.min_normal_force,
        )
        if fields[0].shape[0] == 0:
            return self._empty
        for a in fields:
            a.flags.writeable = False
        return PadContactArrays(*fields, checked)

    def _contact_forces(self, data: mujoco.MjData) -> np.ndarray:
        """Contact-frame forces [normal, t1, t2] of every point from ``mj_contactForce``. Shape (ncon, 3) [N]."""
        out = np.zeros((data.ncon, 3))
        buf = np.zeros(6)
        for i in range(data.ncon):
            mujoco.mj_contactForce(self.model, data, i, buf)
            out[i] = buf[:3]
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
