"""The one-joint compiled kernels (robustness.kernels): the normal-component certificate that
discards PGR states is sound (checked against each state's exact value) and not vacuous."""

from __future__ import annotations

import numpy as np
import pytest
from grasps import random_grasp

import robustness as rb
from robustness import kernels
from robustness.engine import GraspModel

CERT_ATOL = 1e-9  # [N] soundness margin of the certificate


@pytest.mark.parametrize(
    ("seed", "rigid", "model"), [(400, True, "elliptic"), (401, False, "elliptic"), (402, True, "pyramidal")]
)
def test_normals_below_is_sound(seed, rigid, model):
    """Whenever normals_below says no point of a state's line reaches tau on every distance, the
    state's exact max_y d_min is at most tau; and it does discard states."""
    g = random_grasp(seed, 6, q=1, rigid=rigid, shape="box" if seed % 2 else "sphere")
    gm = GraspModel(rb.GraspSnapshot(**g.kwargs(), friction_model=model))
    T, G, ks, J, rq, w, *_ = gm.kernel_args
    contact, kind, ra, rb_, rc, rnorm = gm.kernel_args[-6:]
    slope, off, usable = kernels.normal_rows(kind, ra, rb_, rc, rnorm)
    crow, ccount = kernels.contact_rows(contact, kind, usable, gm.n)
    M, L = np.empty((6, 6)), np.empty((6, 6))
    work = np.empty((4, max(3 * gm.n, kernels.PACKED)))
    rng = np.random.default_rng(seed)
    pruned = kept = 0
    for _ in range(80):
        code = rng.integers(0, 3, size=gm.n).astype(np.int8)
        status, _, _, value, *_ = gm.solve_state(code)
        if status != kernels.OK:
            continue
        assert kernels._factor(code, T, J, rq, ks, w, M, L, work)
        for tau in (value - 0.5, value - 1e-3, value + 1e-3, value + 0.5):
            if kernels.normals_below(code, G, work, tau, crow, ccount, slope, off):
                assert value <= tau + CERT_ATOL
                pruned += 1
            else:
                kept += 1
    assert pruned > 0 and kept > 0
