//! Weighted graphs in CSR form: builders, seeded generators, connectivity and
//! spectra.
//!
//! Edge convention (see `docs/theory.md`): an edge `(i, j, w)` means **agent `i`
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
use crate::interrupt::Poll;
use crate::limits;
use crate::rng::{self, Draw};
use crate::spectra;

/// Largest `n` for which the dense Laplacian and the full spectrum are
/// computed (the partial spectra and the left null vector go sparse from
/// [`spectra::SPARSE_FROM`] agents on).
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

/// The largest multiple of a degree that the bounds built on it take: the
/// Laplacian's spectral radius `2 d_max`, a double integrator's Lipschitz
/// bound `4 d_max`, with room for their safety factors. A graph whose
/// degree times this overflows has no finite time scale.
pub const DEGREE_HEADROOM: f64 = 8.0;

/// Marks in `seen` every node reachable from `start` (itself included)
/// along the rows of `adj` (`i -> j` where row `i` stores `j`), breadth
/// first; nodes already marked are not entered again, so one `seen` can
/// serve several searches.
pub(crate) fn mark_reachable(adj: &CsrMatrix<f64>, start: usize, seen: &mut [bool]) {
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
}

fn check_weight(i: usize, j: usize, weight: f64) -> Result<()> {
    if weight.is_finite() && weight > 0.0 {
        Ok(())
    } else {
        Err(Error::BadWeight { i, j, weight })
    }
}

/// Bytes of a graph's CSR storage with `n` agents and `nnz` stored entries:
/// row offsets (`n + 1`), column indices and values (`nnz` each) and degrees
/// (`n`). Saturates, so that an impossible size fails the budget check.
fn csr_bytes(n: usize, nnz: usize) -> usize {
    limits::bytes::<usize>(n.saturating_add(1))
        .saturating_add(limits::bytes::<usize>(nnz))
        .saturating_add(limits::bytes::<f64>(nnz))
        .saturating_add(limits::bytes::<f64>(n))
}

/// `a * b`, or a [`crate::ode::Error::BadParameter`] naming `name` when it overflows.
fn mul(name: &'static str, value: usize, a: usize, b: usize) -> Result<usize> {
    a.checked_mul(b).ok_or_else(|| {
        Error::Ode(crate::ode::Error::BadParameter {
            name,
            value: value.to_string(),
            why: format!("the graph would have more than {} entries", usize::MAX),
        })
    })
}

/// `n(n - 1) / 2`, the number of agent pairs, checked.
fn pairs_of(n: usize) -> Result<usize> {
    Ok(mul("n", n, n, n.saturating_sub(1))? / 2)
}

/// Checks `n >= 3`, `1 <= k` and `2k < n` for a ring of `n` agents with `k`
/// neighbours per side.
fn check_ring(n: usize, k: usize) -> Result<()> {
    if n < 3 {
        return Err(Error::Ode(crate::ode::Error::BadParameter {
            name: "n",
            value: n.to_string(),
            why: "a ring needs at least 3 agents".into(),
        }));
    }
    if k == 0 || k > (n - 1) / 2 {
        return Err(Error::Ode(crate::ode::Error::BadParameter {
            name: "k",
            value: k.to_string(),
            why: format!("a ring of {n} agents needs 1 <= k and 2k < n"),
        }));
    }
    Ok(())
}

fn check_probability(name: &'static str, p: f64) -> Result<()> {
    if (0.0..=1.0).contains(&p) {
        Ok(())
    } else {
        Err(Error::Ode(crate::ode::Error::BadParameter {
            name,
            value: p.to_string(),
            why: "a probability must lie in [0, 1]".into(),
        }))
    }
}

/// Up to this many agent pairs, [`Graph::erdos_renyi`] draws one uniform per
/// pair, in order, which fixes the small seeded graphs that results are
/// quoted for (the paper's Section 6.1 graph among them); above, it skips
/// geometrically. 2^20 draws take a few milliseconds.
pub const ER_PAIRWISE_LIMIT: usize = 1 << 20;

/// Attempts of the pairing model in [`Graph::random_regular`] before it
/// gives up (a bound not reached in tests: every feasible `(n, d)` up to
/// `n = 40` succeeds within the first few).
pub const REGULAR_ATTEMPTS: usize = 50;

/// Attempts of [`Graph::random_regular`] that restart when stuck; later
/// ones place their last stubs by switching.
const REGULAR_PLAIN_ATTEMPTS: usize = 3;

/// Random edges tried for one switch in [`Graph::random_regular`].
const SWITCH_TRIES: usize = 1000;

/// Re-pairing rounds within one attempt of [`Graph::random_regular`]: the
/// leftover stubs shrink geometrically, so an attempt still short of a graph
/// after this many rounds is abandoned.
const REGULAR_ROUNDS: usize = 200;

/// Rejection draws for a rewired endpoint in [`Graph::watts_strogatz`] before
/// it picks uniformly among the remaining agents by a scan.
const REWIRE_TRIES: usize = 64;

impl Graph {
    /// Builds a graph from `(i, j, w)` triples (agent `i` listens to `j`).
    ///
    /// Memory: about `32` bytes per stored entry (`2` per undirected edge)
    /// beyond the final graph, checked against the budget first.
    ///
    /// # Errors
    /// An empty graph, an endpoint out of range, a self-loop, an edge given
    /// twice (for undirected graphs `(i, j)` and `(j, i)` are the same edge),
    /// a weight that is not positive and finite (the first bad edge in the
    /// list is reported), or a size beyond the memory budget.
    pub fn from_edges(n: usize, edges: &[(usize, usize, f64)], directed: bool) -> Result<Self> {
        if n == 0 {
            return Err(Error::EmptyGraph);
        }
        let nnz = edges.len().saturating_mul(if directed { 1 } else { 2 });
        // The final arrays plus the (column, edge) entries and a cursor per row.
        let peak = csr_bytes(n, nnz)
            .saturating_add(limits::bytes::<(usize, usize)>(nnz))
            .saturating_add(limits::bytes::<usize>(n));
        limits::check(if nnz > n { "edges" } else { "n" }, peak)?;
        let mut poll = Poll::new();
        let mut offsets = limits::vec_of("n", n + 1, 0usize)?;
        for (k, &(i, j, w)) in edges.iter().enumerate() {
            poll.check("building a graph")?;
            // A weight that is no number is named as such, on the diagonal too.
            let bad = if i >= n || j >= n {
                Some(Error::EdgeOutOfRange { i, j, n })
            } else if i == j && w.is_finite() {
                Some(Error::SelfLoop { i })
            } else {
                check_weight(i, j, w).err()
            };
            if let Some(e) = bad {
                // A duplicate among the earlier edges is reported first.
                Self::from_edges(n, &edges[..k], directed)?;
                return Err(e);
            }
            offsets[i + 1] += 1;
            if !directed {
                offsets[j + 1] += 1;
            }
        }
        for r in 0..n {
            offsets[r + 1] += offsets[r];
        }
        let mut next = limits::with_capacity("n", n)?;
        next.extend_from_slice(&offsets[..n]);
        // (column, index of the edge) per stored entry, grouped by row.
        let mut entries = limits::vec_of("edges", nnz, (0usize, 0usize))?;
        for (k, &(i, j, _)) in edges.iter().enumerate() {
            entries[next[i]] = (j, k);
            next[i] += 1;
            if !directed {
                entries[next[j]] = (i, k);
                next[j] += 1;
            }
        }
        drop(next);
        // Sorted by (column, edge), equal columns are adjacent, the earlier
        // edge first; the duplicate reported is the first one in the list.
        let mut duplicate: Option<usize> = None;
        for r in 0..n {
            poll.check("building a graph")?;
            let row = &mut entries[offsets[r]..offsets[r + 1]];
            row.sort_unstable();
            for w in row.windows(2) {
                if w[0].0 == w[1].0 {
                    duplicate = Some(duplicate.map_or(w[1].1, |d| d.min(w[1].1)));
                }
            }
        }
        if let Some(k) = duplicate {
            let (i, j, _) = edges[k];
            return Err(Error::DuplicateEdge { i, j });
        }
        let mut cols = limits::with_capacity("edges", nnz)?;
        cols.extend(entries.iter().map(|e| e.0));
        let mut vals = limits::with_capacity("edges", nnz)?;
        vals.extend(entries.iter().map(|e| edges[e.1].2));
        drop(entries);
        Self::assemble(n, directed, offsets, cols, vals)
    }

