"""The compiled tier's infrastructure (robustness.kernels, robustness.jit): the normal-component
certificate that discards PGR states is sound (checked against each state's exact value) and not
vacuous for every number of joints, the kernel cache follows every kernel file, and the grasp
structure holds what its fields name."""

from __future__ import annotations

import numpy as np
import pytest
from grasps import STATES, random_grasp, ref_frames, ref_grasp_matrix, ref_sigma, ref_state_quantities, unit_normals
from numba import njit

import robustness as rb
from robustness import kernels
from robustness.engine import GraspModel
from robustness.kernels import certificates, search
from robustness.kernels.bounds import gram_below, gram_test
from robustness.kernels.factor import directions, factor, generators
from robustness.kernels.grasp import unpacked
from robustness.tolerances import BASES, GRAM_TEST_RTOL

CERT_ATOL = 1e-9  # [N] soundness margin of the certificate


@pytest.mark.parametrize(
    ("seed", "n", "q", "rigid", "model"),
    [
        (400, 6, 1, True, "elliptic"),
        (401, 6, 1, False, "elliptic"),
        (402, 6, 1, True, "pyramidal"),
        (300, 5, 2, True, "elliptic"),
        (301, 5, 2, False, "elliptic"),
        (302, 6, 3, True, "elliptic"),
        (303, 6, 3, False, "elliptic"),
    ],
)
def test_normal_certificate_is_sound(seed, n, q, rigid, model):
    """Whenever the normal-component certificate says no force of a state's affine set reaches
    tau on every distance, the state's exact max_y d_min is at most tau; and it discards states
    and keeps others (it is neither vacuous nor always true). The optimal bases are carried from
    state to state, as in the search."""
    g = random_grasp(seed, n, q=q, rigid=rigid, shape="box" if seed % 2 else "sphere")
    gm = GraspModel(rb.GraspSnapshot(**g.kwargs(), friction_model=model))
    data, g = gm.kernel_data, kernels.named(gm.kernel_data)
    R = g.rows.contact.shape[0]
    cert = certificates.normal_cert(data[-1], n)
    prog = certificates.program_scratch(R)
    work = search.state_work(n, q, R)
    bases = np.full((BASES, 4), -1, dtype=np.int64)
    rng = np.random.default_rng(seed)
    pruned = kept = 0
    for _ in range(80):
        code = rng.integers(0, 3, size=n).astype(np.int8)
        status, _, _, value, *_ = gm.solve_state(code)
        if status != kernels.OK:
            continue
        assert factor_state(code, data, work.f)
        nn = normal_program_of(code, data, work.f, cert, prog)
        for tau in (value - 0.5, value - 1e-3, value + 1e-3, value + 0.5):
            if q <= 1:  # the interval test, and the same program by the simplex: the same verdict
                below = line_below_of(code, data, work.f, cert, tau)
                assert below == certificates.program_below(
                    prog, nn, q, bases, cert, tau, work.planes.vx, work.planes.lp
                )
            else:
                below = certificates.program_below(prog, nn, q, bases, cert, tau, work.planes.vx, work.planes.lp)
            if below:
                assert value <= tau + CERT_ATOL
                pruned += 1
            else:
                kept += 1
    assert pruned > 0 and kept > 0


@njit
def factor_state(code, data, f):
    return factor(code, 0, unpacked(data), f)


@njit
def normal_program_of(code, data, f, cert, prog):
    t0, F = np.zeros(3 * code.shape[0]), np.zeros((3 * code.shape[0], 3))
    generators(code, directions(unpacked(data), f), t0, F, True)
    return certificates.normal_program(code, t0, F, cert, prog)


@njit
def line_below_of(code, data, f, cert, tau):
    return certificates.line_below(code, directions(unpacked(data), f), cert, tau)


KERNEL_MODULE = """
from .jit import jit
from .constants import K


@jit
def value():
    return K
"""


def _kernel_value(pkg) -> int:
    import os
    import subprocess
    import sys

    code = "import importlib; print(importlib.import_module('pkg.kernel').value())"
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}  # the package's own __pycache__
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=pkg.parent, env=env, capture_output=True, text=True, check=True
    )
    return int(out.stdout.strip())


@pytest.mark.slow
def test_kernel_cache_follows_the_files_a_kernel_imports(tmp_path):
    """A cached kernel is recompiled when a module it imports from changes, not only its own file
    (numba's own cache would return the stale constant): a package holding robustness.jit, a
    kernel that returns a constant of another module, run in fresh processes."""
    import shutil
    from pathlib import Path

    from robustness import jit

    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    shutil.copy(Path(jit.__file__), pkg / "jit.py")
    (pkg / "kernel.py").write_text(KERNEL_MODULE)
    (pkg / "constants.py").write_text("K = 1\n")
    assert _kernel_value(pkg) == 1
    assert any((pkg / "__pycache__").glob("kernels-*/*.nbi"))  # cached on disk
    (pkg / "constants.py").write_text("K = 2\n")
    assert _kernel_value(pkg) == 2
    assert len(list((pkg / "__pycache__").glob("kernels-*"))) == 1  # the stale cache is gone


