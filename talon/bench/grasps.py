"""The grasps the benchmark times: the settled talon's, and seeded random grasps of ``n`` contacts and a
``q``-joint hand that immobilise the object (the scaling rows)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .config import TALON_SETTLE

MAX_GENERATOR_ATTEMPTS = 50
"""Seeds tried (seed, seed + 1, ...) before the generator gives up on a configuration [-]."""

# Random grasp parameters (SI units).
ELLIPSOID_AXES = (0.05, 0.04, 0.03)
"""Semi-axes of the ellipsoid the random contacts lie on [m]."""
FRICTION_RANGE = (0.5, 1.0)
"""Friction coefficients are uniform in this range [-]."""
RANDOM_MAX_FORCE = 20.0
"""Force limit of every random contact [N]."""
OBJECT_WEIGHT = 9.81
"""Weight the random grasps hold (1 kg), along -z [N]."""
JACOBIAN_SCALE = 0.05
"""Standard deviation of the random hand Jacobian's entries [m/rad]."""
SQUEEZES = tuple(np.linspace(0.5, 15.0, 30))
"""Squeeze magnitudes tried, smallest first, to put the random forces inside the cones [N]."""
CONE_MARGIN = 1e-3
"""A random contact force must be this far inside its friction cone and force limit [N]."""


def talon_snapshot() -> tuple[Any, str, str | None]:
    """The settled simulator's talon grasp, or the reconstructed paper grasp if MuJoCo fails.

    Returns:
        ``(snapshot, source, note)`` with ``source`` "simulator" or "paper reconstruction".
    """
    import robustness as rb

    try:
        from talon.sim import TalonSim

        sim = TalonSim()
        sim.settle(TALON_SETTLE)
        return sim.snapshot(), "simulator", None
    except Exception as exn:  # the model cannot load: fall back, and say why
        note = f"talon model unavailable ({type(exn).__name__}: {exn}); timed the reconstructed paper grasp"
        return rb.load_snapshot(rb.paper_grasp_path()), "paper reconstruction", note


def world_grasp_matrix(positions: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """Wrench about ``origin`` of world-frame contact forces. Shape (6, 3n)."""
    n = positions.shape[0]
    G = np.zeros((6, 3 * n))
    for i, p in enumerate(positions - origin):
        G[:3, 3 * i : 3 * i + 3] = np.eye(3)
        G[3:, 3 * i : 3 * i + 3] = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
    return G


def _balanced_forces(positions, normals, mu, wrench) -> np.ndarray | None:
    """Contact forces (n, 3) with ``G f = -wrench``, strictly inside the cones and force limits.

    ``f = -G^+ w + s (I - G^+ G) N``: the least-norm balance plus a squeeze ``s`` along the inward
    normals projected on the internal forces; the smallest ``s`` in ``SQUEEZES`` that works.
    """
    G = world_grasp_matrix(positions, np.zeros(3))
    Gp = np.linalg.pinv(G)
    particular = -Gp @ wrench
    internal = normals.reshape(-1) - Gp @ (G @ normals.reshape(-1))
    for s in SQUEEZES:
        f = (particular + s * internal).reshape(-1, 3)
        fn = np.einsum("ij,ij->i", f, normals)
        ft = np.linalg.norm(f - fn[:, None] * normals, axis=1)
        inside = (fn > CONE_MARGIN) & (mu * fn - ft > CONE_MARGIN)
        if np.all(inside) and np.all(np.linalg.norm(f, axis=1) < RANDOM_MAX_FORCE - CONE_MARGIN):
            return f
    return None


def _draw_grasp(n: int, q: int, rng: np.random.Generator, joints: str) -> Any | None:
    import robustness as rb

    axes = np.array(ELLIPSOID_AXES)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    positions = axes * u  # on the ellipsoid (x/a)^2 + (y/b)^2 + (z/c)^2 = 1
    normals = -positions / axes**2  # inward: minus the gradient
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    mu = rng.uniform(*FRICTION_RANGE, size=n)
    J = rng.normal(scale=JACOBIAN_SCALE, size=(3 * n, q))
    Rq = None
    if joints == "finite":
        A = rng.normal(size=(q, q))
        # R_q of the order of J^T K J (unit contact stiffness), so that compliance matters.
        Rq = (A @ A.T + q * np.eye(q)) / q * float(np.mean(np.sum(J**2, axis=0)))
    wrench = np.array([0.0, 0.0, -OBJECT_WEIGHT, 0.0, 0.0, 0.0])
    forces = _balanced_forces(positions, normals, mu, wrench)
    if forces is None:
        return None
    return rb.GraspSnapshot(
        positions=positions,
        normals=normals,
        forces=forces,
        friction=mu,
        max_force=np.full(n, RANDOM_MAX_FORCE),
        stiffness=np.ones((n, 2)),
        reference_point=np.zeros(3),
        hand_jacobian=J,
        joint_stiffness=Rq,
        wrench=wrench,
    )


def grasp_rank(snapshot: Any) -> int:
    """Rank of the snapshot's grasp matrix G (6 for an immobilising contact set)."""
    import robustness as rb

    frames = rb.contact_frames(snapshot.normals)
    G = rb.grasp_matrix(snapshot.positions, frames, snapshot.reference_point)
    return int(np.linalg.matrix_rank(G))


def random_grasp(n: int, q: int, seed: int, joints: str = "rigid") -> tuple[Any, int]:
    """A seeded random grasp of ``n`` contacts and a ``q``-joint hand that immobilises the object.

    Contacts lie on an ellipsoid about the origin with inward normals, ``mu ~ U(0.5, 1)``,
    ``f_max = 20 N``, unit stiffness, a random hand Jacobian, rigid (``joints="rigid"``) or
    finite (``"finite"``) joint stiffness; the forces balance a 1 kg weight with a squeeze and lie
    inside the friction cones. When a draw fails (rank G < 6, or no squeeze puts the forces
    inside the cones) the next seed is tried.

    Returns:
        ``(snapshot, seed_used)``.
    """
    if joints not in ("rigid", "finite"):
        raise ValueError(f"joints must be 'rigid' or 'finite', got {joints!r}")
    for s in range(seed, seed + MAX_GENERATOR_ATTEMPTS):
        snap = _draw_grasp(n, q, np.random.default_rng(s), joints)
        if snap is not None and grasp_rank(snap) == 6:
            return snap, s
    raise RuntimeError(f"no immobilised random grasp for n={n}, q={q} in seeds {seed}..{s}")


def scaling_seed(n: int, q: int, k: int) -> int:
    """Base seed of the ``k``-th random grasp of ``n`` contacts and ``q`` joints."""
    return 100_000 * n + 10_000 * q + 1_000 * k


def scaling_joints(k: int, q: int) -> str:
    """Joint stiffness of the ``k``-th random grasp with ``q`` joints: rigid and finite alternate."""
    return "rigid" if (k + q) % 2 == 1 else "finite"