    /// The graph from checked CSR arrays (rows sorted, no duplicates, no
    /// self-loops, weights positive); computes the degrees, and refuses any
    /// whose bounds overflow ([`Error::DegreeOverflow`], [`DEGREE_HEADROOM`]).
    fn assemble(
        n: usize,
        directed: bool,
        offsets: Vec<usize>,
        cols: Vec<usize>,
        vals: Vec<f64>,
    ) -> Result<Self> {
        let mut degrees = limits::with_capacity("n", n)?;
        degrees.extend(
            offsets
                .windows(2)
                .map(|w| vals[w[0]..w[1]].iter().sum::<f64>()),
        );
        if let Some((i, &degree)) = degrees
            .iter()
            .enumerate()
            .find(|(_, &d)| !(DEGREE_HEADROOM * d).is_finite())
        {
            return Err(Error::DegreeOverflow { i, degree });
        }
        let adjacency = CsrMatrix::try_from_csr_data(n, n, offsets, cols, vals)
            .map_err(|e| Error::Ode(crate::ode::Error::BadShape(e.to_string())))?;
        Ok(Graph {
            directed,
            adjacency,
            degrees,
        })
    }

    /// An undirected unit-weight graph from `m` pairs that are known to be
    /// in range, distinct and loop-free. `pairs` is called twice (count,
    /// then fill), so no edge list is held beside the final arrays; `what`
    /// names the argument the size follows from.
    fn from_unique_pairs<I: Iterator<Item = (usize, usize)>>(
        n: usize,
        m: usize,
        what: &'static str,
        pairs: impl Fn() -> I,
    ) -> Result<Self> {
        if n == 0 {
            return Err(Error::EmptyGraph);
        }
        let nnz = m.saturating_mul(2);
        limits::check(
            what,
            csr_bytes(n, nnz).saturating_add(limits::bytes::<usize>(n)),
        )?;
        let mut poll = Poll::new();
        let mut offsets = limits::vec_of(what, n + 1, 0usize)?;
        for (i, j) in pairs() {
            poll.check("building a graph")?;
            offsets[i + 1] += 1;
            offsets[j + 1] += 1;
        }
        for r in 0..n {
            offsets[r + 1] += offsets[r];
        }
        let nnz = offsets[n];
        let mut next = limits::with_capacity(what, n)?;
        next.extend_from_slice(&offsets[..n]);
        let mut cols = limits::vec_of(what, nnz, 0usize)?;
        for (i, j) in pairs() {
            poll.check("building a graph")?;
            cols[next[i]] = j;
            next[i] += 1;
            cols[next[j]] = i;
            next[j] += 1;
        }
        drop(next);
        for r in 0..n {
            poll.check("building a graph")?;
            cols[offsets[r]..offsets[r + 1]].sort_unstable();
        }
        let vals = limits::vec_of(what, nnz, 1.0)?;
        Self::assemble(n, false, offsets, cols, vals)
    }

    /// The complement of an undirected unit-weight graph.
    fn complement(&self, what: &'static str) -> Result<Self> {
        let n = self.n();
        let nnz = mul(what, n, n, n - 1)? - self.adjacency.nnz();
        limits::check(what, csr_bytes(n, nnz))?;
        let mut poll = Poll::new();
        let mut offsets = limits::with_capacity(what, n + 1)?;
        let mut cols = limits::with_capacity(what, nnz)?;
        offsets.push(0);
        for i in 0..n {
            poll.check("building a graph")?;
            let row = self.adjacency.row(i);
            let mut row = row.col_indices().iter().peekable();
            for j in 0..n {
                if row.peek() == Some(&&j) {
                    row.next();
                } else if j != i {
                    cols.push(j);
                }
            }
            offsets.push(cols.len());
        }
        let vals = limits::vec_of(what, cols.len(), 1.0)?;
        Self::assemble(n, false, offsets, cols, vals)
    }

    /// Builds a graph from a dense adjacency `a[(i, j)] = a_ij` (zeros are no edge).
    ///
    /// # Errors
    /// A non-square or empty matrix, a negative or non-finite entry, a
    /// non-zero diagonal, or (undirected) an asymmetric matrix.
    pub fn from_dense(a: &DMatrix<f64>, directed: bool) -> Result<Self> {
        let n = a.nrows();
        if a.ncols() != n {
            return Err(Error::Ode(crate::ode::Error::BadShape(format!(
                "adjacency is {}x{}, it must be square",
                a.nrows(),
                a.ncols()
            ))));
        }
        let mut poll = Poll::new();
        let mut nonzero = 0usize;
        for i in 0..n {
            poll.check("reading an adjacency")?;
            nonzero += (0..n).filter(|&j| a[(i, j)] != 0.0).count();
        }
        let mut entries = limits::with_capacity("a", nonzero)?;
        for i in 0..n {
            poll.check("reading an adjacency")?;
            entries.extend(
                (0..n)
                    .filter(|&j| a[(i, j)] != 0.0)
                    .map(|j| (i, j, a[(i, j)])),
            );
        }
        Self::from_entries(n, &entries, directed)
    }

