"""Compute the measures on a grasp built in code: a box held by a thumb and two fingers.

Shows :class:`robustness.GraspSnapshot` built from numpy arrays (SI units, world frame), with a
hand Jacobian, contact stiffness, force limits and compliant joints, and the measures on it:
:func:`robustness.analyze` (CR, PCR, PGR) and :func:`robustness.classical_metrics` (ε, σ_min(G)).

The box's centre is the origin (the moment reference). A thumb presses on the face x = -a at
(-a, 0, 0); two fingers press on the face x = +a at (+a, ±d, 0). The thumb squeezes with 2 f and
each finger with f, so the squeeze balances; the box weighs m g along -z, and the contacts hold
it up with tangential forces (m g / 2 at the thumb, m g / 4 at each finger), which balance the
moments too. Joint 0 moves the thumb along +x, joint 1 both fingers along -x, each with a lever
of 5 cm [m/rad].

Usage::

    python examples/grasp_in_code.py
"""

from __future__ import annotations

import numpy as np

import robustness as rb

A, D = 0.03, 0.02
"""Half-width of the box along x and the fingers' offset along y [m]."""
SQUEEZE = 4.0
"""Each finger's normal force f (the thumb's is 2 f) [N]."""
MASS, GRAVITY = 0.2, 9.81
"""The box's mass [kg] and the gravitational acceleration [m/s^2]."""
LEVER = 0.05
"""Contact velocity per joint velocity [m/rad]."""


def box_grasp() -> rb.GraspSnapshot:
    """The thumb-and-two-fingers grasp of the module's docstring."""
    positions = np.array([[-A, 0.0, 0.0], [A, D, 0.0], [A, -D, 0.0]])
    normals = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])  # into the box
    weight = MASS * GRAVITY
    lift = np.array([weight / 2, weight / 4, weight / 4])  # tangential, along +z
    forces = np.array([2 * SQUEEZE, SQUEEZE, SQUEEZE])[:, None] * normals + lift[:, None] * [0.0, 0.0, 1.0]
    jacobian = np.zeros((9, 2))  # rows 3i..3i+2: contact i's velocity per joint velocity
    jacobian[0:3, 0] = LEVER * normals[0]
    jacobian[3:6, 1] = LEVER * normals[1]
    jacobian[6:9, 1] = LEVER * normals[2]
    return rb.GraspSnapshot(
        positions=positions,
        normals=normals,
        forces=forces,
        friction=np.full(3, 0.8),
        max_force=np.full(3, 20.0),
        stiffness=np.tile([500.0, 1000.0], (3, 1)),  # (k_t, k_n) per contact [N/m]
        reference_point=np.zeros(3),
        hand_jacobian=jacobian,
        joint_stiffness=np.diag([5.0, 5.0]),  # servo stiffness [N·m/rad]
    )


def main() -> int:
    snapshot = box_grasp()
    analysis = rb.analyze(snapshot)
    for result in (analysis.cr, analysis.pcr, analysis.pgr):
        print(f"{result.name:<3} = {result.value:.6g}   binding: {result.binding}")
    y_star = analysis.pcr.y_star.round(4).tolist()
    print(f"PCR's internal forces: dim F_a = {analysis.pcr.internal_dim}, y* = {y_star} N")
    print("PGR's contact states: " + ", ".join(f"{i}:{s}" for i, s in enumerate(analysis.pgr.states)))
    classical = rb.classical_metrics(snapshot)
    print(
        f"epsilon_l1 = {classical.epsilon_l1:.6g} ({classical.pyramid_sides}-sided pyramids), "
        f"sigma_min_g = {classical.sigma_min_g:.6g}, isotropy_g = {classical.isotropy_g:.6g}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
