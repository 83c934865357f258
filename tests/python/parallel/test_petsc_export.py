"""The MDP in PETSc's binary format (docs/petsc_export.md), read back with PETSc's own reader
(PetscBinaryIO.py, shipped with Debian's petsc-dev, which libsundials-dev depends on)."""

import glob
import json
import sys

import numpy as np
import pytest
import scipy.sparse as sp

import cgopt
from cgopt import metastability as ms

READERS = sorted(glob.glob("/usr/share/petsc/*/lib/petsc/bin/PetscBinaryIO.py"))
pytestmark = pytest.mark.skipif(not READERS, reason="PETSc's PetscBinaryIO.py is not installed (petsc-dev)")

SMALL = cgopt.MeshSpec([4, 8, 7, 7], [0.0, -0.75, -2.4, 0.0], [1.0, -0.2, -0.6, 2.8])


def read(path):
    sys.path.insert(0, READERS[-1].rsplit("/", 1)[0])
    try:
        import PetscBinaryIO
    finally:
        sys.path.pop(0)
    io = PetscBinaryIO.PetscBinaryIO(precision="double", indices="32bit", complexscalars=False)
    # PETSc's reader returns big-endian arrays, which scipy.sparse refuses: converted to native.
    (((M, N), (I, J, V)),) = io.readBinaryFile(str(path), mattype="sparse")
    return sp.csr_matrix((V.astype(np.float64), J.astype(np.int64), I.astype(np.int64)), shape=(M, N))


def test_the_exported_mdp_has_the_same_optimal_values(tmp_path):
    actions = cgopt.ActionSet(np.radians([26, 30, 34]).tolist(), [2.0])
    T = cgopt.build_transitions(
        cgopt.ModelParams(), cgopt.ControlParams(), cgopt.Terrain.flat(1.0), SMALL, actions
    )
    cgopt.export_petsc_mdp(T, tmp_path, gamma=0.99)
    info = json.loads((tmp_path / "mdp.json").read_text())
    N, A = T.num_nodes, T.num_actions
    assert (info["states"], info["fall_state"], info["actions"]) == (N + 1, N, A)
    assert info["identity"] == T.identity
    P, R = read(tmp_path / "transitions.petsc"), read(tmp_path / "reward.petsc").toarray()
    assert P.shape == ((N + 1) * A, N + 1) and R.shape == (N + 1, A)
    np.testing.assert_allclose(np.asarray(P.sum(axis=1)).ravel(), 1.0, atol=1e-12)
    np.testing.assert_array_equal(R[:N], T.reward.reshape(N, A))
    assert not R[N].any() and np.all(P[N * A :, N].toarray() == 1.0)  # the fall state absorbs
    # Value iteration on the exported arrays alone reaches cgopt's fixed point, up to the float32
    # weights: cgopt's value iteration uses them as stored (sums 1 +- 1e-7), the export renormalised
    # them in float64, and a horizon of 1 / (1 - gamma) = 100 steps amplifies that to ~1e-6 relative.
    V = np.zeros(N + 1)
    for _ in range(3000):
        V_new = (R + 0.99 * (P @ V).reshape(N + 1, A)).max(axis=1)
        if np.abs(V_new - V).max() < 1e-12:
            break
        V = V_new
    solution = cgopt.value_iteration(T, cgopt.SolverParams(gamma=0.99, tol=1e-10))
    np.testing.assert_allclose(V[:N], solution.value, rtol=3e-6, atol=1e-9)


def test_the_stochastic_mdp_exports_its_merged_rows_and_falls(tmp_path):
    terrain = cgopt.StochasticTerrainParams(model="step_height", height_sd=0.01, samples=4)
    actions = cgopt.ActionSet(np.radians([28, 32]).tolist(), [2.0])
    spec = cgopt.MeshSpec([1, 8, 7, 7], [0.0, -0.75, -2.4, 0.0], [1.0, -0.2, -0.6, 2.8])
    st = cgopt.build_stochastic_transitions(
        cgopt.ModelParams(), cgopt.ControlParams(), terrain, spec, actions
    )
    mdp = ms.stochastic_mdp(st)
    cgopt.export_petsc_mdp(mdp, tmp_path)
    P = read(tmp_path / "transitions.petsc")
    N, A = mdp.num_nodes, mdp.num_actions
    np.testing.assert_array_equal(P[: N * A, :N].toarray(), mdp.P.toarray())
    np.testing.assert_array_equal(P[: N * A, N].toarray().ravel(), mdp.fall.ravel())
    np.testing.assert_array_equal(read(tmp_path / "reward.petsc").toarray()[:N], mdp.distance)
