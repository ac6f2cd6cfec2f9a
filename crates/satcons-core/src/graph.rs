//! Weighted graphs in CSR form: builders, seeded generators, connectivity and
//! spectra.
//!
//! Edge convention (DESIGN.md §1): an edge `(i, j, w)` means **agent `i`
//! listens to agent `j`** with weight `w`, i.e. `a_ij = w`. An undirected edge
//! also sets `a_ji = w`. The Laplacian is `L = D - A` with `D = diag(A 1)`.
//!
//! ```
//! use satcons_core::graph::Graph;
//! let g = Graph::from_edges(3, &[(0, 1, 1.0), (1, 2, 2.0)], false).unwrap();
//! assert!(g.is_connected());
//! assert_eq!(g.degrees(), &[1.0, 3.0, 2.0]);
//! ```

use std::collections::{BTreeMap, BTreeSet, HashSet, VecDeque};

use nalgebra::{DMatrix, DVector};
use nalgebra_sparse::{CooMatrix, CsrMatrix};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::rng::Draw;

/// Largest `n` for which the dense eigen- and null-space routines run.
pub const DENSE_LIMIT: usize = 3000;

/// A weighted, directed or undirected graph over agents `0..n`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "GraphData", into = "GraphData")]
pub struct Graph {
    directed: bool,
    adjacency: CsrMatrix<f64>,
    degrees: Vec<f64>,
}

/// The serialised form of a [`Graph`]: its edge list.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraphData {
    /// Number of agents.
    pub n: usize,
    /// Directed or not.
    pub directed: bool,
    /// `(i, j, w)`: agent `i` listens to `j` with weight `w`.
    pub edges: Vec<(usize, usize, f64)>,
}

impl TryFrom<GraphData> for Graph {
    type Error = Error;
    fn try_from(d: GraphData) -> Result<Self> {
        Graph::from_edges(d.n, &d.edges, d.directed)
    }
}

impl From<Graph> for GraphData {
    fn from(g: Graph) -> Self {
        GraphData {
            n: g.n(),
            directed: g.directed,
            edges: g.edges(),
        }
    }
}

fn check_weight(i: usize, j: usize, weight: f64) -> Result<()> {
    if weight.is_finite() && weight > 0.0 {
        Ok(())
    } else {
        Err(Error::BadWeight { i, j, weight })
    }
}

impl Graph {
    /// Builds a graph from `(i, j, w)` triples (agent `i` listens to `j`).
    ///
    /// # Errors
    /// An empty graph, an endpoint out of range, a self-loop, an edge given
    /// twice (for undirected graphs `(i, j)` and `(j, i)` are the same edge),
    /// or a weight that is not positive and finite.
    pub fn from_edges(n: usize, edges: &[(usize, usize, f64)], directed: bool) -> Result<Self> {
        if n == 0 {
            return Err(Error::EmptyGraph);
        }
        let mut seen = HashSet::with_capacity(edges.len());
        let mut triplets = Vec::with_capacity(if directed { 1 } else { 2 } * edges.len());
        for &(i, j, w) in edges {
            if i >= n || j >= n {
                return Err(Error::EdgeOutOfRange { i, j, n });
            }
            if i == j {
                return Err(Error::SelfLoop { i });
            }
            check_weight(i, j, w)?;
            let key = if directed {
                (i, j)
            } else {
                (i.min(j), i.max(j))
            };
            if !seen.insert(key) {
                return Err(Error::DuplicateEdge { i, j });
            }
            triplets.push((i, j, w));
            if !directed {
                triplets.push((j, i, w));
            }
        }
        Ok(Self::from_sorted_triplets(n, directed, triplets))
    }