    /// From the non-zero entries `(i, j, a_ij)` of an adjacency in row-major
    /// order: directed as they are, undirected once checked symmetric.
    fn from_entries(n: usize, entries: &[(usize, usize, f64)], directed: bool) -> Result<Self> {
        let g = Self::from_edges(n, entries, true)?;
        if directed {
            return Ok(g);
        }
        let a = &g.adjacency;
        let mut poll = Poll::new();
        for (i, j, &w) in a.triplet_iter() {
            poll.check("reading an adjacency")?;
            let row = a.row(j);
            let back = row
                .col_indices()
                .binary_search(&i)
                .map_or(0.0, |k| row.values()[k]);
            if back != w {
                return Err(Error::NotSymmetric {
                    i,
                    j,
                    a_ij: w,
                    a_ji: back,
                });
            }
        }
        Ok(Graph {
            directed: false,
            ..g
        })
    }

    /// Builds a graph from CSR arrays of the adjacency (row `i` lists whom
    /// agent `i` listens to); explicit zeros are no edge.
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
        if Some(row_offsets.len()) != n.checked_add(1) {
            return Err(Error::Ode(crate::ode::Error::BadShape(format!(
                "row_offsets has length {}, expected n + 1 = {}",
                row_offsets.len(),
                n.saturating_add(1)
            ))));
        }
        if col_indices.len() != values.len() {
            return Err(Error::Ode(crate::ode::Error::BadShape(format!(
                "col_indices has {} entries but values has {}",
                col_indices.len(),
                values.len()
            ))));
        }
        if row_offsets[0] != 0
            || row_offsets.windows(2).any(|w| w[0] > w[1])
            || row_offsets[n] != col_indices.len()
        {
            return Err(Error::Ode(crate::ode::Error::BadShape(
                "row_offsets must start at 0, never decrease and end at nnz".into(),
            )));
        }
        let nonzero = values.iter().filter(|&&v| v != 0.0).count();
        let mut entries = limits::with_capacity("a", nonzero)?;
        let mut poll = Poll::new();
        for i in 0..n {
            poll.check("reading an adjacency")?;
            for k in row_offsets[i]..row_offsets[i + 1] {
                let j = col_indices[k];
                if j >= n {
                    return Err(Error::EdgeOutOfRange { i, j, n });
                }
                if values[k] != 0.0 {
                    entries.push((i, j, values[k]));
                }
            }
        }
        Self::from_entries(n, &entries, directed)
    }

    // ----- generators -------------------------------------------------------

    /// The complete graph `K_n`, unit weights.
    ///
    /// # Errors
    /// `n = 0`, or a graph beyond the memory budget (`K_n` holds `n(n-1)`
    /// entries of 16 bytes).
    pub fn complete(n: usize) -> Result<Self> {
        let m = pairs_of(n)?;
        Self::from_unique_pairs(n, m, "n", || {
            (0..n).flat_map(move |i| (i + 1..n).map(move |j| (i, j)))
        })
    }

    /// The path `0 - 1 - ... - (n-1)`, unit weights.
    ///
    /// # Errors
    /// `n = 0`, or a graph beyond the memory budget.
    pub fn path(n: usize) -> Result<Self> {
        Self::from_unique_pairs(n, n.saturating_sub(1), "n", || (1..n).map(|i| (i - 1, i)))
    }

    /// The ring where each agent is joined to its `k` nearest neighbours on
    /// each side, unit weights.
    ///
    /// # Errors
    /// `k = 0` or `2k >= n` (the neighbourhoods would overlap), or a graph
    /// beyond the memory budget (`2nk` entries).
    pub fn ring(n: usize, k: usize) -> Result<Self> {
        check_ring(n, k)?;
        let m = mul("k", k, n, k)?;
        // Its size follows from both: the budget names the product.
        Self::from_unique_pairs(n, m, "n * k", || {
            (0..n).flat_map(move |i| (1..=k).map(move |d| (i, (i + d) % n)))
        })
    }

    /// The rectangular lattice with `shape[0] x shape[1] x ...` agents, each
    /// joined to its neighbours one step along each axis (no wrap-around),
    /// unit weights. Agent `(i_0, i_1, ...)` has index
    /// `i_0 * shape[1] * shape[2] ... + i_1 * shape[2] ... + ...` (row-major,
    /// as numpy's `ravel`).
    ///
    /// ```
    /// # use satcons_core::graph::Graph;
    /// let g = Graph::grid(&[3, 4]).unwrap();
    /// assert_eq!((g.n(), g.num_edges()), (12, 2 * 4 + 3 * 3));
    /// ```
    ///
    /// # Errors
    /// An empty shape, a zero side, or a graph beyond the memory budget.
    pub fn grid(shape: &[usize]) -> Result<Self> {
        let bad = |why: &str| {
            Error::Ode(crate::ode::Error::BadParameter {
                name: "shape",
                value: format!("{shape:?}"),
                why: why.into(),
            })
        };
        if shape.is_empty() || shape.contains(&0) {
            return Err(bad(
                "a grid needs at least one axis, and every side at least 1",
            ));
        }
        let too_big = || bad("the grid would have more agents than an index can hold");
        let n = shape
            .iter()
            .try_fold(1usize, |a, &s| a.checked_mul(s))
            .ok_or_else(too_big)?;
        // Stride of each axis in the row-major index.
        let strides: Vec<usize> = (0..shape.len())
            .map(|d| shape[d + 1..].iter().product())
            .collect();
        let m = shape
            .iter()
            .try_fold(0usize, |a, &s| a.checked_add(n / s * (s - 1)))
            .ok_or_else(too_big)?;
        Self::from_unique_pairs(n, m, "shape", || {
            let (shape, strides) = (shape, &strides);
            (0..n).flat_map(move |i| {
                (0..shape.len())
                    .filter(move |&d| (i / strides[d]) % shape[d] + 1 < shape[d])
                    .map(move |d| (i, i + strides[d]))
            })
        })
    }

    /// The star of networkx's `star_graph(n)`: `n + 1` agents, the hub `0`
    /// joined to the leaves `1..=n`, unit weights.
    ///
    /// ```
    /// # use satcons_core::graph::Graph;
    /// let g = Graph::star(6).unwrap();
    /// assert_eq!((g.n(), g.num_edges()), (7, 6));
    /// ```
    ///
    /// # Errors
    /// A graph beyond the memory budget.
    pub fn star(n: usize) -> Result<Self> {
        let agents = n.checked_add(1).ok_or_else(|| {
            Error::Ode(crate::ode::Error::BadParameter {
                name: "n",
                value: n.to_string(),
                why: "a star of n leaves has n + 1 agents, more than an index can hold".into(),
            })
        })?;
        Self::from_unique_pairs(agents, n, "n", || (1..agents).map(|i| (0, i)))
    }

    /// Erdős–Rényi `G(n, p)`: each of the `n(n-1)/2` pairs is an edge with
    /// probability `p`, drawn from `seed`.
    ///
    /// Up to [`ER_PAIRWISE_LIMIT`] pairs, one uniform is drawn per pair in
    /// the order `(0, 1), (0, 2), ..., (1, 2), ...`. Above, the gaps between
    /// edges are drawn as geometric variables (Batagelj and Brandes,
    /// *Efficient generation of large random networks*, Phys. Rev. E 71,
    /// 2005), one uniform per edge, in `O(n + m)` time. Both give the same
    /// graph on every platform.
    ///
    /// # Errors
    /// `n = 0`, `p` outside `[0, 1]`, or an expected size beyond the memory
    /// budget.
    pub fn erdos_renyi(n: usize, p: f64, seed: u64) -> Result<Self> {
        check_probability("p", p)?;
        if n == 0 {
            return Err(Error::EmptyGraph);
        }
        let total = pairs_of(n)?;
        // Room for the expected count plus six standard deviations.
        let mean = p * total as f64;
        let room = mean + 6.0 * (mean * (1.0 - p)).sqrt() + 64.0;
        let room = if room < total as f64 {
            room as usize
        } else {
            total
        };
        let peak = limits::bytes::<(usize, usize)>(room)
            .saturating_add(csr_bytes(n, room.saturating_mul(2)))
            .saturating_add(limits::bytes::<usize>(n));
        limits::check("n", peak)?;
        let mut pairs: Vec<(usize, usize)> = limits::with_capacity("n", room)?;
        let mut draw = Draw::new(seed);
        let mut poll = Poll::new();
        if total <= ER_PAIRWISE_LIMIT {
            for i in 0..n {
                for j in i + 1..n {
                    if draw.uniform() < p {
                        pairs.push((i, j));
                    }
                }
            }
        } else if p > 0.0 {
            let log_q = rng::ln_1p(-p);
            // The next candidate pair is (w, v), w < v: pairs ordered by v, then w.
            let (mut v, mut w) = (1usize, 0usize);
            loop {
                poll.check("erdos_renyi")?;
                let skip = draw.geometric(log_q);
                if skip >= total as f64 {
                    break;
                }
                // skip < total and w < n, so this does not overflow.
                w += skip as usize;
                while v < n && w >= v {
                    w -= v;
                    v += 1;
                }
                if v >= n {
                    break;
                }
                if pairs.len() == pairs.capacity() {
                    let more = pairs.len() / 2 + 1;
                    limits::try_reserve("n", &mut pairs, more)?;
                }
                pairs.push((w, v));
                w += 1;
            }
        }
        Self::from_unique_pairs(n, pairs.len(), "n", || pairs.iter().copied())
    }

    /// A random simple `d`-regular graph: the pairing model with the
    /// Steger–Wormald repair step (stubs that would make a loop or a double
    /// edge are re-paired), which is uniform in the limit for sparse
    /// degrees. An attempt that gets stuck restarts; after three such, the
    /// stubs an attempt cannot pair are placed by switchings (an edge
    /// `(c, e)` becomes `(a, c)`, `(b, e)`), which bounds the time for
    /// dense degrees at a small cost in uniformity.
    ///
    /// For `2d > n - 1` it draws the `(n - 1 - d)`-regular complement (the
    /// complement of a uniform draw is uniform), so that dense degrees cost
    /// no more than sparse ones. At most [`REGULAR_ATTEMPTS`] attempts, each
    /// of at most 200 re-pairing rounds and 1000 tries per switch.
    ///
    /// The degree comes first, as in networkx's `random_regular_graph(d, n)`.
    ///
    /// ```
    /// # use satcons_core::graph::Graph;
    /// let g = Graph::random_regular(3, 10, 2).unwrap();
    /// assert_eq!((g.n(), g.num_edges()), (10, 15));
    /// ```
    ///
    /// # Errors
    /// `d >= n` or `n d` odd (the message shows the call in the other order
    /// when that one is feasible); a graph beyond the memory budget; no graph
    /// in [`REGULAR_ATTEMPTS`] attempts (not seen for any feasible `(d, n)`).
    pub fn random_regular(d: usize, n: usize, seed: u64) -> Result<Self> {
        let nd = n.checked_mul(d);
        if d >= n || nd.is_none_or(|nd| nd % 2 == 1) {
            let mut why = format!("a {d}-regular graph on {n} agents needs d < n and n*d even");
            if n < d && nd.is_some_and(|nd| nd % 2 == 0) {
                why.push_str(&format!(
                    "; the degree comes first, as in networkx's random_regular_graph(d, n): \
                     for {d} agents of degree {n}, write random_regular({n}, {d})"
                ));
            }
            return Err(Error::Ode(crate::ode::Error::BadParameter {
                name: "d",
                value: d.to_string(),
                why,
            }));
        }
        let nd = nd.unwrap_or(0);
        let dense = d > (n - 1) / 2;
        let drawn = if dense { n - 1 - d } else { d };
        let nd_drawn = n * drawn;
        // The pairing holds the stubs (8 bytes each), a hash set of the edges
        // so far (about 40 bytes per edge) and their list (16); then the graph.
        let mut peak = limits::bytes::<usize>(nd_drawn)
            .saturating_add(nd_drawn.saturating_mul(28))
            .saturating_add(csr_bytes(n, nd_drawn));
        if dense {
            peak = peak.max(csr_bytes(n, nd_drawn).saturating_add(csr_bytes(n, nd)));
        }
        limits::check("n", peak)?;
        let mut draw = Draw::new(seed);
        let mut poll = Poll::new();
        for attempt in 0..REGULAR_ATTEMPTS {
            let switch = attempt >= REGULAR_PLAIN_ATTEMPTS;
            if let Some(pairs) = try_regular(n, drawn, switch, &mut draw, &mut poll)? {
                let g = Self::from_unique_pairs(n, pairs.len(), "n", || pairs.iter().copied())?;
                return if dense { g.complement("n") } else { Ok(g) };
            }
        }
        Err(Error::Ode(crate::ode::Error::BadParameter {
            name: "d",
            value: d.to_string(),
            why: format!(
                "no simple regular graph found in {REGULAR_ATTEMPTS} attempts; try another seed"
            ),
        }))
    }

    /// Watts–Strogatz small world, as networkx's `watts_strogatz_graph(n, k,
    /// p)`: a ring where each agent is joined to its `k` nearest neighbours
    /// (`k / 2` on each side, so [`Graph::ring`]`(n, k / 2)`), whose edges
    /// `(i, i+d)` are each rewired with probability `p` to `(i, w)`, `w`
    /// uniform among agents not yet joined to `i`.
    ///
    /// Each rewiring draws at most 64 candidates, then picks among the
    /// remaining agents by a scan (the same distribution).
    ///
    /// ```
    /// # use satcons_core::graph::Graph;
    /// let g = Graph::watts_strogatz(20, 2, 0.1, 3).unwrap();
    /// assert_eq!(g.num_edges(), 20);
    /// ```
    ///
    /// # Errors
    /// `n < 3`; `k` odd (networkx would round it down), `k = 0` or `k >= n`;
    /// `p` outside `[0, 1]`.
    pub fn watts_strogatz(n: usize, k: usize, p: f64, seed: u64) -> Result<Self> {
        if k % 2 == 1 || k == 0 || k >= n {
            let why = if k % 2 == 1 {
                format!(
                    "k counts the neighbours on both sides, k / 2 on each, so it must be even \
                     (networkx's watts_strogatz_graph rounds it down to {})",
                    k - 1
                )
            } else {
                format!("a ring of {n} agents needs 2 <= k < n")
            };
            return Err(Error::Ode(crate::ode::Error::BadParameter {
                name: "k",
                value: k.to_string(),
                why,
            }));
        }
        let beta = p;
        let k = k / 2;
        check_ring(n, k)?;
        check_probability("p", beta)?;
        let m = mul("k", k, n, k)?;
        // One B-tree entry per endpoint (about 48 bytes with the nodes'
        // slack) and a set per agent, then the pairs and the graph.
        let peak = m
            .saturating_mul(2 * 48)
            .saturating_add(n.saturating_mul(24))
            .saturating_add(limits::bytes::<(usize, usize)>(m))
            .saturating_add(csr_bytes(n, m.saturating_mul(2)));
        limits::check("n * k", peak)?;
        let mut poll = Poll::new();
        let mut nb: Vec<BTreeSet<usize>> = limits::vec_of("n", n, BTreeSet::new())?;
        for i in 0..n {
            poll.check("watts_strogatz")?;
            for d in 1..=k {
                nb[i].insert((i + d) % n);
                nb[(i + d) % n].insert(i);
            }
        }
        let mut draw = Draw::new(seed);
        for d in 1..=k {
            for i in 0..n {
                poll.check("watts_strogatz")?;
                let j = (i + d) % n;
                if draw.uniform() < beta && nb[i].len() < n - 1 {
                    let joinable = |w: usize| w != i && !nb[i].contains(&w);
                    let mut pick = None;
                    for _ in 0..REWIRE_TRIES {
                        let w = draw.below(n);
                        if joinable(w) {
                            pick = Some(w);
                            break;
                        }
                    }
                    let w = match pick {
                        Some(w) => w,
                        None => {
                            // nb[i] has fewer than n - 1 members, so `free >= 1`.
                            let r = draw.below(n - 1 - nb[i].len());
                            (0..n).filter(|&w| joinable(w)).nth(r).unwrap_or(j)
                        }
                    };
                    nb[i].remove(&j);
                    nb[j].remove(&i);
                    nb[i].insert(w);
                    nb[w].insert(i);
                }
            }
        }
        let mut pairs = limits::with_capacity("n * k", m)?;
        for (i, set) in nb.iter().enumerate() {
            poll.check("watts_strogatz")?;
            pairs.extend(set.range(i + 1..).map(|&j| (i, j)));
        }
        drop(nb);
        Self::from_unique_pairs(n, pairs.len(), "n * k", || pairs.iter().copied())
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
        mark_reachable(&adj, start, &mut seen);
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

    /// Eigenvalues of the Laplacian of an undirected graph, ascending (the
    /// whole spectrum, so dense).
    ///
    /// # Errors
    /// A directed graph, or `n` above [`DENSE_LIMIT`].
    pub fn laplacian_spectrum(&self) -> Result<Vec<f64>> {
        self.check_undirected("the Laplacian spectrum")?;
        self.check_dense("a dense Laplacian")?;
        let n = self.n();
        // Row-major; the eigensolver reads the lower triangle only.
        let mut a = limits::vec_of("n (dense Laplacian)", n * n, 0.0)?;
        for (i, j, &w) in self.adjacency.triplet_iter() {
            a[i * n + j] = -w;
        }
        for (i, &d) in self.degrees.iter().enumerate() {
            a[i * n + i] = d;
        }
        spectra::dense::symmetric_eigenvalues(&mut a, n)
    }

    fn check_undirected(&self, what: &str) -> Result<()> {
        if self.directed {
            return Err(Error::Ode(crate::ode::Error::NotApplicable(format!(
                "{what} is computed for undirected graphs only"
            ))));
        }
        Ok(())
    }

    /// The `k` smallest Laplacian eigenvalues of an undirected graph,
    /// ascending: dense below [`spectra::SPARSE_FROM`] agents, sparse
    /// (shift-invert Lanczos, see [`spectra`]) above. A graph of `c`
    /// components has `c` zeros first.
    ///
    /// # Errors
    /// A directed graph, `k` not in `1..=n`, or an iteration that does not
    /// converge.
    pub fn smallest_eigenvalues(&self, k: usize) -> Result<Vec<f64>> {
        self.check_undirected("the Laplacian spectrum")?;
        if k == 0 || k > self.n() {
            return Err(Error::Ode(crate::ode::Error::BadParameter {
                name: "k",
                value: k.to_string(),
                why: format!("must be in 1..={} (the number of agents)", self.n()),
            }));
        }
        if self.n() < spectra::SPARSE_FROM {
            let mut ev = self.laplacian_spectrum()?;
            ev.truncate(k);
            return Ok(ev);
        }
        spectra::smallest_eigenvalues(self, k)
    }

    /// Algebraic connectivity `lambda_2` of an undirected graph (0 for `n = 1`
    /// and for a disconnected graph), dense or sparse as
    /// [`Graph::smallest_eigenvalues`].
    ///
    /// # Errors
    /// As [`Graph::smallest_eigenvalues`].
    pub fn algebraic_connectivity(&self) -> Result<f64> {
        if self.n() == 1 {
            self.check_undirected("the Laplacian spectrum")?;
            return Ok(0.0);
        }
        Ok(self.smallest_eigenvalues(2)?[1])
    }

    /// Largest Laplacian eigenvalue `lambda_max` of an undirected graph,
    /// dense below [`spectra::SPARSE_FROM`] agents, Lanczos above.
    ///
    /// # Errors
    /// A directed graph, or an iteration that does not converge.
    pub fn lambda_max(&self) -> Result<f64> {
        self.check_undirected("the Laplacian spectrum")?;
        if self.n() >= spectra::SPARSE_FROM {
            return spectra::lambda_max(self);
        }
        let ev = self.laplacian_spectrum()?;
        Ok(ev[ev.len() - 1])
    }

    /// The left null vector `p` of `L` (`p^T L = 0`, `sum p = 1`), which makes
    /// `p . x` invariant along the single-integrator flow. Uniform `1/n` for
    /// undirected connected graphs; a dense LU solve below
    /// [`spectra::SPARSE_FROM`] agents; above, a sparse LU solve, or power
    /// iteration ([`Graph::left_null_vector_iterative`]) where the LU would
    /// fill in too much (see [`spectra`]).
    ///
    /// # Errors
    /// A graph that is not (strongly) connected, or (large graphs) no
    /// method that reaches a small residual.
    pub fn left_null_vector(&self) -> Result<Vec<f64>> {
        let n = self.n();
        if !self.is_strongly_connected() {
            return Err(Error::Ode(crate::ode::Error::NotApplicable(
                "the left null vector is unique only for (strongly) connected graphs".into(),
            )));
        }
        if !self.directed {
            return Ok(vec![1.0 / n as f64; n]);
        }
        if n >= spectra::SPARSE_FROM {
            return self.left_null_vector_sparse();
        }
        // Solve L^T p = 0 with the last equation replaced by sum p = 1.
        let mut m = self.laplacian_dense()?.transpose();
        for j in 0..n {
            m[(n - 1, j)] = 1.0;
        }
        let mut b = DVector::zeros(n);
        b[n - 1] = 1.0;
        let p = m.lu().solve(&b).ok_or_else(|| {
            Error::Ode(crate::ode::Error::NotApplicable(
                "the Laplacian's null space is not one-dimensional".into(),
            ))
        })?;
        Ok(p.iter().copied().collect())
    }

    /// Sparse LU, checked by its residual; power iteration otherwise.
    fn left_null_vector_sparse(&self) -> Result<Vec<f64>> {
        let g = self.clone();
        let lu = crate::interrupt::stoppable("the left null vector", move || {
            spectra::left_null_vector_lu(&g)
        })?;
        if let Some(p) = lu {
            if spectra::left_residual(self, &p) <= 1e-9 {
                return Ok(p);
            }
        }
        // About 5e8 multiply-adds at most (a second or two), so that a slowly
        // mixing graph ends in an error instead of a hang.
        let max_iter = (500_000_000 / self.adjacency.nnz().max(1)).clamp(1000, 1_000_000);
        self.left_null_vector_iterative(1e-15, max_iter)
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
        let mut poll = Poll::new();
        for _ in 0..max_iter {
            if converged {
                break;
            }
            poll.check("the left null vector")?;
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
            return Err(Error::Ode(crate::ode::Error::NotApplicable(format!(
                "the left null vector did not converge in {max_iter} power iterations (the graph mixes too slowly)"
            ))));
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
            return Err(Error::Ode(crate::ode::Error::NotApplicable(format!(
                "the left null vector from power iteration has a relative residual of {worst:e}"
            ))));
        }
        Ok(p)
    }
}

