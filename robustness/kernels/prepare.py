"""Preparation: the arrays of a snapshot that every measure shares, the per-contact tables
that every state's factorisation sums, and the distances of given forces to the constraints."""

from __future__ import annotations

import math

import numpy as np

from ..jit import jit
from .grasp import applies, table_width


@jit
def prepare(normals, positions, reference_point, hand_jacobian, forces, stiffness, wrench):
    """The arrays of a snapshot that every measure shares, as :func:`robustness.maps.contact_frames`,
    ``grasp_matrix``, ``contact_jacobian`` and ``to_contact_frame`` give them (``wrench`` of shape
    (0,): ``w = -G t``): frames (n, 3, 3), ``G`` (6, 3n), contact-frame ``J`` (3n, q), forces ``t``
    (3n,), the stick stiffness ``(k_t, k_t, k_n)`` per contact (3n,), ``w`` (6,), and the common
    stiffness of every direction if there is one (else 0).
    """
    n = normals.shape[0]
    q = hand_jacobian.shape[1]
    R = np.empty((n, 3, 3))
    G = np.empty((6, 3 * n))
    J = np.empty((3 * n, q))
    t = np.empty(3 * n)
    ks = np.empty(3 * n)
    for i in range(n):
        nz = normals[i]
        hx, hy = (1.0, 0.0) if abs(nz[0]) < 0.9 else (0.0, 1.0)
        dot = hx * nz[0] + hy * nz[1]
        x0, x1, x2 = hx - dot * nz[0], hy - dot * nz[1], -dot * nz[2]
        nrm = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
        x0, x1, x2 = x0 / nrm, x1 / nrm, x2 / nrm
        y0 = nz[1] * x2 - nz[2] * x1
        y1 = nz[2] * x0 - nz[0] * x2
        y2 = nz[0] * x1 - nz[1] * x0
        R[i, 0, 0], R[i, 1, 0], R[i, 2, 0] = x0, x1, x2
        R[i, 0, 1], R[i, 1, 1], R[i, 2, 1] = y0, y1, y2
        R[i, 0, 2], R[i, 1, 2], R[i, 2, 2] = nz[0], nz[1], nz[2]
        r0 = positions[i, 0] - reference_point[0]
        r1 = positions[i, 1] - reference_point[1]
        r2 = positions[i, 2] - reference_point[2]
        ks[3 * i], ks[3 * i + 1], ks[3 * i + 2] = stiffness[i, 0], stiffness[i, 0], stiffness[i, 1]
        for k in range(3):
            c0, c1, c2 = R[i, 0, k], R[i, 1, k], R[i, 2, k]
            col = 3 * i + k
            G[0, col], G[1, col], G[2, col] = c0, c1, c2
            G[3, col] = r1 * c2 - r2 * c1
            G[4, col] = r2 * c0 - r0 * c2
            G[5, col] = r0 * c1 - r1 * c0
            t[col] = c0 * forces[i, 0] + c1 * forces[i, 1] + c2 * forces[i, 2]
            for j in range(q):
                J[col, j] = (
                    c0 * hand_jacobian[3 * i, j] + c1 * hand_jacobian[3 * i + 1, j] + c2 * hand_jacobian[3 * i + 2, j]
                )
    w = np.empty(6)
    if wrench.shape[0] == 6:
        w[:] = wrench
    else:
        for r in range(6):
            s = 0.0
            for a in range(3 * n):
                s += G[r, a] * t[a]
            w[r] = -s
    uniform = ks[0] if n > 0 else 0.0
    for a in range(3 * n):
        if ks[a] != uniform:
            uniform = 0.0
    return R, G, J, t, ks, w, uniform


@jit
def contact_tables(G, ks, J):
    """Per contact i and state c, its share of ``G K_s G^T`` (the upper triangle, row by row),
    ``G K_s J`` (6q, column by column) and ``J^T K_s J`` (q x q, row by row), packed (n, 3,
    :func:`robustness.kernels.grasp.table_width`). A state's sum over its contacts gives eq. 5."""
    n = G.shape[1] // 3
    q = J.shape[1]
    T = np.zeros((n, 3, table_width(q)))
    for i in range(n):
        for c in range(2):  # stick: all three directions; slip: the normal only; detach: nothing
            for k in range(0 if c == 0 else 2, 3):
                a = 3 * i + k
                wa = ks[a]
                p = 0
                for r in range(6):
                    for s in range(r, 6):
                        T[i, c, p] += wa * G[r, a] * G[s, a]
                        p += 1
                for j in range(q):
                    for r in range(6):
                        T[i, c, 21 + 6 * j + r] += wa * G[r, a] * J[a, j]
                    for m in range(q):
                        T[i, c, 21 + 6 * q + q * j + m] += wa * J[a, j] * J[a, m]
    return T


@jit
def distances(p, code, rows, max_kind):
    """Distances (n, 3) of contact-frame forces ``p`` (n, 3) to their constraints, as
    :func:`robustness.distances.constraint_distances`: entry (i, k) the smallest row of kind
    ``k <= max_kind`` of contact i that applies in state ``code`` (NaN if none); also the smallest
    entry and its flat index ``3 i + k`` (the first one on ties; ``(inf, -1)`` if none).
    """
    contact, kind, ra, rb, rc, rnorm = rows
    n = p.shape[0]
    d = np.full((n, 3), np.nan)
    for r in range(contact.shape[0]):
        k = kind[r]
        i = contact[r]
        if k > max_kind or not applies(code, contact, kind, r):
            continue
        p0, p1, p2 = p[i, 0], p[i, 1], p[i, 2]
        if rnorm[r] == 0:
            nrm = 0.0
        elif rnorm[r] == 1:
            nrm = math.sqrt(p0 * p0 + p1 * p1)
        else:
            nrm = math.sqrt(p0 * p0 + p1 * p1 + p2 * p2)
        v = ra[r, 0] * p0 + ra[r, 1] * p1 + ra[r, 2] * p2 + rb[r] - rc[r] * nrm
        if not v >= d[i, k]:  # NaN (first row) or smaller
            d[i, k] = v
    best, flat = np.inf, -1
    for i in range(n):
        for k in range(3):
            if d[i, k] < best:
                best, flat = d[i, k], 3 * i + k
    return d, best, flat


@jit
def state_forces(t0, E, y, frames, code, rows, max_kind):
    """The forces ``t = t0 + E y`` of a state (``t0`` (3n,), ``E`` (3n, m), ``y`` (m,)) in contact
    frames (n, 3) and in world coordinates (n, 3, ``R_i p_i`` with the frames (n, 3, 3)), and their
    :func:`distances` in state ``code`` to the constraints of kinds up to ``max_kind``:
    ``(p, world, d, d_min, flat)``. One call for what a result reports of its forces."""
    n = frames.shape[0]
    m = y.shape[0]
    p = np.empty((n, 3))
    world = np.empty((n, 3))
    for i in range(n):
        for k in range(3):
            a = 3 * i + k
            s = t0[a]
            for j in range(m):
                s += E[a, j] * y[j]
            p[i, k] = s
        for r in range(3):
            world[i, r] = frames[i, r, 0] * p[i, 0] + frames[i, r, 1] * p[i, 1] + frames[i, r, 2] * p[i, 2]
    d, best, flat = distances(p, code, rows, max_kind)
    return p, world, d, best, flat