    /// Builds from checked triplets (no duplicates, no self-loops).
    fn from_sorted_triplets(n: usize, directed: bool, mut t: Vec<(usize, usize, f64)>) -> Self {
        t.sort_by_key(|&(i, j, _)| (i, j));
        let mut offsets = vec![0usize; n + 1];
        for &(i, _, _) in &t {
            offsets[i + 1] += 1;
        }
        for k in 0..n {
            offsets[k + 1] += offsets[k];
        }
        let cols: Vec<usize> = t.iter().map(|e| e.1).collect();
        let vals: Vec<f64> = t.iter().map(|e| e.2).collect();
        let adjacency = CsrMatrix::try_from_csr_data(n, n, offsets, cols, vals)
            .expect("triplets are sorted, in range and unique");
        let degrees = (0..n)
            .map(|i| adjacency.row(i).values().iter().sum())
            .collect();
        Graph {
            directed,
            adjacency,
            degrees,
        }
    }

    /// Builds a graph from a dense adjacency `a[(i, j)] = a_ij` (zeros are no edge).
    ///
    /// # Errors
    /// A non-square or empty matrix, a negative or non-finite entry, a
    /// non-zero diagonal, or (undirected) an asymmetric matrix.
    pub fn from_dense(a: &DMatrix<f64>, directed: bool) -> Result<Self> {
        let n = a.nrows();
        if a.ncols() != n {
            return Err(Error::BadShape(format!(
                "adjacency is {}x{}, it must be square",
                a.nrows(),
                a.ncols()
            )));
        }
        let mut edges = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let w = a[(i, j)];
                if w == 0.0 {
                    continue;
                }
                if !directed {
                    if a[(j, i)] != w {
                        return Err(Error::NotSymmetric {
                            i,
                            j,
                            a_ij: w,
                            a_ji: a[(j, i)],
                        });
                    }
                    if j < i {
                        continue;
                    }
                }
                edges.push((i, j, w));
            }
        }
        Self::from_edges(n, &edges, directed)
    }

    /// Builds a graph from CSR arrays of the adjacency (row `i` lists whom
    /// agent `i` listens to).
    ///
    /// # Errors
    /// Arrays that do not form an `n x n` CSR matrix, and everything
    /// [`Graph::from_dense`] rejects.
    pub fn from_csr(
        n: usize,
        row_offsets: &[usize],
        col_indices: &[usize],
        values: &[f64],
        directed: bool,
    ) -> Result<Self> {
        if row_offsets.len() != n + 1 {
            return Err(Error::BadShape(format!(
                "row_offsets has length {}, expected n + 1 = {}",
                row_offsets.len(),
                n + 1
            )));
        }
        if col_indices.len() != values.len() {
            return Err(Error::BadShape(format!(
                "col_indices has {} entries but values has {}",
                col_indices.len(),
                values.len()
            )));
        }
        if row_offsets[0] != 0
            || row_offsets.windows(2).any(|w| w[0] > w[1])
            || row_offsets[n] != col_indices.len()
        {
            return Err(Error::BadShape(
                "row_offsets must start at 0, never decrease and end at nnz".into(),
            ));
        }
        let mut t: BTreeMap<(usize, usize), f64> = BTreeMap::new();
        for i in 0..n {
            for k in row_offsets[i]..row_offsets[i + 1] {
                let j = col_indices[k];
                if j >= n {
                    return Err(Error::EdgeOutOfRange { i, j, n });
                }
                if values[k] == 0.0 {
                    continue;
                }
                if t.insert((i, j), values[k]).is_some() {
                    return Err(Error::DuplicateEdge { i, j });
                }
            }
        }
        let mut edges = Vec::with_capacity(t.len());
        for (&(i, j), &w) in &t {
            if !directed {
                let back = t.get(&(j, i)).copied().unwrap_or(0.0);
                if back != w {
                    return Err(Error::NotSymmetric {
                        i,
                        j,
                        a_ij: w,
                        a_ji: back,
                    });
                }
                if j < i {
                    continue;
                }
            }
            edges.push((i, j, w));
        }
        Self::from_edges(n, &edges, directed)
    }

    // ----- generators -------------------------------------------------------

    fn unweighted(n: usize, pairs: impl IntoIterator<Item = (usize, usize)>) -> Result<Self> {
        let edges: Vec<_> = pairs.into_iter().map(|(i, j)| (i, j, 1.0)).collect();
        Self::from_edges(n, &edges, false)
    }

    /// The complete graph `K_n`, unit weights.
    ///
    /// # Errors
    /// `n = 0`.
    pub fn complete(n: usize) -> Result<Self> {
        Self::unweighted(n, (0..n).flat_map(|i| (i + 1..n).map(move |j| (i, j))))
    }

    /// The path `0 - 1 - ... - (n-1)`, unit weights.
    ///
    /// # Errors
    /// `n = 0`.
    pub fn path(n: usize) -> Result<Self> {
        Self::unweighted(n, (1..n).map(|i| (i - 1, i)))
    }

    /// The ring where each agent is joined to its `k` nearest neighbours on
    /// each side, unit weights.
    ///
    /// # Errors
    /// `k = 0` or `2k >= n` (the neighbourhoods would overlap).
    pub fn ring(n: usize, k: usize) -> Result<Self> {
        if k == 0 || 2 * k >= n {
            return Err(Error::BadParameter {
                name: "k",
                value: k.to_string(),
                why: format!("a ring of {n} agents needs 1 <= k and 2k < n"),
            });
        }
        Self::unweighted(
            n,
            (0..n).flat_map(|i| (1..=k).map(move |d| (i, (i + d) % n))),
        )
    }

    /// The star with centre `0`, unit weights.
    ///
    /// # Errors
    /// `n = 0`.
    pub fn star(n: usize) -> Result<Self> {
        Self::unweighted(n, (1..n).map(|i| (0, i)))
    }

    /// Erdős–Rényi `G(n, p)`: each of the `n(n-1)/2` pairs is an edge with
    /// probability `p`, drawn from `seed`.
    ///
    /// # Errors
    /// `n = 0` or `p` outside `[0, 1]`.
    pub fn erdos_renyi(n: usize, p: f64, seed: u64) -> Result<Self> {
        if !(0.0..=1.0).contains(&p) {
            return Err(Error::BadParameter {
                name: "p",
                value: p.to_string(),
                why: "a probability must lie in [0, 1]".into(),
            });
        }
        let mut draw = Draw::new(seed);
        let mut pairs = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                if draw.uniform() < p {
                    pairs.push((i, j));
                }
            }
        }
        Self::unweighted(n, pairs)
    }

    /// A uniformly drawn simple `d`-regular graph (pairing model with the
    /// Steger–Wormald repair step: stubs that would make a loop or a double
    /// edge are re-paired, and the draw restarts if no repair is possible).
    ///
    /// # Errors
    /// `d >= n` or `n d` odd.
    pub fn random_regular(n: usize, d: usize, seed: u64) -> Result<Self> {
        if d >= n || (n * d) % 2 == 1 {
            return Err(Error::BadParameter {
                name: "d",
                value: d.to_string(),
                why: format!("a {d}-regular graph on {n} agents needs d < n and n*d even"),
            });
        }
        let mut draw = Draw::new(seed);
        for _attempt in 0..1000 {
            if let Some(pairs) = try_regular(n, d, &mut draw) {
                return Self::unweighted(n, pairs);
            }
        }
        Err(Error::BadParameter {
            name: "d",
            value: d.to_string(),
            why: "no simple regular graph found in 1000 attempts".into(),
        })
    }

    /// Watts–Strogatz small world: a [`Graph::ring`] with `k` neighbours on
    /// each side whose edges `(i, i+d)` are each rewired with probability
    /// `beta` to `(i, w)`, `w` uniform among agents not yet joined to `i`.
    ///
    /// # Errors
    /// As [`Graph::ring`], or `beta` outside `[0, 1]`.
    pub fn watts_strogatz(n: usize, k: usize, beta: f64, seed: u64) -> Result<Self> {
        Self::ring(n, k)?;
        if !(0.0..=1.0).contains(&beta) {
            return Err(Error::BadParameter {
                name: "beta",
                value: beta.to_string(),
                why: "a probability must lie in [0, 1]".into(),
            });
        }
        let mut nb: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); n];
        for i in 0..n {
            for d in 1..=k {
                nb[i].insert((i + d) % n);
                nb[(i + d) % n].insert(i);
            }
        }
        let mut draw = Draw::new(seed);
        for d in 1..=k {
            for i in 0..n {
                let j = (i + d) % n;
                if draw.uniform() < beta && nb[i].len() < n - 1 {
                    let w = loop {
                        let w = draw.below(n);
                        if w != i && !nb[i].contains(&w) {
                            break w;
                        }
                    };
                    nb[i].remove(&j);
                    nb[j].remove(&i);
                    nb[i].insert(w);
                    nb[w].insert(i);
                }
            }
        }
        let pairs: Vec<_> = (0..n)
            .flat_map(|i| nb[i].iter().filter(move |&&j| j > i).map(move |&j| (i, j)))
            .collect();
        Self::unweighted(n, pairs)
    }

    // ----- access -----------------------------------------------------------

    /// Number of agents.
    pub fn n(&self) -> usize {
        self.adjacency.nrows()
    }

    /// Whether edges are one-way.
    pub fn directed(&self) -> bool {
        self.directed
    }

    /// Number of edges (an undirected edge counts once).
    pub fn num_edges(&self) -> usize {
        let nnz = self.adjacency.nnz();
        if self.directed {
            nnz
        } else {
            nnz / 2
        }
    }

    /// The adjacency `A` in CSR form (`a_ij`, row `i` = whom `i` listens to).
    pub fn adjacency(&self) -> &CsrMatrix<f64> {
        &self.adjacency
    }

    /// Weighted in-degrees `d_i = sum_j a_ij` (row sums).
    pub fn degrees(&self) -> &[f64] {
        &self.degrees
    }

    /// The edges as `(i, j, w)`; undirected edges once, with `i < j`.
    pub fn edges(&self) -> Vec<(usize, usize, f64)> {
        self.adjacency
            .triplet_iter()
            .filter(|&(i, j, _)| self.directed || i < j)
            .map(|(i, j, &w)| (i, j, w))
            .collect()
    }

    /// `L = D - A`, sparse.
    pub fn laplacian(&self) -> CsrMatrix<f64> {
        let n = self.n();
        let mut coo = CooMatrix::new(n, n);
        for (i, &d) in self.degrees.iter().enumerate() {
            coo.push(i, i, d);
        }
        for (i, j, &w) in self.adjacency.triplet_iter() {
            coo.push(i, j, -w);
        }
        CsrMatrix::from(&coo)
    }

    /// `L = D - A`, dense.
    ///
    /// # Errors
    /// `n` above [`DENSE_LIMIT`].
    pub fn laplacian_dense(&self) -> Result<DMatrix<f64>> {
        self.check_dense("a dense Laplacian")?;
        let n = self.n();
        let mut l = DMatrix::zeros(n, n);
        for (i, j, &w) in self.adjacency.triplet_iter() {
            l[(i, j)] = -w;
        }
        for (i, &d) in self.degrees.iter().enumerate() {
            l[(i, i)] = d;
        }
        Ok(l)
    }

    fn check_dense(&self, what: &'static str) -> Result<()> {
        if self.n() > DENSE_LIMIT {
            Err(Error::TooLarge {
                what,
                n: self.n(),
                limit: DENSE_LIMIT,
            })
        } else {
            Ok(())
        }
    }

    /// Agents reachable from `start` following rows (`i -> j` if `a_ij > 0`).
    fn reach(&self, start: usize, transpose: bool) -> Vec<bool> {
        let adj = if transpose {
            std::borrow::Cow::Owned(self.adjacency.transpose())
        } else {
            std::borrow::Cow::Borrowed(&self.adjacency)
        };
        let mut seen = vec![false; self.n()];
        let mut queue = VecDeque::from([start]);
        seen[start] = true;
        while let Some(i) = queue.pop_front() {
            for &j in adj.row(i).col_indices() {
                if !seen[j] {
                    seen[j] = true;
                    queue.push_back(j);
                }
            }
        }
        seen
    }

    /// Whether the graph is connected, ignoring edge directions.
    pub fn is_connected(&self) -> bool {
        if !self.directed {
            return self.reach(0, false).into_iter().all(|s| s);
        }
        let mut sym = self.clone();
        sym.adjacency = &self.adjacency + &self.adjacency.transpose();
        sym.reach(0, false).into_iter().all(|s| s)
    }

    /// Whether every agent reaches every other along edges (for undirected
    /// graphs the same as [`Graph::is_connected`]).
    pub fn is_strongly_connected(&self) -> bool {
        self.reach(0, false).into_iter().all(|s| s) && self.reach(0, true).into_iter().all(|s| s)
    }

    /// Eigenvalues of the Laplacian of an undirected graph, ascending.
    ///
    /// # Errors
    /// A directed graph, or `n` above [`DENSE_LIMIT`].
    pub fn laplacian_spectrum(&self) -> Result<Vec<f64>> {
        if self.directed {
            return Err(Error::NotApplicable(
                "the Laplacian spectrum is computed for undirected graphs only".into(),
            ));
        }
        let l = self.laplacian_dense()?;
        let mut ev: Vec<f64> = l.symmetric_eigenvalues().iter().copied().collect();
        ev.sort_by(f64::total_cmp);
        Ok(ev)
    }

    /// Algebraic connectivity `lambda_2` of an undirected graph (0 for `n = 1`).
    ///
    /// # Errors
    /// As [`Graph::laplacian_spectrum`].
    pub fn algebraic_connectivity(&self) -> Result<f64> {
        let ev = self.laplacian_spectrum()?;
        Ok(ev.get(1).copied().unwrap_or(0.0))
    }

    /// Largest Laplacian eigenvalue `lambda_max` of an undirected graph.
    ///
    /// # Errors
    /// As [`Graph::laplacian_spectrum`].
    pub fn lambda_max(&self) -> Result<f64> {
        let ev = self.laplacian_spectrum()?;
        Ok(ev[ev.len() - 1])
    }

    /// The left null vector `p` of `L` (`p^T L = 0`, `sum p = 1`), which makes
    /// `p . x` invariant along the single-integrator flow. Uniform `1/n` for
    /// undirected connected graphs; a dense LU solve up to [`DENSE_LIMIT`]
    /// agents, power iteration above ([`Graph::left_null_vector_iterative`]).
    ///
    /// # Errors
    /// A graph that is not (strongly) connected, or (large graphs) power
    /// iteration that does not converge.
    pub fn left_null_vector(&self) -> Result<Vec<f64>> {
        let n = self.n();
        if !self.is_strongly_connected() {
            return Err(Error::NotApplicable(
                "the left null vector is unique only for (strongly) connected graphs".into(),
            ));
        }
        if !self.directed {
            return Ok(vec![1.0 / n as f64; n]);
        }
        if n > DENSE_LIMIT {
            // About 5e8 multiply-adds at most (a second or two), so that a slowly
            // mixing graph ends in an error instead of a hang.
            let max_iter = (500_000_000 / self.adjacency.nnz().max(1)).clamp(1000, 1_000_000);
            return self.left_null_vector_iterative(1e-15, max_iter);
        }
        // Solve L^T p = 0 with the last equation replaced by sum p = 1.
        let mut m = self.laplacian_dense()?.transpose();
        for j in 0..n {
            m[(n - 1, j)] = 1.0;
        }
        let mut b = DVector::zeros(n);
        b[n - 1] = 1.0;
        let p = m.lu().solve(&b).ok_or_else(|| {
            Error::NotApplicable("the Laplacian's null space is not one-dimensional".into())
        })?;
        Ok(p.iter().copied().collect())
    }
}