def test_kernel_sources_cover_every_kernel_module():
    """Every module of the package that defines a compiled kernel is hashed into the cache stamp,
    with the modules they import from (the constants of robustness.tolerances)."""
    import inspect
    import pkgutil
    from importlib import import_module
    from pathlib import Path

    from robustness import jit

    sources = set(jit.kernel_sources())
    pkg = Path(kernels.__file__).parent
    modules = [import_module(f"robustness.kernels.{m.name}") for m in pkgutil.iter_modules([str(pkg)])]
    assert {Path(m.__file__) for m in modules} <= sources  # every kernel file
    assert {"tolerances.py", "jit.py"} <= {p.name for p in sources}
    compiled = 0
    for module in modules:
        for _, obj in inspect.getmembers(module):
            if hasattr(obj, "py_func") and inspect.getmodule(obj.py_func) is module:
                assert obj._cache._impl.locator.get_source_stamp() == jit.source_stamp(), obj
                compiled += 1
    assert compiled >= 8


def test_kernel_grasp_fields_are_what_they_name():
    """The plain tuple the kernels are called with (GraspModel.kernel_data), read back by name,
    holds the model's arrays in the right fields (a field order mistake would fail here)."""
    g = random_grasp(403, 5, q=1, rigid=False)
    gm = GraspModel(rb.GraspSnapshot(**g.kwargs()))
    k = kernels.named(gm.kernel_data)
    assert k.J is gm.J and k.w is gm.w and k.scale is gm.scale
    assert not k.rigid and k.Rq[0, 0] == gm.snapshot.joint_stiffness[0, 0] and k.uniform_k == 0.0
    np.testing.assert_array_equal(k.Gt, gm.G.T)
    np.testing.assert_array_equal(k.ks, gm.ks.reshape(-1))
    for name in kernels.Rows._fields:
        assert getattr(k.rows, name) is getattr(gm.rows, name)
    assert k.T.shape == (gm.n, 3, kernels.table_width(1))


EIG_RTOL = 50 * np.finfo(float).eps  # [-] eigenvalue error relative to ||A||_2 (backward stable)


_KINDS = ("indefinite", "gram", "graded", "diagonal", "rank2", "repeated", "tridiagonal")


def _symmetric(rng, kind):
    """A symmetric 6x6 test matrix of one of the kinds the engine meets or that break solvers."""
    Q, _ = np.linalg.qr(rng.standard_normal((6, 6)))
    if kind == "indefinite":
        X = rng.standard_normal((6, 6))
        return X + X.T
    if kind == "gram":  # like sigma's K G^T M^-1 S products
        X = rng.standard_normal((6, 9))
        return X @ X.T
    if kind == "graded":  # eigenvalues over fifteen decades
        return (Q * 10.0 ** rng.uniform(-12, 3, 6)) @ Q.T
    if kind == "diagonal":
        return np.diag(rng.standard_normal(6))
    if kind == "rank2":
        X = rng.standard_normal((6, 2))
        return X @ X.T
    if kind == "repeated":  # clustered and repeated eigenvalues
        return (Q * np.array([1.0, 1.0, 1.0, 2.0, 2.0, 5.0]) * 10.0 ** rng.uniform(-5, 5)) @ Q.T
    if kind == "tridiagonal":  # already reduced, two couplings zero (it splits)
        off = rng.standard_normal(5) * [1.0, 0.0, 1.0, 1.0, 0.0]
        return np.diag(rng.standard_normal(6)) + np.diag(off, 1) + np.diag(off, -1)
    raise ValueError(kind)


@pytest.mark.parametrize("kind", _KINDS)
def test_eigvalsh6_matches_lapack(kind):
    """The compiled 6x6 symmetric eigenvalues equal LAPACK's (numpy.linalg.eigvalsh) to a few
    eps ||A|| on every kind of matrix, in ascending order; zero and identity are exact."""
    from robustness.kernels.factor import eigvalsh6

    rng = np.random.default_rng(_KINDS.index(kind))
    scratch = np.empty((6, 6))
    for _ in range(300):
        A = _symmetric(rng, kind)
        A = 0.5 * (A + A.T)  # exactly symmetric
        ref = np.linalg.eigvalsh(A)
        got = eigvalsh6(A, scratch)
        assert np.all(np.diff(got) >= 0.0)
        np.testing.assert_allclose(got, ref, rtol=0.0, atol=EIG_RTOL * np.abs(ref).max())
    np.testing.assert_array_equal(eigvalsh6(np.zeros((6, 6)), scratch), np.zeros(6))
    np.testing.assert_array_equal(eigvalsh6(3.0 * np.eye(6), scratch), np.full(6, 3.0))


