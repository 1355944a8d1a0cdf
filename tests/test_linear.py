"""The linear model's first violation s_lin(u) and its adversarial directions (robustness.linear),
against independent routes: a dense walk along the line, CR (Proposition 1), a brute-force grid."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import robustness as rb
from robustness.distances import constraint_distances
from robustness.linear import FRICTION, first_violation, linear_grasp, singular_directions, worst_direction

WALK_POINTS = 20001
"""Points of the dense walk along ``t0 + s δt(u)`` [-]."""

GRID_EDGE = 9
"""Points per edge of the brute-force grid on the faces of the cube [-1, 1]^6 [-]."""

REFINE_LEVELS = 4
"""Levels of the brute force's local refinement, each on a grid 4 times finer [-]."""

WORST_RTOL = 1e-6
"""Agreement of the optimiser's min s_lin with the refined brute force [-]."""

WORST_ANGLE = np.radians(0.5)
"""Largest angle between the optimiser's direction and the brute force's [rad]."""


def three_finger_grasp(mu: float = 0.5, tilt: float = 0.3) -> rb.GraspSnapshot:
    """Three contacts 120° apart on a circle of 3 cm, inward normals tilted out of the plane by
    ``tilt`` [rad] alternately, squeezing 5 N each; rigid joints; wrench scale (1, 1, 1, L, L, L)."""
    r, f = 0.03, 5.0
    angles = np.radians([0.0, 120.0, 240.0])
    positions = np.stack([r * np.cos(angles), r * np.sin(angles), np.zeros(3)], axis=1)
    normals = -positions / r
    normals[:, 2] = np.tan(tilt) * np.array([1.0, -1.0, 0.5])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    forces = f * normals
    forces[:, 2] = 0.0  # in-plane squeeze (the tilted normal puts it off the normal axis)
    return rb.GraspSnapshot(
        positions=positions,
        normals=normals,
        forces=forces,
        friction=np.full(3, mu),
        stiffness=np.tile([800.0, 2000.0], (3, 1)),
        reference_point=np.zeros(3),
        wrench_scale=np.array([1.0, 1.0, 1.0, r, r, r]),
    )


def _walk(grasp, u, s_max):
    """First ``s`` on a dense walk at which a contact's distance to its cone or plane is < 0."""
    s = np.linspace(0.0, s_max, WALK_POINTS)
    t = grasp.t0[None] + s[:, None, None] * np.einsum("nij,j->ni", grasp.rates, u)[None]
    n = grasp.n
    d = constraint_distances(
        t.reshape(-1, 3), np.tile(grasp.friction, len(s)), None, None, grasp.friction_model, grasp.pyramid_sides
    )
    d = np.nanmin(d.reshape(len(s), 3 * n), axis=1)
    bad = np.flatnonzero(d < 0.0)
    return s[bad[0]] if bad.size else np.inf, s[1] - s[0]


@pytest.mark.parametrize("model", ["elliptic", "pyramidal"])
@pytest.mark.parametrize("which", ["paper", "three"])
def test_first_violation_is_where_a_dense_walk_leaves_the_constraints(model, which, paper_snapshot):
    snap = paper_snapshot if which == "paper" else three_finger_grasp()
    grasp = linear_grasp(snap.replace(friction_model=model))
    U = np.random.default_rng(7).normal(size=(12, 6))
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    v = first_violation(grasp, U)
    for k, u in enumerate(U):
        if not np.isfinite(v.s[k]):
            walked, _ = _walk(grasp, u, 100.0)
            assert walked == np.inf
            continue
        walked, ds = _walk(grasp, u, 2.0 * v.s[k])
        assert v.s[k] <= walked <= v.s[k] + 2 * ds  # a grazing exit can leave the first point after it >= 0
        assert v.kind[k] == FRICTION  # from inside the cone, the cone is left before the plane


def test_s_lin_is_never_below_cr(paper_snapshot):
    """Proposition 1 on the linear model: no direction leaves a cone before s = CR."""
    snap = paper_snapshot
    cr = rb.contact_robustness(snap).value
    grasp = linear_grasp(snap)
    U = np.random.default_rng(1).normal(size=(2000, 6))
    s = first_violation(grasp, U).s
    u, s_min = worst_direction(grasp, U[:8])
    assert s.min() >= s_min >= cr * (1 - 1e-9)
    assert first_violation(grasp, u).s[0] == pytest.approx(s_min, rel=1e-12)


def test_singular_directions_change_the_forces_most(paper_snapshot):
    grasp = linear_grasp(paper_snapshot)
    d = singular_directions(grasp, 2)
    assert d.shape == (4, 6)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, rtol=1e-12)
    np.testing.assert_allclose(d[0], -d[1])
    sigma = np.linalg.svd(grasp.matrix, compute_uv=False)
    assert np.linalg.norm(grasp.matrix @ d[0]) == pytest.approx(sigma[0], rel=1e-12)
    U = np.random.default_rng(2).normal(size=(500, 6))
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    assert np.linalg.norm(grasp.matrix @ U.T, axis=0).max() <= sigma[0] * (1 + 1e-12)


def _cube_grid(m):
    """Every point of an m-per-edge grid on the faces of [-1, 1]^6, normalised. Shape (k, 6)."""
    axis = np.linspace(-1.0, 1.0, m)
    rest = np.array(list(itertools.product(axis, repeat=5)))
    out = []
    for face in range(6):
        for sign in (-1.0, 1.0):
            pts = np.insert(rest, face, sign, axis=1)
            out.append(pts)
    U = np.concatenate(out)
    return U / np.linalg.norm(U, axis=1, keepdims=True)


def _local_grid(u, half_width, m):
    """An m^5 grid of directions in the tangent space of the sphere at u, half-width in radians."""
    basis = np.linalg.svd(u[None, :])[2][1:]  # (5, 6), orthonormal to u
    axis = np.linspace(-half_width, half_width, m)
    offsets = np.array(list(itertools.product(axis, repeat=5))) @ basis
    U = u[None, :] + offsets
    return U / np.linalg.norm(U, axis=1, keepdims=True)


def test_worst_direction_matches_a_brute_force_grid():
    grasp = linear_grasp(three_finger_grasp())
    u_opt, s_opt = worst_direction(grasp)
    # Brute force: the coarse grid over the whole sphere, then finer grids around its best point.
    U = _cube_grid(GRID_EDGE)
    s = first_violation(grasp, U).s
    best = U[int(np.argmin(s))]
    s_grid = float(s.min())
    width = 2.0 / (GRID_EDGE - 1)
    for _ in range(REFINE_LEVELS):
        L = _local_grid(best, width, 9)
        sl = first_violation(grasp, L).s
        if sl.min() < s_grid:
            s_grid, best = float(sl.min()), L[int(np.argmin(sl))]
        width /= 4.0
    assert np.isfinite(s_opt)
    assert s_opt <= s_grid * (1 + WORST_RTOL)
    assert s_opt == pytest.approx(s_grid, rel=1e-4)
    angle = np.arccos(min(1.0, float(u_opt @ best)))
    assert angle < WORST_ANGLE


def test_not_immobilised_is_refused():
    snap = three_finger_grasp()
    two = rb.GraspSnapshot(
        positions=snap.positions[:1], normals=snap.normals[:1], forces=snap.forces[:1], friction=snap.friction[:1]
    )
    with pytest.raises(ValueError, match="not immobilised"):
        linear_grasp(two)