impl Graph {
    /// The left null vector of a strongly connected directed graph by power
    /// iteration, for graphs too large for the dense solve.
    ///
    /// `p^T L = 0` means `q_j = p_j d_j` is the stationary distribution of
    /// the random walk `D^{-1} A`; the lazy walk `(I + D^{-1} A) / 2` has the
    /// same one and converges whatever the period. Stops when an iteration
    /// changes `q` by less than `tol` (l1), then checks the residual.
    ///
    /// # Errors
    /// No convergence within `max_iter` iterations, or a residual that is
    /// not small.
    pub fn left_null_vector_iterative(&self, tol: f64, max_iter: usize) -> Result<Vec<f64>> {
        let n = self.n();
        let at = self.adjacency.transpose();
        let d = &self.degrees;
        let mut q = vec![1.0 / n as f64; n];
        let mut next = vec![0.0; n];
        let mut converged = n == 1;
        for _ in 0..max_iter {
            if converged {
                break;
            }
            for (j, nj) in next.iter_mut().enumerate() {
                let row = at.row(j);
                let flow: f64 = row
                    .col_indices()
                    .iter()
                    .zip(row.values())
                    .map(|(&i, &a)| a * q[i] / d[i])
                    .sum();
                *nj = 0.5 * (q[j] + flow);
            }
            let total: f64 = next.iter().sum();
            let mut change = 0.0;
            for (qj, nj) in q.iter_mut().zip(&next) {
                let v = nj / total;
                change += (v - *qj).abs();
                *qj = v;
            }
            converged = change < tol;
        }
        if !converged {
            return Err(Error::NotApplicable(format!(
                "the left null vector did not converge in {max_iter} power iterations (the graph mixes too slowly)"
            )));
        }
        let mut p: Vec<f64> = q
            .iter()
            .zip(d)
            .map(|(qj, dj)| if n == 1 { 1.0 } else { qj / dj })
            .collect();
        let sum: f64 = p.iter().sum();
        p.iter_mut().for_each(|v| *v /= sum);
        // Residual (p^T L)_j = p_j d_j - sum_i p_i a_ij, relative to p_j d_j.
        let worst = (0..n)
            .map(|j| {
                let row = at.row(j);
                let inflow: f64 = row
                    .col_indices()
                    .iter()
                    .zip(row.values())
                    .map(|(&i, &a)| p[i] * a)
                    .sum();
                (p[j] * d[j] - inflow).abs() / (p[j] * d[j]).max(f64::MIN_POSITIVE)
            })
            .fold(0.0, f64::max);
        if n > 1 && worst > 1e-9 {
            return Err(Error::NotApplicable(format!(
                "the left null vector from power iteration has a relative residual of {worst:e}"
            )));
        }
        Ok(p)
    }
}

