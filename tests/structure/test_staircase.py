"""staircase: orthogonal Z, staircase block structure, rank against planted systems."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from obscert.structure.staircase import StaircaseStep, controllability_staircase
from obscert.testing.planted import planted_system

EPS = np.finfo(float).eps


def _blocks(sizes, n):
    edges = np.cumsum((0,) + tuple(sizes))
    return [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])], int(edges[-1])


def _check_form(F, G, sc, atol):
    n = F.shape[0]
    Z = np.asarray(sc.Z)
    assert np.linalg.norm(Z.T @ Z - np.eye(n), 2) < 100 * n * EPS
    Ft, Gt = Z.T @ F @ Z, Z.T @ G
    r = sc.rank
    blocks, total = _blocks(sc.block_sizes, n)
    assert total == r
    # controllable part: uncontrollable rows see neither the controllable states nor G
    assert np.linalg.norm(Ft[r:, :r]) <= atol
    assert np.linalg.norm(Gt[r:, :]) <= atol
    if blocks:
        # G enters only the first block
        assert np.linalg.norm(Gt[blocks[0].stop:, :]) <= atol
        # block upper Hessenberg: block i feeds no block beyond i + 1
        for i, bi in enumerate(blocks):
            for bj in blocks[i + 2:]:
                assert np.linalg.norm(Ft[bj, bi]) <= atol
        # the sub-diagonal couplings have full row rank, sizes do not increase
        for i in range(len(blocks) - 1):
            sv = np.linalg.svd(Ft[blocks[i + 1], blocks[i]], compute_uv=False)
            assert sv.size == blocks[i + 1].stop - blocks[i + 1].start
            assert sv.min() > sc.steps[i + 1].threshold
        assert list(sc.block_sizes) == sorted(sc.block_sizes, reverse=True)


def test_integrator_chain_hand_example():
    n = 5
    F = np.diag(np.ones(n - 1), -1)    # x_{i+1}' = x_i: reached one state per step
    G = np.zeros((n, 1))
    G[0, 0] = 1.0
    sc = controllability_staircase(F, G, 1e-12)
    assert sc.rank == n and sc.block_sizes == (1,) * n
    assert len(sc.steps) == n and sc.neglected == 0.0
    assert all(s.rank == 1 and s.singular_values[0] == 1.0 and s.largest_dropped == 0.0
               for s in sc.steps)
    assert np.allclose(np.abs(sc.Z), np.eye(n), atol=1e-15)
    _check_form(F, G, sc, 1e-14)


def test_uncontrollable_hand_example():
    F = np.diag([-1.0, -2.0, -3.0])
    G = np.array([[1.0], [1.0], [0.0]])
    sc = controllability_staircase(F, G, 1e-10)
    assert sc.rank == 2 and sc.block_sizes == (1, 1)
    # the unreached direction is e3
    assert np.allclose(np.abs(sc.Z[:, 2]), [0.0, 0.0, 1.0], atol=1e-14)
    last = sc.steps[-1]
    assert last.rank == 0 and last.largest_dropped <= 1e-14
    _check_form(F, G, sc, 1e-14)


def test_zero_and_empty_input():
    F = np.array([[0.0, 1.0], [-1.0, 0.0]])
    sc = controllability_staircase(F, np.zeros((2, 1)), 1e-12)
    assert sc.rank == 0 and sc.block_sizes == () and np.array_equal(sc.Z, np.eye(2))
    assert len(sc.steps) == 1 and sc.steps[0].rank == 0 and sc.steps[0].gap == float("inf")
    sc = controllability_staircase(F, np.zeros((2, 0)), 1e-12)
    assert sc.rank == 0 and sc.steps == () and np.array_equal(sc.Z, np.eye(2))


def test_threshold_decides_and_neglected_reports_what_was_cut():
    eps = 1e-7
    F = np.array([[0.0, 0.0], [eps, 0.0]])
    G = np.array([[1.0], [0.0]])
    full = controllability_staircase(F, G, 1e-10)
    assert full.rank == 2 and full.neglected == 0.0
    cut = controllability_staircase(F, G, 1e-6)
    assert cut.rank == 1
    assert cut.neglected == pytest.approx(eps, rel=1e-12)
    step = cut.steps[-1]
    assert step.rank == 0 and step.largest_dropped == pytest.approx(eps, rel=1e-12)
    assert step.smallest_kept == float("inf") and step.gap == 0.0
    assert step.threshold == 1e-6


def test_step_evidence_properties():
    s = np.array([3.0, 1e-3, 1e-12])
    st2 = StaircaseStep(s, 2, 1e-9, 1e-3 / 1e-12)
    assert st2.largest_dropped == 1e-12 and st2.smallest_kept == 1e-3
    full = StaircaseStep(np.array([2.0, 1.0]), 2, 1e-9, float("inf"))
    assert full.largest_dropped == 0.0 and full.smallest_kept == 1.0
    sc = controllability_staircase(np.diag([1.0, 2.0]), np.array([[1.0, 0.0], [0.0, 1e-3]]), 1e-9)
    assert sc.steps[0].gap == float("inf") and sc.rank == 2 and sc.block_sizes == (2,)


def test_singular_values_are_descending_and_read_only():
    rng = np.random.default_rng(0)
    F, G = rng.standard_normal((6, 6)), rng.standard_normal((6, 2))
    sc = controllability_staircase(F, G, 1e-12)
    for step in sc.steps:
        s = step.singular_values
        assert np.all(np.diff(s) <= 0) and not s.flags.writeable
    assert not sc.Z.flags.writeable
    assert sc.rank == 6


@settings(max_examples=30, deadline=None)
@given(n=st.integers(2, 12), k=st.integers(0, 11), seed=st.integers(0, 2**32 - 1))
def test_rank_of_planted_dual_pair_matches_observability_matrix(n, k, seed):
    k = min(k, n - 1)
    rng = np.random.default_rng(seed)
    pl = planted_system(n, -rng.uniform(0.2, 1.0, k), rng=rng)
    A, C = np.array(pl.system.A), np.array(pl.system.C)
    scale = max(np.linalg.norm(A, 2), np.linalg.norm(C, 2))
    sc = controllability_staircase(A.T, C.T, 1e-9 * scale)
    assert sc.rank == pl.rank
    # independent: rank of [C; CA; ...] by its singular values on this well-scaled instance
    blocks, M = [], C
    for _ in range(n):
        blocks.append(M)
        M = M @ A
    s = np.linalg.svd(np.vstack(blocks), compute_uv=False)
    assert int(np.sum(s > 1e-9 * s[0])) == pl.rank
    _check_form(A.T, C.T, sc, 1e-12 * n * scale)
    # the unreached columns of Z span the planted unobservable subspace
    if k:
        Q, _ = np.linalg.qr(np.asarray(pl.unobservable_basis))
        cosines = np.linalg.svd(Q.T @ sc.Z[:, pl.rank:], compute_uv=False)
        assert cosines.min() > 1 - 1e-8


@pytest.mark.parametrize(("n", "p", "k"), [(150, 2, 4), (120, 6, 4), (80, 4, 3), (90, 3, 0)])
def test_long_staircases_of_few_outputs_keep_the_form(n, p, k):
    # n / p steps, each rotating the unreached coordinates by Householder reflectors in
    # factored form: the transformation stays orthogonal and the form exact to rounding
    rng = np.random.default_rng(n + p)
    pl = planted_system(n, -rng.uniform(0.2, 1.0, k), p=p, rng=rng)
    A, C = np.array(pl.system.A), np.array(pl.system.C)
    scale = max(np.linalg.norm(A, 2), np.linalg.norm(C, 2))
    sc = controllability_staircase(A.T, C.T, 1e-9 * scale)
    assert sc.rank == pl.rank
    assert len(sc.block_sizes) == -(-pl.rank // p)      # ceil(rank / p) blocks of p or fewer
    _check_form(A.T, C.T, sc, 1e-12 * n * scale)
    if k:
        Q, _ = np.linalg.qr(np.asarray(pl.unobservable_basis))
        cosines = np.linalg.svd(Q.T @ sc.Z[:, pl.rank:], compute_uv=False)
        assert cosines.min() > 1 - 1e-8


def test_couplings_dropped_at_separate_steps_are_examined_together_before_stopping():
    # step 2 keeps 1 of its 2 values and drops 0.9 thr (coordinate 1 into 3); the newest
    # coupling of step 3 is 0.9 thr alone (2 into 3), below the threshold; together they are
    # sqrt(2) 0.9 thr above it: the staircase examines the whole coupling and reaches 3
    thr = 1e-6
    F = np.zeros((4, 4))
    F[2, 0], F[3, 1], F[3, 2] = 1.0, 0.9 * thr, 0.9 * thr
    G = np.zeros((4, 2))
    G[0, 0] = G[1, 1] = 1.0
    sc = controllability_staircase(F, G, thr)
    assert sc.rank == 4 and sc.block_sizes == (2, 1, 1)
    last = sc.steps[-1].singular_values
    assert last.size == 1 and abs(last[0] - np.sqrt(2.0) * 0.9 * thr) < 1e-15
    assert sc.steps[1].rank == 1 and abs(sc.steps[1].largest_dropped - 0.9 * thr) < 1e-15