/// One pairing attempt for [`Graph::random_regular`]: `Ok(None)` when
/// stuck, or still short of a graph after [`REGULAR_ROUNDS`] rounds.
fn try_regular(
    n: usize,
    d: usize,
    switch: bool,
    draw: &mut Draw,
    poll: &mut Poll,
) -> Result<Option<Vec<(usize, usize)>>> {
    let m = n * d / 2;
    let mut edges: HashSet<(usize, usize)> = HashSet::new();
    edges.try_reserve(m).map_err(|_| {
        Error::Ode(crate::ode::Error::MemoryBudget {
            what: "n".into(),
            bytes: m.saturating_mul(40),
            budget: limits::budget(),
        })
    })?;
    let mut order = limits::with_capacity("n", m)?;
    let mut stubs: Vec<usize> = limits::with_capacity("n", n * d)?;
    stubs.extend((0..n).flat_map(|v| std::iter::repeat_n(v, d)));
    for _round in 0..REGULAR_ROUNDS {
        if stubs.is_empty() {
            return Ok(Some(order));
        }
        draw.shuffle_or_stop(&mut stubs, || poll.check("random_regular"))?;
        let mut left: BTreeMap<usize, usize> = BTreeMap::new();
        for pair in stubs.chunks_exact(2) {
            poll.check("random_regular")?;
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
        stubs.clear();
        stubs.extend(
            left.into_iter()
                .flat_map(|(v, c)| std::iter::repeat_n(v, c)),
        );
        if !stubs.is_empty() && !repairable {
            break;
        }
    }
    if stubs.is_empty() {
        return Ok(Some(order));
    }
    if !switch {
        return Ok(None);
    }
    draw.shuffle_or_stop(&mut stubs, || poll.check("random_regular"))?;
    for pair in stubs.chunks_exact(2) {
        if !switch_in(pair[0], pair[1], &mut edges, &mut order, draw, poll)? {
            return Ok(None);
        }
    }
    Ok(Some(order))
}

/// Places the stubs of agents `a` and `b` that cannot simply be joined (the
/// same agent, or already neighbours): a random edge `(c, e)` away from
/// both, with `a - c` and `b - e` not yet edges, becomes `(a, c)` and
/// `(b, e)`, which keeps every other degree. `Ok(false)` when
/// [`SWITCH_TRIES`] random edges give no such switch.
fn switch_in(
    a: usize,
    b: usize,
    edges: &mut HashSet<(usize, usize)>,
    order: &mut Vec<(usize, usize)>,
    draw: &mut Draw,
    poll: &mut Poll,
) -> Result<bool> {
    let key = |x: usize, y: usize| (x.min(y), x.max(y));
    if a != b && edges.insert(key(a, b)) {
        order.push(key(a, b));
        return Ok(true);
    }
    if order.is_empty() {
        return Ok(false);
    }
    for _ in 0..SWITCH_TRIES {
        poll.check("random_regular")?;
        let r = draw.below(order.len());
        let (c, e) = if draw.below(2) == 0 {
            order[r]
        } else {
            (order[r].1, order[r].0)
        };
        let clear = ![a, b].contains(&c)
            && ![a, b].contains(&e)
            && !edges.contains(&key(a, c))
            && !edges.contains(&key(b, e));
        if clear {
            edges.remove(&key(c, e));
            order.swap_remove(r);
            for (x, y) in [(a, c), (b, e)] {
                edges.insert(key(x, y));
                order.push(key(x, y));
            }
            return Ok(true);
        }
    }
    Ok(false)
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
        // Each weight finite, their sum at agent 1 (times the headroom) not.
        let big = f64::MAX / DEGREE_HEADROOM;
        let e = Graph::from_edges(3, &[(1, 0, big), (1, 2, big)], false).unwrap_err();
        assert_eq!(
            e,
            Error::DegreeOverflow {
                i: 1,
                degree: 2.0 * big
            }
        );
        assert!(e.to_string().contains("agent 1"), "{e}");
        assert!(matches!(
            Graph::from_edges(2, &[(0, 1, f64::MAX / 2.0)], true),
            Err(Error::DegreeOverflow { i: 0, .. })
        ));
        let g = Graph::from_edges(2, &[(0, 1, big)], false).unwrap();
        assert!(g.lambda_max().unwrap().is_finite());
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
        // The star of 4 leaves has 5 agents: lambda_max = 5.
        let s = Graph::star(4).unwrap();
        assert_eq!(s.n(), 5);
        assert!((s.lambda_max().unwrap() - 5.0).abs() < 1e-12);
        assert!((s.algebraic_connectivity().unwrap() - 1.0).abs() < 1e-12);
        let rr = Graph::random_regular(3, 50, 1).unwrap();
        assert!(rr.degrees().iter().all(|&d| d == 3.0));
        let ws = Graph::watts_strogatz(30, 4, 0.3, 4).unwrap();
        assert_eq!(ws.num_edges(), 60);
        // networkx's k: 20 agents of 2 neighbours each have 20 edges.
        assert_eq!(
            Graph::watts_strogatz(20, 2, 0.1, 0).unwrap().num_edges(),
            20
        );
        assert_eq!(
            Graph::watts_strogatz(12, 4, 0.0, 0).unwrap(),
            Graph::ring(12, 2).unwrap()
        );
        for (n, k) in [(10, 3), (10, 0), (10, 10), (10, 12)] {
            let e = Graph::watts_strogatz(n, k, 0.1, 0).unwrap_err();
            assert!(
                matches!(
                    e,
                    Error::Ode(crate::ode::Error::BadParameter { name: "k", .. })
                ),
                "{e}"
            );
        }
        let e = Graph::watts_strogatz(10, 3, 0.1, 0).unwrap_err();
        assert!(e.to_string().contains("rounds it down to 2"), "{e}");
        assert!(Graph::ring(4, 2).is_err());
        assert!(matches!(
            Graph::from_edges(3, &[(1, 1, f64::NAN)], false),
            Err(Error::BadWeight { i: 1, j: 1, .. })
        ));
        for n in [0, 1, 2] {
            let e = Graph::ring(n, 1).unwrap_err();
            assert!(
                matches!(
                    e,
                    Error::Ode(crate::ode::Error::BadParameter { name: "n", .. })
                ),
                "{e}"
            );
        }
        assert!(Graph::random_regular(3, 5, 0).is_err());
        // networkx's order is (d, n); the other order says how to write it.
        let e = Graph::random_regular(100, 6, 0).unwrap_err();
        assert!(
            matches!(
                e,
                Error::Ode(crate::ode::Error::BadParameter { name: "d", .. })
            ),
            "{e}"
        );
        assert!(
            e.to_string().contains("write random_regular(6, 100)"),
            "{e}"
        );
    }

    #[test]
    fn generators_are_reproducible() {
        let a = Graph::erdos_renyi(40, 0.1, 9).unwrap();
        assert_eq!(a, Graph::erdos_renyi(40, 0.1, 9).unwrap());
        assert_ne!(a, Graph::erdos_renyi(40, 0.1, 10).unwrap());
        assert_eq!(
            Graph::random_regular(6, 100, 3).unwrap(),
            Graph::random_regular(6, 100, 3).unwrap()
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

    /// The memory budget's error naming `what`, whatever the machine.
    fn over_budget(r: Result<Graph>, what: &str) {
        match r {
            Err(Error::Ode(crate::ode::Error::MemoryBudget { what: w, bytes, .. })) => {
                assert_eq!(w, what);
                assert!(bytes > 1 << 40, "{bytes}");
            }
            other => panic!("expected a memory-budget error for '{what}', got {other:?}"),
        }
    }

    fn bad_parameter(r: Result<Graph>, name: &str) {
        match r {
            Err(Error::Ode(crate::ode::Error::BadParameter { name: n, .. })) => assert_eq!(n, name),
            other => panic!("expected a bad '{name}', got {other:?}"),
        }
    }

    /// A graph equal to the one rebuilt from its edges by the checking
    /// builder: simple, sorted, with consistent degrees.
    fn is_canonical(g: &Graph) -> bool {
        Graph::from_edges(g.n(), &g.edges(), g.directed()).as_ref() == Ok(g)
    }

    #[test]
    fn sizes_from_input_are_checked_before_allocating() {
        // Each of these needs more than 2^40 bytes (10^13 and more).
        over_budget(Graph::complete(10_000_000), "n");
        over_budget(Graph::path(1 << 60), "n");
        over_budget(Graph::star(1 << 60), "n");
        bad_parameter(Graph::star(usize::MAX), "n");
        over_budget(Graph::ring(10_000_000_000, 4_000_000), "n * k");
        over_budget(Graph::erdos_renyi(1_000_000_000, 1.0, 0), "n");
        over_budget(Graph::random_regular(6, 1 << 40, 0), "n");
        over_budget(Graph::random_regular((1 << 30) - 3, 1 << 30, 0), "n");
        over_budget(Graph::watts_strogatz(1 << 40, 6, 0.1, 0), "n * k");
        over_budget(Graph::from_edges(1 << 60, &[], false), "n");
        // A deserialised graph goes through the same builder.
        let huge = "n = 1000000000000000000\ndirected = false\nedges = []\n";
        let e = toml::from_str::<Graph>(huge).unwrap_err();
        assert!(e.to_string().contains("'n' would need"), "{e}");
        let bad = "n = 3\ndirected = false\nedges = [[0, 5, 1.0]]\n";
        assert!(toml::from_str::<Graph>(bad).is_err());
    }

    #[test]
    fn integer_arithmetic_on_inputs_is_checked() {
        bad_parameter(Graph::ring(3, 1 << 63), "k");
        bad_parameter(Graph::ring(usize::MAX, usize::MAX / 2), "k");
        bad_parameter(
            Graph::watts_strogatz(usize::MAX, usize::MAX - 1, 0.5, 0),
            "k",
        );
        bad_parameter(Graph::complete(usize::MAX), "n");
        bad_parameter(Graph::erdos_renyi(usize::MAX, 0.5, 0), "n");
        bad_parameter(Graph::random_regular((1 << 31) + 1, 1 << 33, 0), "d");
        bad_parameter(Graph::random_regular(usize::MAX - 1, usize::MAX, 0), "d");
        assert!(matches!(
            Graph::from_csr(usize::MAX, &[0], &[], &[], false),
            Err(Error::Ode(crate::ode::Error::BadShape(_)))
        ));
    }

    #[test]
    fn the_first_bad_edge_is_reported() {
        let e = [(0, 1, 1.0), (1, 0, 2.0), (5, 5, 1.0)];
        assert_eq!(
            Graph::from_edges(3, &e, false),
            Err(Error::DuplicateEdge { i: 1, j: 0 })
        );
        let e = [(0, 1, 1.0), (2, 2, 1.0), (1, 0, 2.0)];
        assert_eq!(
            Graph::from_edges(3, &e, false),
            Err(Error::SelfLoop { i: 2 })
        );
        let e = [(0, 1, 1.0), (1, 2, 1.0), (2, 1, 1.0), (0, 1, 1.0)];
        assert_eq!(
            Graph::from_edges(3, &e, false),
            Err(Error::DuplicateEdge { i: 2, j: 1 })
        );
    }

    #[test]
    fn the_papers_erdos_renyi_graph_is_unchanged() {
        // Section 6.1: 50 agents, p = 0.08, seed 1135 (README: lambda_2 =
        // 0.5331, lambda_50 = 12.3237).
        let g = Graph::erdos_renyi(50, 0.08, 1135).unwrap();
        assert_eq!(g.num_edges(), 98);
        let ev = g.laplacian_spectrum().unwrap();
        assert!((ev[1] - 0.533146).abs() < 1e-6, "{}", ev[1]);
        assert!((ev[49] - 12.323705).abs() < 1e-6, "{}", ev[49]);
        assert!(is_canonical(&g));
    }

    #[test]
    fn erdos_renyi_by_skipping_has_the_right_law() {
        // Just above the pairwise limit: simple, reproducible, the right count.
        let n = 1500;
        assert!(n * (n - 1) / 2 > ER_PAIRWISE_LIMIT);
        let g = Graph::erdos_renyi(n, 0.01, 5).unwrap();
        assert!(is_canonical(&g));
        assert_eq!(g, Graph::erdos_renyi(n, 0.01, 5).unwrap());
        assert_ne!(g, Graph::erdos_renyi(n, 0.01, 6).unwrap());
        let total = (n * (n - 1) / 2) as f64;
        let (mean, sd) = (0.01 * total, (0.01 * 0.99 * total).sqrt());
        assert!(
            (g.num_edges() as f64 - mean).abs() < 5.0 * sd,
            "{}",
            g.num_edges()
        );
        assert_eq!(Graph::erdos_renyi(n, 0.0, 1).unwrap().num_edges(), 0);
        assert_eq!(
            Graph::erdos_renyi(n, 1.0, 1).unwrap(),
            Graph::complete(n).unwrap()
        );
        // Large and sparse: cost O(n + m), where drawing every pair would
        // take 5e11 draws.
        let start = std::time::Instant::now();
        let n = 1_000_000;
        let g = Graph::erdos_renyi(n, 2e-7, 2).unwrap();
        let total = (n * (n - 1) / 2) as f64;
        let (mean, sd) = (2e-7 * total, (2e-7 * total).sqrt());
        assert!(
            (g.num_edges() as f64 - mean).abs() < 5.0 * sd,
            "{}",
            g.num_edges()
        );
        assert!(start.elapsed().as_secs() < 60, "{:?}", start.elapsed());
        // The pairs are spread evenly: about as many below the diagonal's
        // midpoint row as the law says (rows v < n/sqrt(2) hold half the pairs).
        let low = g
            .edges()
            .iter()
            .filter(|&&(_, j, _)| (j as f64) < n as f64 / 2f64.sqrt())
            .count() as f64;
        let m = g.num_edges() as f64;
        assert!(
            (low - m / 2.0).abs() < 5.0 * (m / 4.0).sqrt(),
            "{low} of {m}"
        );
    }

    #[test]
    fn random_regular_works_for_every_feasible_size() {
        for n in 1..=40 {
            for d in 0..n {
                if n * d % 2 == 1 {
                    assert!(Graph::random_regular(d, n, 0).is_err());
                    continue;
                }
                let g = Graph::random_regular(d, n, 0)
                    .unwrap_or_else(|e| panic!("n = {n}, d = {d}: {e}"));
                assert!(
                    g.degrees().iter().all(|&x| x == d as f64),
                    "n = {n}, d = {d}"
                );
                assert!(is_canonical(&g), "n = {n}, d = {d}");
            }
        }
        for (n, d) in [(1000, 998), (200, 190), (300, 160)] {
            let start = std::time::Instant::now();
            let g = Graph::random_regular(d, n, 0).unwrap();
            assert!(g.degrees().iter().all(|&x| x == d as f64));
            assert!(
                start.elapsed().as_secs() < 60,
                "({n}, {d}): {:?}",
                start.elapsed()
            );
        }
        assert_eq!(
            Graph::random_regular(38, 40, 7).unwrap(),
            Graph::random_regular(38, 40, 7).unwrap()
        );
    }

    #[test]
    fn watts_strogatz_rewires_even_when_few_agents_are_free() {
        // Degree 8 of 10 possible: rewiring often finds no free agent by
        // rejection and falls back to the scan.
        for seed in 0..30 {
            let g = Graph::watts_strogatz(11, 8, 1.0, seed).unwrap();
            assert_eq!(g.num_edges(), 44);
            assert!(is_canonical(&g));
        }
        // k = n - 1 on odd n is the complete graph: nothing to rewire.
        let g = Graph::watts_strogatz(9, 8, 1.0, 0).unwrap();
        assert_eq!(g, Graph::complete(9).unwrap());
    }

    #[test]
    fn generators_stop_when_interrupted() {
        use crate::interrupt::with_check;
        type Build = fn() -> Result<Graph>;
        let cases: [(&str, Build); 5] = [
            ("erdos_renyi", || Graph::erdos_renyi(3_000_000, 1e-6, 1)),
            ("complete", || Graph::complete(4000)),
            ("ring", || Graph::ring(3_000_000, 2)),
            ("random_regular", || Graph::random_regular(6, 300_000, 1)),
            ("watts_strogatz", || {
                Graph::watts_strogatz(1_000_000, 4, 0.1, 1)
            }),
        ];
        for (name, build) in cases {
            let start = std::time::Instant::now();
            let r = with_check(|| true, build);
            assert!(
                matches!(r, Err(Error::Ode(crate::ode::Error::Interrupted { .. }))),
                "{name}: {:?}",
                r.map(|g| g.n())
            );
            assert!(
                start.elapsed().as_secs_f64() < 20.0,
                "{name}: {:?}",
                start.elapsed()
            );
        }
    }

    #[test]
    fn grids_join_each_agent_to_its_axis_neighbours() {
        // A 1-D grid is the path.
        assert_eq!(Graph::grid(&[7]).unwrap(), Graph::path(7).unwrap());
        let g = Graph::grid(&[3, 4, 5]).unwrap();
        assert_eq!(g.n(), 60);
        assert_eq!(g.num_edges(), 2 * 4 * 5 + 3 * 3 * 5 + 3 * 4 * 4);
        // Agent (i, j, k) = 20 i + 5 j + k: neighbours differ by one step on one axis.
        let coords = |a: usize| [a / 20, (a / 5) % 4, a % 5];
        for (a, b, w) in g.edges() {
            let (ca, cb) = (coords(a), coords(b));
            let steps: usize = (0..3).map(|d| ca[d].abs_diff(cb[d])).sum();
            assert_eq!((steps, w), (1, 1.0), "edge {a}-{b}");
        }
        let corner_and_centre = [g.degrees()[0], g.degrees()[20 + 5 + 1]];
        assert_eq!(corner_and_centre, [3.0, 6.0]);
        for bad in [&[][..], &[3, 0][..]] {
            assert!(matches!(
                Graph::grid(bad),
                Err(Error::Ode(crate::ode::Error::BadParameter {
                    name: "shape",
                    ..
                }))
            ));
        }
        assert!(Graph::grid(&[usize::MAX, 3]).is_err());
    }

    #[test]
    fn generated_graphs_are_canonical() {
        for g in [
            Graph::complete(9).unwrap(),
            Graph::path(9).unwrap(),
            Graph::ring(9, 3).unwrap(),
            Graph::star(9).unwrap(),
            Graph::erdos_renyi(30, 0.3, 2).unwrap(),
            Graph::random_regular(4, 30, 2).unwrap(),
            Graph::random_regular(25, 30, 2).unwrap(),
            Graph::watts_strogatz(30, 6, 0.4, 2).unwrap(),
            Graph::path(1).unwrap(),
        ] {
            assert!(is_canonical(&g), "{g:?}");
        }
    }
}