/// One pairing attempt for [`Graph::random_regular`]; `None` when stuck.
fn try_regular(n: usize, d: usize, draw: &mut Draw) -> Option<Vec<(usize, usize)>> {
    let mut edges: HashSet<(usize, usize)> = HashSet::with_capacity(n * d / 2);
    let mut order = Vec::with_capacity(n * d / 2);
    let mut stubs: Vec<usize> = (0..n).flat_map(|v| std::iter::repeat_n(v, d)).collect();
    while !stubs.is_empty() {
        draw.shuffle(&mut stubs);
        let mut left: BTreeMap<usize, usize> = BTreeMap::new();
        for pair in stubs.chunks_exact(2) {
            let (a, b) = (pair[0].min(pair[1]), pair[0].max(pair[1]));
            if a != b && edges.insert((a, b)) {
                order.push((a, b));
            } else {
                *left.entry(a).or_default() += 1;
                *left.entry(b).or_default() += 1;
            }
        }
        // Stuck if no two distinct leftover agents can still be joined.
        let nodes: Vec<usize> = left.keys().copied().collect();
        let repairable = nodes.iter().enumerate().any(|(k, &a)| {
            nodes[k + 1..]
                .iter()
                .any(|&b| !edges.contains(&(a.min(b), a.max(b))))
        });
        if !left.is_empty() && !repairable {
            return None;
        }
        stubs = left
            .into_iter()
            .flat_map(|(v, c)| std::iter::repeat_n(v, c))
            .collect();
    }
    Some(order)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The directed example of the paper's Section 6.4 (Fig. 9).
    pub(crate) fn paper_directed() -> Graph {
        let e = [
            (0, 1, 1.0),
            (0, 2, 3.0),
            (1, 4, 2.0),
            (2, 3, 2.0),
            (3, 4, 4.0),
            (4, 0, 1.0),
            (4, 5, 1.0),
            (5, 2, 1.0),
        ];
        Graph::from_edges(6, &e, true).unwrap()
    }

    #[test]
    fn paper_laplacian_and_left_null_vector() {
        let g = paper_directed();
        let l = g.laplacian_dense().unwrap();
        let want = [
            [4., -1., -3., 0., 0., 0.],
            [0., 2., 0., 0., -2., 0.],
            [0., 0., 2., -2., 0., 0.],
            [0., 0., 0., 4., -4., 0.],
            [-1., 0., 0., 0., 2., -1.],
            [0., 0., -1., 0., 0., 1.],
        ];
        for i in 0..6 {
            for j in 0..6 {
                assert_eq!(l[(i, j)], want[i][j], "L[{i},{j}]");
            }
        }
        assert!(g.is_strongly_connected());
        let p = g.left_null_vector().unwrap();
        let paper = [0.0678, 0.0339, 0.2373, 0.1186, 0.2712, 0.2712];
        for (a, b) in p.iter().zip(paper) {
            assert!((a - b).abs() < 5e-5, "{p:?}");
        }
        // Exact: p = [4, 2, 14, 7, 16, 16] / 59.
        assert!((p[0] - 4.0 / 59.0).abs() < 1e-14);
    }

    #[test]
    fn rejects_bad_edges() {
        assert_eq!(Graph::from_edges(0, &[], false), Err(Error::EmptyGraph));
        assert!(matches!(
            Graph::from_edges(3, &[(0, 3, 1.0)], false),
            Err(Error::EdgeOutOfRange { i: 0, j: 3, n: 3 })
        ));
        assert!(matches!(
            Graph::from_edges(3, &[(1, 1, 1.0)], false),
            Err(Error::SelfLoop { i: 1 })
        ));
        assert!(matches!(
            Graph::from_edges(3, &[(0, 1, 1.0), (1, 0, 1.0)], false),
            Err(Error::DuplicateEdge { i: 1, j: 0 })
        ));
        assert!(Graph::from_edges(3, &[(0, 1, 1.0), (1, 0, 1.0)], true).is_ok());
        for w in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                Graph::from_edges(3, &[(0, 1, w)], false),
                Err(Error::BadWeight { .. })
            ));
        }
    }

    #[test]
    fn dense_and_csr_builders_agree() {
        let g = paper_directed();
        let mut a = DMatrix::zeros(6, 6);
        for (i, j, w) in g.edges() {
            a[(i, j)] = w;
        }
        assert_eq!(Graph::from_dense(&a, true).unwrap(), g);
        assert!(matches!(
            Graph::from_dense(&a, false),
            Err(Error::NotSymmetric { .. })
        ));
        let (off, col, val) = g.adjacency().csr_data();
        assert_eq!(Graph::from_csr(6, off, col, val, true).unwrap(), g);
    }

    #[test]
    fn generators_have_expected_sizes_and_spectra() {
        let n = 7;
        let k = Graph::complete(n).unwrap();
        assert_eq!(k.num_edges(), 21);
        // K_n: eigenvalues 0 and n (n-1 times).
        assert!((k.algebraic_connectivity().unwrap() - 7.0).abs() < 1e-12);
        let p = Graph::path(n).unwrap();
        // Path: lambda_k = 2 - 2 cos(k pi / n).
        let l2 = 2.0 - 2.0 * (std::f64::consts::PI / n as f64).cos();
        assert!((p.algebraic_connectivity().unwrap() - l2).abs() < 1e-12);
        let r = Graph::ring(10, 2).unwrap();
        assert!(r.degrees().iter().all(|&d| d == 4.0));
        // Cycle C_n: lambda_max = 4 for even n.
        let c = Graph::ring(8, 1).unwrap();
        assert!((c.lambda_max().unwrap() - 4.0).abs() < 1e-12);
        let s = Graph::star(5).unwrap();
        assert!((s.lambda_max().unwrap() - 5.0).abs() < 1e-12);
        assert!((s.algebraic_connectivity().unwrap() - 1.0).abs() < 1e-12);
        let rr = Graph::random_regular(50, 3, 1).unwrap();
        assert!(rr.degrees().iter().all(|&d| d == 3.0));
        let ws = Graph::watts_strogatz(30, 2, 0.3, 4).unwrap();
        assert_eq!(ws.num_edges(), 60);
        assert!(Graph::ring(4, 2).is_err());
        assert!(Graph::random_regular(5, 3, 0).is_err());
    }

    #[test]
    fn generators_are_reproducible() {
        let a = Graph::erdos_renyi(40, 0.1, 9).unwrap();
        assert_eq!(a, Graph::erdos_renyi(40, 0.1, 9).unwrap());
        assert_ne!(a, Graph::erdos_renyi(40, 0.1, 10).unwrap());
        assert_eq!(
            Graph::random_regular(100, 6, 3).unwrap(),
            Graph::random_regular(100, 6, 3).unwrap()
        );
    }

    #[test]
    fn iterative_left_null_vector_matches_the_dense_one() {
        let g = paper_directed();
        let dense = g.left_null_vector().unwrap();
        let it = g.left_null_vector_iterative(1e-15, 100_000).unwrap();
        for (a, b) in dense.iter().zip(&it) {
            assert!((a - b).abs() < 1e-12, "{dense:?} vs {it:?}");
        }
        // A larger random strongly connected digraph: a directed ring plus chords.
        let mut draw = Draw::new(3);
        let n = 300;
        let mut edges: Vec<(usize, usize, f64)> = (0..n).map(|i| (i, (i + 1) % n, 1.0)).collect();
        for _ in 0..600 {
            let (i, j) = (draw.below(n), draw.below(n));
            if i != j && !edges.iter().any(|e| (e.0, e.1) == (i, j)) {
                edges.push((i, j, 0.5 + draw.uniform()));
            }
        }
        let g = Graph::from_edges(n, &edges, true).unwrap();
        let dense = g.left_null_vector().unwrap();
        let it = g.left_null_vector_iterative(1e-15, 100_000).unwrap();
        let err = dense
            .iter()
            .zip(&it)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-12, "max difference {err:e}");
    }

    #[test]
    fn connectivity() {
        let g = Graph::from_edges(4, &[(0, 1, 1.0), (2, 3, 1.0)], false).unwrap();
        assert!(!g.is_connected());
        let d = Graph::from_edges(3, &[(0, 1, 1.0), (1, 2, 1.0)], true).unwrap();
        assert!(d.is_connected());
        assert!(!d.is_strongly_connected());
        assert!(d.left_null_vector().is_err());
    }
}
