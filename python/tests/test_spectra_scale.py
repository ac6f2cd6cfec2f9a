"""The sparse spectral path and the directed left null vector at scale,
checked against scipy's ARPACK (eigsh), closed forms and residuals."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla

import satcons as sc


def laplacian(g):
    a = g.adjacency().tocsr()
    return sp.diags(np.asarray(a.sum(axis=1)).ravel()) - a


def eigsh_smallest(g, k):
    """Shift-invert about a small negative shift: L + 1e-3 I is positive definite."""
    vals = sla.eigsh(laplacian(g).tocsc(), k=k, sigma=-1e-3, which="LM", tol=1e-14, return_eigenvectors=False)
    return np.sort(vals)


def eigsh_smallest_plain(g, k):
    """Plain Lanczos for graphs whose LU fills in (expanders)."""
    return np.sort(sla.eigsh(laplacian(g), k=k, which="SA", tol=1e-14, return_eigenvectors=False))


def eigsh_largest(g):
    return sla.eigsh(laplacian(g), k=1, which="LA", tol=1e-14, return_eigenvectors=False)[0]


def test_grid_100x100_against_eigsh_and_the_closed_form():
    # Far above the dense limit; benches/spectra.py runs the 300 x 300 grid.
    g = sc.Graph.grid((100, 100))
    lam2 = g.algebraic_connectivity()
    ref = eigsh_smallest(g, 2)[1]
    exact = 2 - 2 * np.cos(np.pi / 100)
    assert lam2 == pytest.approx(ref, rel=1e-8)
    assert lam2 == pytest.approx(exact, rel=1e-9)
    top = g.lambda_max()
    assert top == pytest.approx(eigsh_largest(g), rel=1e-8)
    assert top == pytest.approx(2 * (2 + 2 * np.cos(np.pi / 100)), rel=1e-9)


def test_random_regular_against_eigsh():
    g = sc.Graph.random_regular(6, 20_000, seed=1)
    assert g.algebraic_connectivity() == pytest.approx(eigsh_smallest_plain(g, 2)[1], rel=1e-8)
    assert g.lambda_max() == pytest.approx(eigsh_largest(g), rel=1e-8)


def test_smallest_eigenvalues_count_multiplicities():
    g = sc.Graph.grid((60, 60))
    path = 2 - 2 * np.cos(np.pi * np.arange(60) / 60)
    exact = np.sort(np.add.outer(path, path).ravel())[:8]
    got = g.smallest_eigenvalues(8)
    assert got.shape == (8,)
    assert got[0] == 0.0
    np.testing.assert_allclose(got[1:], exact[1:], rtol=1e-9)
    np.testing.assert_allclose(got[1:], eigsh_smallest(g, 8)[1:], rtol=1e-8)


def test_weighted_and_disconnected_graphs_above_the_dense_limit():
    base = sc.Graph.grid((70, 70))
    rng = np.random.default_rng(3)
    edges = [(i, j, float(w)) for (i, j, _), w in zip(base.edges(), rng.uniform(0.1, 10.0, base.num_edges))]
    g = sc.Graph.from_edges(base.n, edges)
    np.testing.assert_allclose(g.smallest_eigenvalues(4)[1:], eigsh_smallest(g, 4)[1:], rtol=1e-8)
    # Two copies side by side: lambda_2 = 0, then the copy's spectrum twice.
    n = base.n
    two = sc.Graph.from_edges(2 * n, edges + [(i + n, j + n, w) for i, j, w in edges])
    assert not two.is_connected()
    assert two.algebraic_connectivity() == 0.0
    got = two.smallest_eigenvalues(4)
    assert list(got[:2]) == [0.0, 0.0]
    lam2 = g.algebraic_connectivity()
    np.testing.assert_allclose(got[2:], [lam2, lam2], rtol=1e-9)


def directed_residual(g, p):
    r = laplacian(g).T @ p
    return np.abs(r).max() / np.abs(p * g.degrees()).max()


def test_directed_ring_of_1e5_agents():
    n = 100_000
    g = sc.Graph.from_edges(n, [(i, (i + 1) % n) for i in range(n)], directed=True)
    p = g.left_null_vector()
    assert (p > 0).all() and p.sum() == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(p, 1.0 / n, rtol=1e-9)
    assert directed_residual(g, p) < 1e-12


@pytest.mark.parametrize("extra", [0.05, 2.0])
def test_strongly_connected_random_digraph_of_3e4_agents(extra):
    """A directed ring plus random directed edges, few (LU) and many (an
    expander, power iteration)."""
    n = 30_000
    rng = np.random.default_rng(7)
    m = int(extra * n)
    i, j = rng.integers(0, n, m), rng.integers(0, n, m)
    keep = (i != j) & (j != (i + 1) % n)
    pairs = {(a, b) for a, b in zip(i[keep].tolist(), j[keep].tolist())}
    w = rng.uniform(0.5, 2.0, len(pairs))
    edges = [(k, (k + 1) % n, 1.0) for k in range(n)] + [(a, b, float(x)) for (a, b), x in zip(sorted(pairs), w)]
    g = sc.Graph.from_edges(n, edges, directed=True)
    p = g.left_null_vector()
    assert (p > 0).all() and p.sum() == pytest.approx(1.0, abs=1e-12)
    assert directed_residual(g, p) < 1e-10


def test_not_strongly_connected_is_refused():
    n = 5000
    g = sc.Graph.from_edges(n, [(i, i + 1) for i in range(n - 1)], directed=True)
    with pytest.raises(sc.SatconsError, match="strongly"):
        g.left_null_vector()


@pytest.mark.parametrize("k", [0, 5001, -1, 2.5, "3"])
def test_bad_k_is_named(k):
    g = sc.Graph.ring(5000)
    with pytest.raises(sc.SatconsError, match="k"):
        g.smallest_eigenvalues(k)


def test_directed_graphs_have_no_symmetric_spectrum():
    g = sc.Graph.from_edges(5000, [(i, (i + 1) % 5000) for i in range(5000)], directed=True)
    for f in (g.algebraic_connectivity, g.lambda_max, lambda: g.smallest_eigenvalues(2)):
        with pytest.raises(sc.SatconsError, match="undirected"):
            f()