@pytest.mark.parametrize("seed", range(4))
def test_eq12_cholesky_verdict_equals_the_eigenvalue_verdict(seed):
    """immobilising's Cholesky test of eq. 12 gives the verdict of the eigenvalue test
    (lambda_min > RANK_RTOL lambda_max, by LAPACK) on matrices on both sides of the threshold and
    near it, and so do the compiled eigenvalues."""
    from robustness.kernels.factor import eigvalsh6, immobilising
    from robustness.tolerances import RANK_RTOL

    rng = np.random.default_rng(seed)
    scratch = np.empty((6, 6))
    verdicts = set()
    for _ in range(300):
        Q, _ = np.linalg.qr(rng.standard_normal((6, 6)))
        lam = 10.0 ** rng.uniform(-2, 2, 6)
        lam[0] = lam.max() * RANK_RTOL * 10.0 ** rng.uniform(-2, 2)  # around the threshold
        M = (Q * lam) @ Q.T
        M = 0.5 * (M + M.T)
        ev = np.linalg.eigvalsh(M)
        if abs(ev[0] / (RANK_RTOL * ev[5]) - 1.0) < 1e-4:
            continue  # at the threshold itself rounding decides either way
        expected = bool(ev[0] > RANK_RTOL * ev[5])
        assert immobilising(M, scratch) == expected
        lam_c = eigvalsh6(M, scratch)
        assert (lam_c[0] > RANK_RTOL * lam_c[5]) == expected
        verdicts.add(expected)
    assert verdicts == {True, False}


SIGMA_BOUND_RTOL = 1e-9
"""Rounding allowed on ``sigma sqrt(lambda_min) >= 1`` (SVD and eigenvalues of the reference) [-]."""

GRAM_VERDICT_RTOL = 1e-6
"""The Gram test is asked at ``lambda_min (1 -/+ GRAM_VERDICT_RTOL)``: clear of its rounding [-]."""

GRAM_SINGULAR_RTOL = 1e-9
"""States with ``lambda_min`` below this times the grasp's largest are singular: rounding decides
the verdict there, so they are asked only above their margin [-]."""


@njit
def _gram_verdicts(Gt, scale, codes, taus):
    """gram_below of each state (row of codes) at each tau, visiting the states in order."""
    gt = gram_test(Gt, scale)
    n = codes.shape[1]
    out = np.zeros((codes.shape[0], taus.shape[1]), dtype=np.bool_)
    for k in range(codes.shape[0]):
        s = 0
        for i in range(n):
            s = 3 * s + codes[k, i]
        level = search._decode(s, gt.code)
        for j in range(taus.shape[1]):
            out[k, j] = gram_below(gt, level, taus[k, j])
            level = n  # the sums stay those of this state
    return out


@pytest.mark.parametrize(("seed", "n", "q", "rigid", "scaled"), [(600, 4, 1, False, False), (601, 4, 2, True, True)])
def test_gram_bound_of_sigma_holds_in_every_state(seed, n, q, rigid, scaled):
    """The search's test before factoring a state C rests on ``sigma(C) >= 1 / sqrt(lambda_min)``
    of the scaled Gram matrix ``diag(s)^-1 G_C G_C^T diag(s)^-1`` of the directions C resists
    (``G_K^R`` is a right inverse of ``G_C``). Checked against the reference maps (SVD of
    ``G_K^R diag(s)``) in every state of two grasps; and the compiled test's verdict equals that
    of LAPACK's eigenvalues on both sides of ``lambda_min``, the states visited in C order (the
    contacts' sums carried from state to state)."""
    g = random_grasp(seed, n, q=q, rigid=rigid, wrench_scale=scaled)
    s = np.ones(6) if g.wrench_scale is None else np.asarray(g.wrench_scale)
    G = ref_grasp_matrix(g.positions, ref_frames(unit_normals(g)), g.reference_point)
    codes = np.array(list(np.ndindex(*(3,) * n)), dtype=np.int8)
    lam, trace = np.empty(len(codes)), np.empty(len(codes))
    checked = 0
    for k, code in enumerate(codes):
        cols = [3 * i + a for i, c in enumerate(code) for a in ((0, 1, 2) if c == 0 else (2,) if c == 1 else ())]
        Gc = G[:, cols] / s[:, None]
        lam[k], trace[k] = np.linalg.eigvalsh(Gc @ Gc.T)[0], np.trace(Gc @ Gc.T)
        _, _, _, GKR, _ = ref_state_quantities(g, [STATES[c] for c in code])
        if GKR is not None:
            assert ref_sigma(GKR, s) * np.sqrt(max(lam[k], 0.0)) >= 1.0 - SIGMA_BOUND_RTOL
            checked += 1
    assert checked > 3**n // 4
    resolved = lam > GRAM_SINGULAR_RTOL * lam.max()
    # A failed factor proves lambda_min <= tau; it surely fails only once tau is GRAM_TEST_RTOL
    # trace above lambda_min (the margin that keeps the proof safe from rounding).
    above = np.maximum(lam, 0.0) * (1.0 + GRAM_VERDICT_RTOL) + 2.0 * GRAM_TEST_RTOL * trace
    above += GRAM_SINGULAR_RTOL * lam.max()
    below = lam * (1.0 - GRAM_VERDICT_RTOL)
    got = _gram_verdicts(np.ascontiguousarray(G.T), s, codes, np.stack([below, above], axis=1))
    assert not got[resolved, 0].any()  # tau just below lambda_min: never proved
    assert got[:, 1].all()  # just above the margin: proved
