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
    g = gm.kernel_grasp
    cert = kernels.normal_cert(g.rows, gm.n)
    M, L = np.empty((6, 6)), np.empty((6, 6))
    work = np.empty((4, max(3 * gm.n, kernels.PACKED)))
    rng = np.random.default_rng(seed)
    pruned = kept = 0
    for _ in range(80):
        code = rng.integers(0, 3, size=gm.n).astype(np.int8)
        status, _, _, value, *_ = gm.solve_state(code)
        if status != kernels.OK:
            continue
        assert kernels._factor(code, g, M, L, work)
        for tau in (value - 0.5, value - 1e-3, value + 1e-3, value + 0.5):
            if kernels.normals_below(code, g.G, work, tau, cert):
                assert value <= tau + CERT_ATOL
                pruned += 1
            else:
                kept += 1
    assert pruned > 0 and kept > 0


KERNEL_MODULE = """
from .jit import jit
from .constants import K


@jit
def value():
    return K
"""


def _kernel_value(pkg) -> int:
    import subprocess
    import sys

    code = "import importlib; print(importlib.import_module('pkg.kernel').value())"
    out = subprocess.run([sys.executable, "-c", code], cwd=pkg.parent, capture_output=True, text=True, check=True)
    return int(out.stdout.strip())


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

    from robustness import jit, kernels, kernels_nd

    names = {p.name for p in jit.kernel_sources()}
    assert {"kernels.py", "kernels_nd.py", "tolerances.py", "jit.py"} <= names
    for module in (kernels, kernels_nd):
        for _, obj in inspect.getmembers(module):
            if hasattr(obj, "py_func") and inspect.getmodule(obj.py_func) is module:
                assert obj._cache._impl.locator.get_source_stamp() == jit.source_stamp(), obj


def test_kernel_grasp_fields_are_what_they_name():
    """The plain tuple the kernels are called with (GraspModel.kernel_data), read back by name,
    holds the model's arrays in the right fields (a field order mistake would fail here)."""
    g = random_grasp(403, 5, q=1, rigid=False)
    gm = GraspModel(rb.GraspSnapshot(**g.kwargs()))
    k = gm.kernel_grasp
    assert k.G is gm.G and k.J is gm.J and k.w is gm.w and k.scale is gm.scale
    assert not k.rigid and k.rq == gm.snapshot.joint_stiffness[0, 0] and k.uniform_k == 0.0
    np.testing.assert_array_equal(k.ks, gm.ks.reshape(-1))
    for name in kernels.Rows._fields:
        assert getattr(k.rows, name) is getattr(gm.rows, name)
    assert k.T.shape == (gm.n, 3, kernels.PACKED) and k.TQ.shape[0] == 0
