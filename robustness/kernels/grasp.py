"""The grasp as every compiled kernel takes it (:class:`Grasp`, its constraint rows a :class:`Rows`),
and what a kernel says of a state (:class:`Status`, the codes every kernel returns, with messages).
"""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

import numpy as np

from ..jit import inline, jit

__all__ = [
    "Status",
    "Rows",
    "Grasp",
    "NO_PRESTRAIN",
    "packed",
    "with_prestrain",
    "named",
    "unpacked",
    "table_width",
    "applies",
    "weights",
]


class Status(IntEnum):
    """What a kernel says of a state or of a search (the kernels return the plain ints)."""

    OK = 0
    SINGULAR = 1
    UNBOUNDED = 2
    PRUNED = 3
    UNSETTLED = 4

    @property
    def message(self) -> str:
        return _STATUS_MESSAGES[self]


_STATUS_MESSAGES = {
    Status.OK: "solved",
    Status.SINGULAR: "not immobilised: G K G^T is singular (eq. 12 fails)",
    Status.UNBOUNDED: "inner problem unbounded: no force limit bounds the internal force",
    Status.PRUNED: "cannot beat the incumbent of the search",
    Status.UNSETTLED: "the cutting planes did not settle the inner problem (only a lower bound is known)",
}

OK, SINGULAR, UNBOUNDED, PRUNED, UNSETTLED = (int(s) for s in Status)


class Rows(NamedTuple):
    """The constraint rows of :class:`robustness.distances.ConstraintRows` as the kernels take
    them: row r is ``a[r]·p + b[r] - c[r] |P p|`` on contact ``contact[r]``, of ``kind`` 0
    unilateral, 1 friction, 2 force limit, ``norm`` 0 none, 1 tangent, 2 full."""

    contact: np.ndarray  # (r,) int
    kind: np.ndarray  # (r,) int8
    a: np.ndarray  # (r, 3)
    b: np.ndarray  # (r,) [N]
    c: np.ndarray  # (r,)
    norm: np.ndarray  # (r,) int8


class Grasp(NamedTuple):
    """One grasp as every kernel takes it.

    From Python it is passed as :func:`packed` (a plain tuple): numba types a named tuple of
    arrays through a slower path than a plain tuple's on every call, and building the named
    tuples costs as much again; the kernel names it again with :func:`unpacked`, at no cost.
    """

    T: np.ndarray  # (n, 3, table_width(q)): per contact and state, its share of G K_s G^T, G K_s J, J^T K_s J
    Gt: np.ndarray  # (3n, 6) the grasp matrix transposed, contiguous (the column of a direction)
    ks: np.ndarray  # (3n,) stick stiffness per direction [N/m]
    J: np.ndarray  # (3n, q) contact-frame hand Jacobian [m/rad]
    Rq: np.ndarray  # (q, q) joint stiffness [N m/rad] (zeros when rigid)
    rigid: bool  # rigid joints (K = K_s)
    w: np.ndarray  # (6,) external wrench [N, N m]
    scale: np.ndarray  # (6,) wrench scale
    uniform_k: float  # the common stiffness of every direction with rigid joints, else 0 [N/m]
    e0: np.ndarray  # (3n,) pre-strain of the contact springs (anchor "measured") [m], or (0,): none
    rows: Rows


NO_PRESTRAIN = np.zeros(0)
NO_PRESTRAIN.flags.writeable = False
"""The ``e0`` of a grasp without pre-strain (the paper's ``t0 = -G_K^R w``): the kernels skip the term."""


def packed(*, T, Gt, ks, J, Rq, rigid, w, scale, uniform_k, rows, e0=NO_PRESTRAIN) -> tuple:
    """A :class:`Grasp` as the kernels are called with it: a plain tuple in the order of its fields
    (``rows`` a plain tuple in the order of :class:`Rows`). ``e0`` (3n,): the pre-strain whose
    forces ``t0`` carries (:func:`robustness.kernels.factor.factor`); by default none."""
    return (T, Gt, ks, J, Rq, rigid, w, scale, uniform_k, e0, rows)


def with_prestrain(data: tuple, e0: np.ndarray) -> tuple:
    """The :func:`packed` grasp ``data`` with the pre-strain ``e0`` (3n,) in place of its own."""
    return (*data[:9], e0, data[10])


def named(data: tuple) -> Grasp:
    """:func:`packed` named again, in Python (for readers and tests)."""
    return Grasp(*data[:-1], Rows(*data[-1]))


@jit
def unpacked(flat):
    """:func:`packed` named again, inside compiled code."""
    return Grasp(*flat[:10], Rows(*flat[10]))


@inline
def table_width(q):
    """Entries of a contact's table (:func:`robustness.kernels.prepare.contact_tables`) with q
    joints: the upper triangle of ``G K_s G^T`` (21), ``G K_s J`` (6q) and ``J^T K_s J`` (q^2)."""
    return 21 + 6 * q + q * q


@inline
def applies(code, contact, kind, r):
    """Whether constraint row r (see :class:`Rows`) applies in state ``code``: every row of a
    sticking contact, the rows but friction of a slipping one, none of a detached one."""
    st = code[contact[r]]
    return st == 0 or (st == 1 and kind[r] != 1)


@inline
def weights(code, ks, wts):
    """Diagonal of ``K_s(C)`` into ``wts`` (3n,): stick all three directions, slip the normal only."""
    for i in range(code.shape[0]):
        c = code[i]
        for k in range(3):
            wts[3 * i + k] = ks[3 * i + k] if c == 0 or (c == 1 and k == 2) else 0.0
