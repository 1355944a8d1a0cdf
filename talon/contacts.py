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
from typing import Any

import mujoco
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
    """

    index: np.ndarray
    position: np.ndarray
    normal: np.ndarray
    force: np.ndarray
    friction: np.ndarray
    stiffness: np.ndarray
    points: np.ndarray
    penetration: np.ndarray

    def __len__(self) -> int:
        return self.index.shape[0]

    @classmethod
    def empty(cls) -> PadContactArrays:
        """No active pad."""
        z, z3 = np.zeros(0), np.zeros((0, 3))
        return cls(np.zeros(0, dtype=np.int64), z3, z3, z3, z, z, np.zeros(0, dtype=np.int64), z)

    @classmethod
    def stack(cls, contacts: Sequence[PadContact]) -> PadContactArrays:
        """The arrays of a list of contacts (row ``r`` is ``contacts[r]``)."""
        k = len(contacts)

        def rows(name: str) -> np.ndarray:
            return np.array([getattr(c, name) for c in contacts], dtype=float).reshape(k, 3)

        def column(name: str, dtype: type) -> np.ndarray:
            return np.array([getattr(c, name) for c in contacts], dtype=dtype).reshape(k)

        return cls(
            index=column("index", np.int64),
            position=rows("position"),
            normal=rows("normal"),
            force=rows("force"),
            friction=column("friction", float),
            stiffness=column("stiffness", float),
            points=column("points", np.int64),
            penetration=column("penetration", float),
        )


# Columns of the per-point table of PadContactReader.read_arrays (each summed over a pad's points).
_FORCE = slice(0, 3)  # force on the object [N]
_FN_POSITION = slice(3, 6)  # fn * position [N m]
_FN_DIST = 6  # fn * dist (the signed distance, < 0 when penetrating) [N m]
_FN_NORMAL = slice(7, 10)  # fn * normal into the object [N]
_FN = 10  # fn, the clamped normal force [N]
_STIFFNESS = 11  # K I / R [N/m]


@dataclass(frozen=True, eq=False)
class _Layout:
    """What :meth:`PadContactReader.read_arrays` needs of a contact list's structure.

    It depends only on which geoms touch (``contact.geom``), which points the solver uses
    (``contact.efc_address``) and their dimensions (``contact.dim``), the ``key``; the contact
    list of a held grasp keeps the same structure from step to step.

    Attributes:
        key: The bytes of ``geom``, ``efc_address`` and ``dim``.
        use: Indices of the used pad-object points in the contact list, ``None`` when all are.
        adr: ``efc_address`` of the used points. Shape (m,).
        rows: ``efc_force`` rows [normal, t1, t2] of each used point (elliptic cones), or
            ``None`` (``mj_contactForce``). Shape (m, 3).
        side: +1 when the point's frame normal points into the object, else -1. Shape (m, 1, 1).
        total: (pad x point) matrix of ones, a row per pad with points. Shape (p, m).
        pads: Pad index of each row of ``total``. Shape (p,).
        count: Number of points of each of those pads. Shape (p,).
        last: The last used point of each of those pads. Shape (p,).
    """

    key: bytes
    use: np.ndarray | None
    adr: np.ndarray
    rows: np.ndarray | None
    side: np.ndarray
    total: np.ndarray
    pads: np.ndarray
    count: np.ndarray
    last: np.ndarray


class PadContactReader:
    """Aggregates a model's contact points into per-pad contacts, vectorised over points.

    What depends on the model only is tabulated once here: each geom's role (a pad, the object,
    neither) and, for each pair of roles, which pad a contact point belongs to and on which
    side of it the object is; what depends on the contact list's structure only (which used
    point belongs to which pad, see :class:`_Layout`) is kept while that structure stays the
    same. :meth:`read_arrays` then costs a fixed number of numpy operations per step, whatever
    the number of points: the sums over each pad's points are one product of a (pad x point)
    matrix of ones with a table of the points' quantities.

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
        self._role = np.zeros(model.ngeom, dtype=np.int64)
        self._role[pads] = 1 + np.arange(n)
        self._role[objects] = n + 1
        # Point code of each (role of geom[0], role of geom[1]): 0 not a pad-object point,
        # 1 + p pad p first (MuJoCo's normal points pad -> object), n + 1 + p pad p second.
        self._code = np.zeros((n + 2, n + 2), dtype=np.int64)
        self._code[1 + np.arange(n), n + 1] = 1 + np.arange(n)
        self._code[n + 1, 1 + np.arange(n)] = n + 1 + np.arange(n)
        # Per code: the pad's column of the (pad x point) sum matrix, the side (+1 when the
        # contact frame's normal points into the object, as when the pad is geom[0]) and the pad.
        self._sum_of_code = np.zeros((n, 2 * n + 1))
        self._sum_of_code[:, 1 : n + 1] = np.eye(n)
        self._sum_of_code[:, n + 1 :] = np.eye(n)
        self._side_of_code = np.concatenate(([0.0], np.ones(n), -np.ones(n)))[:, None, None]  # (2n + 1, 1, 1)
        self._pad_of_code = np.concatenate(([-1], np.arange(n), np.arange(n)))
        self.names = (
            list(pad_names)
            if pad_names is not None
            else [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, int(g)) for g in pad_geoms]
        )
        self.min_normal_force = min_normal_force
        self._elliptic = model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        self._rows3 = np.arange(3)  # an elliptic contact's normal, t1, t2 rows from its efc_address
        self._empty = PadContactArrays.empty()
        self._layout: _Layout | None = None  # that of the last contact list read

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
        """The active pads now as arrays (the rows of :meth:`read`)."""
        if data.ncon == 0:
            return self._empty
        con = data.contact
        layout = self._layout_of(con)
        if layout.pads.size == 0:
            return self._empty
        frame, pos, dist, friction = con.frame, con.pos, con.dist, con.friction[:, 0]
        if layout.use is not None:
            frame, pos, dist, friction = frame[layout.use], pos[layout.use], dist[layout.use], friction[layout.use]
        adr = layout.adr
        m = adr.shape[0]
        if layout.rows is not None:  # elliptic cones: the solver's rows are the contact-frame force itself
            local = data.efc_force[layout.rows]  # (m, 3) normal, t1, t2
        else:
            local = self._contact_forces(data, layout.use)
        # The contact frames turned so that the normal points into the object: rows normal, t1, t2.
        frame = layout.side * frame.reshape(m, 3, 3)  # (m, 3, 3)
        fn = np.maximum(local[:, 0], 0.0)  # (m,)
        kbip = data.efc_KBIP[adr]  # (m, 4)
        # The per-point table (columns _FORCE ... _STIFFNESS), summed over each pad's points by one
        # product with the (pad x point) matrix of ones. A pad of one or two points (a box pad on
        # a block edge) sums exactly as a loop would; more points may round in another order.
        table = np.concatenate(
            (
                np.einsum("ck,ckj->cj", local, frame),  # force on the object
                # fn * (position, dist, normal), and fn
                fn[:, None] * np.concatenate((pos, dist[:, None], frame[:, 0]), axis=1),
                fn[:, None],
                (kbip[:, 0] * kbip[:, 2] / data.efc_R[adr])[:, None],  # see normal_stiffness
            ),
            axis=1,
        )
        sums = layout.total @ table  # (pads with points, 12)
        keep = np.flatnonzero(sums[:, _FN] > self.min_normal_force)
        if keep.size == 0:
            return self._empty
        sums = sums[keep]
        fn_sum = sums[:, _FN]
        nrm = sums[:, _FN_NORMAL]
        return PadContactArrays(
            index=layout.pads[keep],
            position=sums[:, _FN_POSITION] / fn_sum[:, None],
            normal=nrm / np.sqrt(np.einsum("ij,ij->i", nrm, nrm))[:, None],
            force=sums[:, _FORCE],
            friction=friction[layout.last[keep]],
            stiffness=sums[:, _STIFFNESS],
            points=layout.count[keep],
            penetration=-sums[:, _FN_DIST] / fn_sum,  # penetration = -dist
        )

    def _layout_of(self, con: Any) -> _Layout:
        """The layout of the contact list ``con`` (``data.contact``): the last one if it is the same."""
        adr, dim = con.efc_address, con.dim
        key = con.geom.tobytes() + adr.tobytes() + dim.tobytes()
        if self._layout is not None and self._layout.key == key:
            return self._layout
        role = self._role[con.geom]  # (ncon, 2)
        code = self._code[role[:, 0], role[:, 1]] * (adr >= 0)  # (ncon,), 0: not used
        use = None
        if code.min() == 0:
            use = np.flatnonzero(code)
            code, adr, dim = code[use], adr[use], dim[use]
        pad = self._pad_of_code[code]  # (m,)
        total = self._sum_of_code[:, code]  # (n_pads, m): 1 where the point is the pad's
        count = total.sum(axis=1).astype(np.int64)  # (n_pads,)
        pads = np.flatnonzero(count)
        # The last point of each pad (its friction is the pad's, as in a loop over the points;
        # MuJoCo's is the same for all the points of a geom pair anyway).
        last = np.array([np.flatnonzero(pad == p)[-1] for p in pads.tolist()], dtype=np.int64)
        elliptic = self._elliptic and (dim.size == 0 or dim.min() >= 3)
        self._layout = _Layout(
            key=key,
            use=use,
            adr=adr.astype(np.int64),
            rows=adr[:, None] + self._rows3 if elliptic else None,
            side=self._side_of_code[code],
            total=total[pads],
            pads=pads,
            count=count[pads],
            last=last,
        )
        return self._layout

    def _contact_forces(self, data: mujoco.MjData, use: np.ndarray | None) -> np.ndarray:
        """Contact-frame forces [normal, t1, t2] of the used points from ``mj_contactForce``.

        ``use`` holds the used points' indices in ``data.contact`` (``None``: all of them).
        Shape (m, 3) [N].
        """
        points = range(data.ncon) if use is None else use.tolist()
        out = np.zeros((len(points), 3))
        buf = np.zeros(6)
        for row, i in enumerate(points):
            mujoco.mj_contactForce(self.model, data, i, buf)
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
