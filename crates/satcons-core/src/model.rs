//! The consensus models of the paper, as [`OdeSystem`]s.
//!
//! Single integrator (eq. 3): `x_i' = sum_j a_ij(t) (y_j - y_i)`, `y_i =
//! sigma_i(x_i)`. Double integrator (§5.1), state `[x, v]`: `x_i' = v_i`,
//! `v_i' = sum_j a_ij ((x_j - x_i) + (y_j - y_i))`, `y_i = sigma(v_i)`.
//!
//! The right-hand side is one pass over the CSR adjacency,
//! `dx_i = sum_j a_ij y_j - d_i y_i`, with `y` computed once per call into a
//! per-thread scratch buffer (so a model is `Sync` and allocation-free after
//! the first call on a thread).

use std::ops::Range;
use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::graph::Graph;
use crate::kernel::Kernel;
use kink_columns::{Crossing, KinkColumns, On};
use nalgebra_sparse::{CooMatrix, CscMatrix};

use crate::ode::{LinearFlow, LinearInvariant, LinearTail, OdeSystem, Rate};
use crate::saturation::Saturation;
use crate::schedule::{Schedule, WeightLaw};

mod kink_columns;
mod on_schedule;
pub mod vector;

/// `sum_ij a_ij (u_i - u_j)(z_i - z_j)` over the adjacency.
fn pair_sum(g: &Graph, u: &[f64], z: &[f64]) -> f64 {
    g.adjacency()
        .triplet_iter()
        .map(|(i, j, &w)| w * (u[i] - u[j]) * (z[i] - z[j]))
        .sum()
}

/// The kernel indexes agents with `u32`.
fn check_kernel_size(n: usize) -> Result<()> {
    if n > u32::MAX as usize {
        return Err(Error::TooLarge {
            what: "a model",
            n,
            limit: u32::MAX as usize,
        });
    }
    Ok(())
}

/// `sum_i term(i) / total`, plainly when the sum is finite (the common
/// case: the plain sum's bits), and scaled by the largest `|term|` when it
/// overflowed though every term is finite.
fn weighted_mean(n: usize, term: impl Fn(usize) -> f64, total: f64) -> f64 {
    let plain = (0..n).map(&term).sum::<f64>();
    if plain.is_finite() {
        return plain / total;
    }
    let big = (0..n).map(|i| term(i).abs()).fold(0.0, f64::max);
    if !big.is_finite() {
        return plain / total;
    }
    let scaled = (0..n).map(|i| term(i) / big).sum::<f64>();
    scaled / total * big
}

/// Who talks to whom: one graph for all time, or a schedule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Topology {
    /// A fixed graph.
    Fixed(Graph),
    /// A time-varying schedule, undirected or directed.
    Switching(Schedule),
}

impl Topology {
    /// Number of agents.
    pub fn n(&self) -> usize {
        match self {
            Topology::Fixed(g) => g.n(),
            Topology::Switching(s) => s.n(),
        }
    }

    /// Whether edges are one-way.
    pub fn directed(&self) -> bool {
        match self {
            Topology::Fixed(g) => g.directed(),
            Topology::Switching(s) => s.directed(),
        }
    }
}

/// For each agent `c`, the largest entry of column `c` of `L = D - A`: its
/// degree `d_c` (row sums of `A`) or the largest weight `a_jc` on it, which
/// on an undirected graph is at most `d_c`. A kink in agent `c`'s output
/// changes the Jacobian's column `c` by at most this (see
/// [`OdeSystem::kink_jumps`]).
fn column_jumps(g: &Graph) -> Vec<f64> {
    let mut jumps = g.degrees().to_vec();
    if g.directed() {
        for (_, j, &w) in g.adjacency().triplet_iter() {
            jumps[j] = jumps[j].max(w.abs());
        }
    }
    jumps
}

fn symmetric_kinks(sat: &Saturation, n: usize, offset: usize) -> Vec<(usize, f64)> {
    (0..n)
        .flat_map(|i| {
            sat.kinks(i)
                .into_iter()
                .flatten()
                .map(move |v| (offset + i, v))
        })
        .collect()
}

/// `[max_i lo_i, min_i hi_i]` of the agents' linear regions, if it is an
/// interval where the saturation is exactly the identity.
fn common_linear_region(sat: &Saturation, n: usize) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for i in 0..n {
        let r = sat.linear_region(i).ok()??;
        lo = lo.max(r.lo);
        hi = hi.min(r.hi);
    }
    (lo <= hi).then_some((lo, hi))
}

/// Whether a sparse Jacobian of `entries` entries can be assembled within
/// the memory budget: its triplets, then the compressed copy.
pub(crate) fn jacobian_fits(entries: usize) -> bool {
    let per_entry = 2 * (2 * std::mem::size_of::<usize>() + std::mem::size_of::<f64>());
    crate::limits::check("jacobian", entries.saturating_mul(per_entry)).is_ok()
}

/// Twice the largest weighted degree, which bounds the spectral radius of
/// a Laplacian (Gershgorin), raised by a few ulps against rounding.
fn laplacian_radius(max_degree: f64) -> f64 {
    2.0 * max_degree * (1.0 + 1e-12)
}

/// The weights of a segment as `c_e f(t)`: `(c, None)` where every law is
/// constant (`f = 1`, `c` the weights), `(c, Some(f))` where every law is
/// the sine `c_e f` for one `f` (the first edge's; the others' offsets and
/// amplitudes in the same ratio to within round-off, their frequency and
/// phase the same), `None` otherwise.
fn segment_rate(edges: &[(usize, usize, WeightLaw)]) -> Option<(Vec<f64>, Option<Rate>)> {
    if edges
        .iter()
        .all(|(_, _, law)| matches!(law, WeightLaw::Const { .. }))
    {
        return Some((edges.iter().map(|(_, _, law)| law.at(0.0)).collect(), None));
    }
    let sine = |law: &WeightLaw| match *law {
        WeightLaw::Sine {
            offset,
            amplitude,
            omega,
            phase,
        } => Some(Rate {
            offset,
            amplitude,
            omega,
            phase,
        }),
        WeightLaw::Const { .. } => None,
    };
    let first = sine(&edges.first()?.2)?;
    if !(first.offset > 0.0) {
        return None;
    }
    let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
    let mut factors = Vec::with_capacity(edges.len());
    for (_, _, law) in edges {
        let f = sine(law)?;
        let c = f.offset / first.offset;
        let same = f.omega.to_bits() == first.omega.to_bits()
            && f.phase.to_bits() == first.phase.to_bits()
            && close(f.amplitude, c * first.amplitude);
        if !same {
            return None;
        }
        factors.push(c);
    }
    Some((factors, Some(first)))
}

/// A time in `[t, end)` at which the rate is largest (a crest, where one
/// lies in it, or `t`), for [`LinearTail::rate`]; `None` where the rate is
/// 0 there.
fn rate_base(f: &Rate, t: f64, end: Option<f64>) -> Option<f64> {
    let mut base = t;
    if f.omega != 0.0 && f.amplitude != 0.0 {
        // The crest: omega s + phase = pi/2 (amplitude > 0) or 3 pi/2, mod 2 pi.
        let target = if f.amplitude > 0.0 { 0.5 } else { 1.5 } * std::f64::consts::PI;
        let period = 2.0 * std::f64::consts::PI / f.omega.abs();
        let first = (target - f.phase) / f.omega;
        let crest = first + ((t - first) / period).ceil() * period;
        if crest.is_finite() && crest >= t && end.is_none_or(|e| crest < e) && f.at(crest) > f.at(t)
        {
            base = crest;
        }
    }
    (f.at(base) > 0.0).then_some(base)
}

/// Single-integrator agents on a fixed graph or a schedule (paper eq. 3).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "SingleData", into = "SingleData")]
pub struct SingleIntegrator {
    topology: Topology,
    sat: Saturation,
    /// Weights of the linear invariant `p . x`, where one exists.
    p: Option<Vec<f64>>,
    /// The interval on which every agent's saturation is the identity
    /// (none for the smooth one, or when the agents' regions do not meet).
    linear: Option<(f64, f64)>,
    /// The right-hand-side layout of a fixed graph: a cache of a function
    /// of the graph, made by [`SingleIntegrator::new`] (which checks its
    /// size) and read through [`SingleIntegrator::layout`], which makes it
    /// from the graph if it is missing. Only the fixed-graph arms read it,
    /// so it cannot disagree with the topology.
    kernel: OnceLock<Kernel>,
    /// The index of the Jacobian's columns for kink corrections.
    kink_columns: KinkColumns,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SingleData {
    topology: Topology,
    saturation: Saturation,
}

/// The kernel is a function of the topology, made or not yet: not compared.
impl PartialEq for SingleIntegrator {
    fn eq(&self, other: &Self) -> bool {
        self.topology == other.topology && self.sat == other.sat && self.p == other.p
    }
}

impl TryFrom<SingleData> for SingleIntegrator {
    type Error = Error;
    fn try_from(d: SingleData) -> Result<Self> {
        SingleIntegrator::new(d.topology, d.saturation)
    }
}

impl From<SingleIntegrator> for SingleData {
    fn from(m: SingleIntegrator) -> Self {
        SingleData {
            topology: m.topology,
            saturation: m.sat,
        }
    }
}

impl SingleIntegrator {
    /// Builds the model.
    ///
    /// # Errors
    /// Saturation parameters that do not match the number of agents.
    pub fn new(topology: Topology, sat: Saturation) -> Result<Self> {
        let n = topology.n();
        check_kernel_size(n)?;
        sat.validate()?;
        sat.check_agents(n)?;
        let p = match &topology {
            // A directed schedule has an invariant only where every segment
            // is balanced, `1^T L(t) = 0`; then it is the plain sum.
            Topology::Switching(s) if !s.is_balanced() => None,
            Topology::Switching(_) => Some(crate::limits::vec_of("n", n, 1.0)?),
            Topology::Fixed(g) if !g.directed() => Some(crate::limits::vec_of("n", n, 1.0)?),
            Topology::Fixed(g) => g.left_null_vector().ok(),
        };
        let kernel = match &topology {
            Topology::Fixed(g) => OnceLock::from(Kernel::try_new(g)?),
            Topology::Switching(_) => OnceLock::new(),
        };
        let linear = common_linear_region(&sat, n);
        Ok(SingleIntegrator {
            topology,
            sat,
            p,
            linear,
            kernel,
            kink_columns: KinkColumns::default(),
        })
    }

    /// On a fixed graph.
    ///
    /// # Errors
    /// As [`SingleIntegrator::new`].
    pub fn fixed(g: Graph, sat: Saturation) -> Result<Self> {
        Self::new(Topology::Fixed(g), sat)
    }

    /// On a time-varying schedule.
    ///
    /// # Errors
    /// As [`SingleIntegrator::new`].
    pub fn switching(s: Schedule, sat: Saturation) -> Result<Self> {
        Self::new(Topology::Switching(s), sat)
    }

    /// The topology.
    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    /// The nonlinearity.
    pub fn saturation(&self) -> &Saturation {
        &self.sat
    }

    /// Number of agents.
    pub fn n(&self) -> usize {
        self.topology.n()
    }

    /// The right-hand-side kernel of a fixed graph (for benchmarks).
    pub fn kernel(&self) -> Option<&Kernel> {
        match &self.topology {
            Topology::Fixed(g) => Some(self.layout(g)),
            Topology::Switching(_) => None,
        }
    }

    /// The kernel of the fixed graph `g`, which is this model's.
    fn layout(&self, g: &Graph) -> &Kernel {
        self.kernel.get_or_init(|| Kernel::new(g))
    }

    /// The time discontinuities strictly inside `(t0, t1)`: a schedule's
    /// segment boundaries, none for a fixed graph.
    ///
    /// # Errors
    /// As [`Schedule::breakpoints`].
    pub fn breakpoints(&self, t0: f64, t1: f64) -> Result<Vec<f64>> {
        match &self.topology {
            Topology::Fixed(_) => Ok(Vec::new()),
            Topology::Switching(s) => s.breakpoints(t0, t1),
        }
    }

    /// The weights `p` of the invariant `p . x` (`1` for undirected graphs
    /// and balanced schedules, the left null vector for strongly connected
    /// directed graphs; none for a directed schedule that is not balanced).
    pub fn invariant_weights(&self) -> Option<&[f64]> {
        self.p.as_deref()
    }
}

impl OdeSystem for SingleIntegrator {
    fn dim(&self) -> usize {
        self.n()
    }

    /// Fixed graphs: `||x'||_inf`. Schedules: for each agent, the sum over
    /// every edge of every segment of its largest weight times the output
    /// gap across it, so no segment to come can move any agent faster.
    fn motion_bound(&self, _t: f64, x: &[f64], dx: &[f64]) -> f64 {
        let Topology::Switching(s) = &self.topology else {
            return dx.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        };
        let mut rate = vec![0.0; x.len()];
        for seg in s.segments() {
            for &(i, j, law) in &seg.edges {
                let push =
                    law.bounds().1 * (self.sat.value(j, x[j]) - self.sat.value(i, x[i])).abs();
                rate[i] += push;
                if !s.directed() {
                    rate[j] += push;
                }
            }
        }
        rate.into_iter().fold(0.0, f64::max)
    }

    /// `2 max_i d_i`: every saturation is 1-Lipschitz, and agent `i`'s
    /// right-hand side moves by at most `d_i` times its own change plus the
    /// weighted changes of its neighbours.
    fn lipschitz_bound(&self) -> Option<f64> {
        let degrees = match &self.topology {
            Topology::Fixed(g) => g.degrees(),
            Topology::Switching(s) => s.max_degree(),
        };
        Some(2.0 * degrees.iter().copied().fold(0.0, f64::max))
    }

    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        match &self.topology {
            Topology::Fixed(g) => self.layout(g).apply_saturated(&self.sat, x, dx),
            Topology::Switching(s) if s.directed() => {
                on_schedule::rows(&s.segment_at(t).edges, t, |j| self.sat.value(j, x[j]), dx)
            }
            Topology::Switching(s) => {
                dx.fill(0.0);
                for &(i, j, law) in &s.segment_at(t).edges {
                    let w = law.at(t);
                    let d = w * (self.sat.value(j, x[j]) - self.sat.value(i, x[i]));
                    dx[i] += d;
                    dx[j] -= d;
                }
            }
        }
    }

    fn next_breakpoint(&self, after: f64) -> Option<f64> {
        match &self.topology {
            Topology::Fixed(_) => None,
            Topology::Switching(s) => s.next_breakpoint(after),
        }
    }

    fn breakpoint_gap(&self, t0: f64, t1: f64) -> Option<f64> {
        match &self.topology {
            Topology::Fixed(_) => None,
            Topology::Switching(s) => s.shortest_gap(t0, t1),
        }
    }

    fn kinks(&self) -> Vec<(usize, f64)> {
        symmetric_kinks(&self.sat, self.n(), 0)
    }

    /// A clamp's slope drops from 1 to 0 at its level, which changes agent
    /// `c`'s own entry of the Jacobian by `d_c` and each neighbour's by its
    /// weight on `c`: the larger of the two, on a fixed graph or over a
    /// schedule's segments.
    fn kink_jumps(&self) -> Option<Vec<f64>> {
        Some(match &self.topology {
            Topology::Fixed(g) => column_jumps(g),
            Topology::Switching(s) => s.max_column().to_vec(),
        })
    }

    /// Column `c` of `-L diag(sigma'(x))` times the change of agent `c`'s
    /// slope: on a fixed graph (a directed one's columns from its
    /// transposed adjacency, made on first use within the memory budget),
    /// or on a schedule the active segment's column at `t`.
    fn add_kink_column(
        &self,
        t: f64,
        c: usize,
        value: f64,
        rising: bool,
        scale: f64,
        out: &mut [f64],
    ) -> bool {
        let on = match &self.topology {
            Topology::Fixed(g) => On::Graph(g),
            Topology::Switching(s) => On::Schedule(s),
        };
        let k = Crossing {
            t,
            c,
            value,
            rising,
        };
        self.kink_columns.add(on, &self.sat, 0, k, scale, out)
    }

    fn linear_invariants(&self) -> Vec<LinearInvariant> {
        match &self.p {
            Some(p) => vec![LinearInvariant {
                name: if matches!(&self.topology, Topology::Fixed(g) if g.directed()) {
                    "p . x"
                } else {
                    "sum x"
                }
                .into(),
                weights: p.clone(),
                time_weights: None,
            }],
            None => Vec::new(),
        }
    }

    /// `W = 2 sum_i p_i Phi_i(x_i)`.
    fn storage(&self, _t: f64, x: &[f64]) -> Option<f64> {
        let p = self.p.as_ref()?;
        // Undirected and switching graphs have p = 1: skip reading it.
        let p = matches!(&self.topology, Topology::Fixed(g) if g.directed()).then_some(&p[..]);
        Some(2.0 * self.sat.weighted_antiderivative_sum(p, x))
    }

    /// `-W' = sum_ij p_i a_ij (y_i - y_j)^2` (on a balanced directed
    /// schedule with `p = 1`: `1^T L(t) = 0` makes `y^T L(t) y` the
    /// quadratic form of the symmetric part of `L(t)`).
    fn dissipation(&self, t: f64, x: &[f64]) -> Option<f64> {
        let p = self.p.as_ref()?;
        let y = |i: usize| self.sat.value(i, x[i]);
        Some(match &self.topology {
            Topology::Fixed(g) => g
                .adjacency()
                .triplet_iter()
                .map(|(i, j, &w)| p[i] * w * (y(i) - y(j)).powi(2))
                .sum(),
            Topology::Switching(s) => s
                .segment_at(t)
                .edges
                .iter()
                .map(|&(i, j, law)| {
                    let both = if s.directed() { 1.0 } else { 2.0 };
                    both * law.at(t) * (y(i) - y(j)).powi(2)
                })
                .sum(),
        })
    }

    fn order_range(&self) -> Option<Range<usize>> {
        self.sat.is_homogeneous().then_some(0..self.n())
    }

    /// Linear from the moment every agent is inside the region where every
    /// saturation is the identity: there the model is the Laplacian flow,
    /// which never raises the largest state nor lowers the smallest, so no
    /// agent leaves the region again. On fixed graphs; on schedule segments
    /// whose weights are constant, or share one sine law up to a constant
    /// factor per edge (then `L(t) = f(t) L0`, given as a [`Rate`]); each
    /// segment is asked for itself. Directed ones give a
    /// [`LinearFlow::Stochastic`] flow, whose `M = -L` is not symmetric.
    /// The radius is Gershgorin's, `2 max_i d_i` (of `L0` with a rate).
    fn linear_tail(&self, t: f64, x: &[f64]) -> Option<LinearTail> {
        let (lo, hi) = self.linear?;
        if !x.iter().all(|&v| v >= lo && v <= hi) {
            return None;
        }
        let flow = match self.topology.directed() {
            true => LinearFlow::Stochastic,
            false => LinearFlow::Symmetric,
        };
        let (max_degree, rate) = match &self.topology {
            Topology::Fixed(g) => (g.degrees().iter().copied().fold(0.0, f64::max), None),
            Topology::Switching(s) => {
                let seg = s.segment_at(t);
                let (factors, rate) = segment_rate(&seg.edges)?;
                let rate = match rate {
                    None => None,
                    Some(f) => Some((f, rate_base(&f, t, s.next_breakpoint(t))?)),
                };
                let mut degree = vec![0.0; self.n()];
                for (&(i, j, _), c) in seg.edges.iter().zip(factors) {
                    degree[i] += c;
                    if !s.directed() {
                        degree[j] += c;
                    }
                }
                (degree.into_iter().fold(0.0, f64::max), rate)
            }
        };
        Some(LinearTail {
            radius: laplacian_radius(max_degree),
            flow,
            rate,
        })
    }

    /// `-L z`, the right-hand side with every saturation the identity, in
    /// difference form ([`Kernel::apply_differences`]).
    fn apply_linear(&self, t: f64, z: &[f64], out: &mut [f64]) {
        match &self.topology {
            Topology::Fixed(g) => self.layout(g).apply_differences(z, out),
            Topology::Switching(s) if s.directed() => {
                on_schedule::row_differences(&s.segment_at(t).edges, t, z, out)
            }
            Topology::Switching(s) => {
                out.fill(0.0);
                for &(i, j, law) in &s.segment_at(t).edges {
                    let d = law.at(t) * (z[j] - z[i]);
                    out[i] += d;
                    out[j] -= d;
                }
            }
        }
    }

    /// `-L(t) diag(sigma'(x))`: `d f_i / d x_j = a_ij sigma_j'(x_j)` for
    /// `j != i` and `-d_i sigma_i'(x_i)` on the diagonal, with the weights
    /// of the segment active at `t` on a schedule. None where its
    /// assembly (triplets, then the compressed copy) would not fit the
    /// memory budget.
    fn jacobian(&self, t: f64, x: &[f64]) -> Option<CscMatrix<f64>> {
        let n = self.n();
        let nnz = match &self.topology {
            Topology::Fixed(g) => g.adjacency().nnz(),
            Topology::Switching(s) => 2 * s.segment_at(t).edges.len(),
        }
        .saturating_add(n);
        if x.len() != n || !jacobian_fits(nnz) {
            return None;
        }
        let slope: Vec<f64> = (0..n).map(|i| self.sat.slope(i, x[i])).collect();
        let mut coo = CooMatrix::new(n, n);
        let mut diagonal = vec![0.0; n];
        let mut push = |i: usize, j: usize, w: f64| {
            coo.push(i, j, w * slope[j]);
            diagonal[i] -= w;
        };
        match &self.topology {
            Topology::Fixed(g) => {
                for (i, j, &w) in g.adjacency().triplet_iter() {
                    push(i, j, w);
                }
            }
            Topology::Switching(s) => {
                for &(i, j, law) in &s.segment_at(t).edges {
                    let w = law.at(t);
                    push(i, j, w);
                    if !s.directed() {
                        push(j, i, w);
                    }
                }
            }
        }
        for (i, d) in diagonal.into_iter().enumerate() {
            coo.push(i, i, d * slope[i]);
        }
        Some(CscMatrix::from(&coo))
    }

    /// `2 max_i d_i` (over all segments of a schedule, each weight at its
    /// largest): the Jacobian is `-L(t) diag(sigma'(x))` with every slope
    /// `sigma'` in `[0, 1]`, so each row's absolute sum (Gershgorin) is at
    /// most `d_i sigma'_i + sum_j a_ij sigma'_j <= 2 d_i`.
    fn spectral_radius(&self, _t: f64) -> Option<f64> {
        self.lipschitz_bound()
    }

    /// Undirected edges: `L` symmetric, so `L diag(sigma')` (with every
    /// slope in `[0, 1]`) has the eigenvalues of `D^(1/2) L D^(1/2)`.
    fn real_spectrum(&self) -> bool {
        !self.topology.directed()
    }
}

/// Double-integrator agents on a fixed graph (§5.1) or a schedule; state
/// `[x, v]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "DoubleData", into = "DoubleData")]
pub struct DoubleIntegrator {
    /// The fixed graph; on a schedule, its agents with no edges.
    graph: Graph,
    sat: Saturation,
    kernel: Kernel,
    /// The schedule, when the topology is time-varying.
    schedule: Option<Schedule>,
    /// The index of the Jacobian's columns for kink corrections.
    kink_columns: KinkColumns,
}

/// Serialised form: a fixed-graph model keeps its earlier form (no
/// `schedule` key); a switching one has a `schedule` and no `graph`.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DoubleData {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    graph: Option<Graph>,
    saturation: Saturation,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    schedule: Option<Schedule>,
}

impl TryFrom<DoubleData> for DoubleIntegrator {
    type Error = Error;
    fn try_from(d: DoubleData) -> Result<Self> {
        match (d.graph, d.schedule) {
            (Some(g), None) => DoubleIntegrator::new(g, d.saturation),
            (None, Some(s)) => DoubleIntegrator::switching(s, d.saturation),
            (g, _) => Err(Error::Ode(crate::ode::Error::BadParameter {
                name: "double integrator",
                value: if g.is_some() {
                    "graph and schedule"
                } else {
                    "neither graph nor schedule"
                }
                .into(),
                why: "a double integrator has exactly one of a graph or a schedule".into(),
            })),
        }
    }
}

impl From<DoubleIntegrator> for DoubleData {
    fn from(m: DoubleIntegrator) -> Self {
        DoubleData {
            graph: m.schedule.is_none().then_some(m.graph),
            saturation: m.sat,
            schedule: m.schedule,
        }
    }
}

impl DoubleIntegrator {
    /// Builds the model.
    ///
    /// # Errors
    /// Saturation parameters that do not match the number of agents.
    pub fn new(graph: Graph, sat: Saturation) -> Result<Self> {
        check_kernel_size(graph.n())?;
        sat.validate()?;
        sat.check_agents(graph.n())?;
        let kernel = Kernel::try_new(&graph)?;
        Ok(DoubleIntegrator {
            graph,
            sat,
            kernel,
            schedule: None,
            kink_columns: KinkColumns::default(),
        })
    }

    /// On a time-varying schedule, undirected or directed:
    /// `v_i' = sum_j a_ij(t) ((x_j - x_i) + (y_j - y_i))`. No theorem of the
    /// paper covers it ([`crate::theory::predict`] says why).
    ///
    /// # Errors
    /// As [`DoubleIntegrator::new`].
    pub fn switching(s: Schedule, sat: Saturation) -> Result<Self> {
        let n = s.n();
        let mut m = Self::new(Graph::from_edges(n, &[], false)?, sat)?;
        m.schedule = Some(s);
        Ok(m)
    }

    /// The graph (on a schedule: its agents with no edges; see
    /// [`DoubleIntegrator::schedule`]).
    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    /// The schedule, when the topology is time-varying.
    pub fn schedule(&self) -> Option<&Schedule> {
        self.schedule.as_ref()
    }

    /// The time discontinuities strictly inside `(t0, t1)`: a schedule's
    /// segment boundaries, none for a fixed graph.
    ///
    /// # Errors
    /// As [`Schedule::breakpoints`].
    pub fn breakpoints(&self, t0: f64, t1: f64) -> Result<Vec<f64>> {
        match &self.schedule {
            None => Ok(Vec::new()),
            Some(s) => s.breakpoints(t0, t1),
        }
    }

    /// The velocity nonlinearity.
    pub fn saturation(&self) -> &Saturation {
        &self.sat
    }

    /// Number of agents (the state has `2n` entries).
    pub fn n(&self) -> usize {
        self.graph.n()
    }
}

impl OdeSystem for DoubleIntegrator {
    fn dim(&self) -> usize {
        2 * self.n()
    }

    /// `max(1, 4 max_i d_i)`: `x' = v`, and `v_i'` moves by at most `2 d_i`
    /// times the change of the positions plus as much for the outputs.
    fn lipschitz_bound(&self) -> Option<f64> {
        let degrees = match &self.schedule {
            Some(s) => s.max_degree(),
            None => self.graph().degrees(),
        };
        let d = degrees.iter().copied().fold(0.0, f64::max);
        Some(f64::max(1.0, 4.0 * d))
    }

    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        if let Some(s) = &self.schedule {
            return on_schedule::double_rhs(s, &self.sat, t, x, dx);
        }
        let n = self.n();
        let (pos, vel) = x.split_at(n);
        let (dpos, dvel) = dx.split_at_mut(n);
        dpos.copy_from_slice(vel);
        self.kernel.apply_filled(dvel, |first, z| {
            // z = x + sigma(v), so v' = sum_j a_ij (z_j - z_i).
            let agents = first..first + z.len();
            self.sat.apply_from(first, &vel[agents.clone()], z);
            for (zi, &xi) in z.iter_mut().zip(&pos[agents]) {
                *zi += xi;
            }
        });
    }

    fn kinks(&self) -> Vec<(usize, f64)> {
        symmetric_kinks(&self.sat, self.n(), self.n())
    }

    /// As for single integrators, on the velocities (the positions have no
    /// kinks): they enter `v'` as the positions' outputs do there.
    fn kink_jumps(&self) -> Option<Vec<f64>> {
        let agents = match &self.schedule {
            Some(s) => s.max_column().to_vec(),
            None => column_jumps(self.graph()),
        };
        Some([agents.clone(), agents].concat())
    }

    /// In the velocities' rows and columns, `v' = -L (x + sigma(v))`: as a
    /// single integrator's change, on a fixed graph or a schedule.
    fn add_kink_column(
        &self,
        t: f64,
        c: usize,
        value: f64,
        rising: bool,
        scale: f64,
        out: &mut [f64],
    ) -> bool {
        let on = match &self.schedule {
            Some(s) => On::Schedule(s),
            None => On::Graph(&self.graph),
        };
        let k = Crossing {
            t,
            c,
            value,
            rising,
        };
        self.kink_columns
            .add(on, &self.sat, self.n(), k, scale, out)
    }

    fn next_breakpoint(&self, after: f64) -> Option<f64> {
        self.schedule.as_ref()?.next_breakpoint(after)
    }

    fn breakpoint_gap(&self, t0: f64, t1: f64) -> Option<f64> {
        self.schedule.as_ref()?.shortest_gap(t0, t1)
    }

    /// Fixed graphs: `||x'||_inf`. Schedules: `max |v_i|` or, for each
    /// agent, the sum over every edge of every segment of its largest
    /// weight times the gap in `x + sigma(v)` across it, whichever is larger.
    fn motion_bound(&self, _t: f64, x: &[f64], dx: &[f64]) -> f64 {
        match &self.schedule {
            Some(s) => on_schedule::double_motion(s, &self.sat, x),
            None => dx.iter().fold(0.0, |m: f64, v| m.max(v.abs())),
        }
    }

    /// `sum v` and `sum x - t sum v` on undirected graphs and balanced
    /// schedules (`1^T L(t) = 0`); none on directed graphs, nor on directed
    /// schedules that are not balanced.
    fn linear_invariants(&self) -> Vec<LinearInvariant> {
        if self.graph.directed() || self.schedule.as_ref().is_some_and(|s| !s.is_balanced()) {
            return Vec::new();
        }
        let n = self.n();
        let ones_v: Vec<f64> = (0..2 * n).map(|k| if k < n { 0.0 } else { 1.0 }).collect();
        let ones_x: Vec<f64> = ones_v.iter().map(|w| 1.0 - w).collect();
        let minus_t: Vec<f64> = ones_v.iter().map(|w| -w).collect();
        vec![
            LinearInvariant {
                name: "sum v".into(),
                weights: ones_v,
                time_weights: None,
            },
            LinearInvariant {
                name: "sum x - t sum v".into(),
                weights: ones_x,
                time_weights: Some(minus_t),
            },
        ]
    }

    /// `E = 1/2 sum_ij a_ij (x_i - x_j)^2 + sum_i v_i^2`; none on a
    /// schedule, where `E` moves with the weights and jumps at switches.
    fn storage(&self, _t: f64, x: &[f64]) -> Option<f64> {
        if self.graph.directed() || self.schedule.is_some() {
            return None;
        }
        let (pos, vel) = x.split_at(self.n());
        Some(0.5 * pair_sum(&self.graph, pos, pos) + vel.iter().map(|v| v * v).sum::<f64>())
    }

    /// `-E' = sum_ij a_ij (v_i - v_j)(y_i - y_j)`.
    fn dissipation(&self, _t: f64, x: &[f64]) -> Option<f64> {
        if self.graph.directed() || self.schedule.is_some() {
            return None;
        }
        let n = self.n();
        let vel = &x[n..];
        let y: Vec<f64> = (0..n).map(|i| self.sat.value(i, vel[i])).collect();
        Some(pair_sum(&self.graph, vel, &y))
    }

    /// `max(1, 4 max_i d_i)`, the max-norm of the Jacobian `[[0, I], [-L,
    /// -L diag(sigma'(v))]]` with slopes in `[0, 1]`. Only a bound: its
    /// eigenvalues are complex (`lambda^2 + mu sigma' lambda + mu = 0` for a
    /// Laplacian eigenvalue `mu` in the linear region), off the negative real
    /// axis a Chebyshev method is built for.
    fn spectral_radius(&self, _t: f64) -> Option<f64> {
        self.lipschitz_bound()
    }

    /// `[[0, I], [-L, -L diag(sigma'(v))]]`: `x' = v`, and `v_i' = sum_j
    /// a_ij (z_j - z_i)` with `z = x + sigma(v)`. None where its assembly
    /// (triplets, then the compressed copy) would not fit the memory budget.
    fn jacobian(&self, t: f64, x: &[f64]) -> Option<CscMatrix<f64>> {
        if let Some(s) = &self.schedule {
            return on_schedule::double_jacobian(s, &self.sat, t, x);
        }
        let n = self.n();
        let nnz = 2usize
            .saturating_mul(self.graph.adjacency().nnz().saturating_add(n))
            .saturating_add(n);
        if x.len() != 2 * n || !jacobian_fits(nnz) {
            return None;
        }
        let vel = &x[n..];
        let mut coo = CooMatrix::new(2 * n, 2 * n);
        let mut degree = vec![0.0; n];
        for i in 0..n {
            coo.push(i, n + i, 1.0);
        }
        for (i, j, &w) in self.graph.adjacency().triplet_iter() {
            coo.push(n + i, j, w);
            coo.push(n + i, n + j, w * self.sat.slope(j, vel[j]));
            degree[i] += w;
        }
        for (i, d) in degree.into_iter().enumerate() {
            coo.push(n + i, i, -d);
            coo.push(n + i, n + i, -d * self.sat.slope(i, vel[i]));
        }
        Some(CscMatrix::from(&coo))
    }
}

/// Either model, for code that handles both (predictions, scenarios, Python).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Model {
    /// Single integrators.
    Single(SingleIntegrator),
    /// Double integrators.
    Double(DoubleIntegrator),
    /// Single integrators with states in `R^d`.
    Vector(vector::VectorIntegrator),
}

impl From<vector::VectorIntegrator> for Model {
    fn from(m: vector::VectorIntegrator) -> Self {
        Model::Vector(m)
    }
}

impl From<SingleIntegrator> for Model {
    fn from(m: SingleIntegrator) -> Self {
        Model::Single(m)
    }
}

impl From<DoubleIntegrator> for Model {
    fn from(m: DoubleIntegrator) -> Self {
        Model::Double(m)
    }
}

impl Model {
    /// Number of agents.
    pub fn n(&self) -> usize {
        match self {
            Model::Single(m) => m.n(),
            Model::Double(m) => m.n(),
            Model::Vector(m) => m.n(),
        }
    }

    /// Components per agent: `d` for agents in `R^d`, 1 for scalar agents
    /// (double integrators too). Vector states are agent-major: agent `i`'s
    /// components are `x[i * d..(i + 1) * d]`.
    pub fn agent_dim(&self) -> usize {
        match self {
            Model::Single(_) | Model::Double(_) => 1,
            Model::Vector(m) => m.components(),
        }
    }

    /// The time discontinuities strictly inside `(t0, t1)`: a schedule's
    /// segment boundaries, none on a fixed graph.
    ///
    /// # Errors
    /// As [`Schedule::breakpoints`].
    pub fn breakpoints(&self, t0: f64, t1: f64) -> Result<Vec<f64>> {
        match self {
            Model::Single(m) => m.breakpoints(t0, t1),
            Model::Double(m) => m.breakpoints(t0, t1),
            Model::Vector(_) => Ok(Vec::new()),
        }
    }

    /// The model as an [`OdeSystem`].
    pub fn system(&self) -> &dyn OdeSystem {
        match self {
            Model::Single(m) => m,
            Model::Double(m) => m,
            Model::Vector(m) => m,
        }
    }

    /// The nonlinearity (for vector agents with radial saturation, the
    /// scalar model's identity: see [`vector`]).
    pub fn saturation(&self) -> &Saturation {
        match self {
            Model::Single(m) => m.saturation(),
            Model::Double(m) => m.saturation(),
            Model::Vector(m) => m.scalar().saturation(),
        }
    }

    /// The quantity the theory's decision value refers to, at state `x`:
    /// `p . x / sum p` for single integrators with an invariant (`mean x`
    /// when undirected), `mean v` for double integrators where it is
    /// conserved; `None` when there is none (a directed graph that is not
    /// strongly connected, a double integrator on a directed graph, a
    /// directed schedule that is not balanced).
    /// A weighted sum that overflows (terms near `f64::MAX` of both signs)
    /// is recomputed with the terms scaled by the largest first, so that
    /// the mean of representable values is representable.
    pub fn decision_value(&self, x: &[f64]) -> Option<f64> {
        match self {
            Model::Single(m) => {
                let p = m.invariant_weights()?;
                let n = p.len().min(x.len());
                let psum = p.iter().sum::<f64>();
                Some(weighted_mean(n, |i| p[i] * x[i], psum))
            }
            Model::Double(m) => {
                // `1^T L = 0` is what keeps `sum v`: not on a directed graph.
                let unbalanced = match m.schedule() {
                    Some(s) => !s.is_balanced(),
                    None => m.graph().directed(),
                };
                if unbalanced {
                    return None;
                }
                let n = m.n();
                let v = x.get(n..)?;
                Some(weighted_mean(v.len(), |i| v[i], n as f64))
            }
            // One value per component: see `VectorIntegrator::decision_values`.
            Model::Vector(_) => None,
        }
    }
}

impl OdeSystem for Model {
    fn dim(&self) -> usize {
        self.system().dim()
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        match self {
            Model::Single(m) => m.rhs(t, x, dx),
            Model::Double(m) => m.rhs(t, x, dx),
            Model::Vector(m) => m.rhs(t, x, dx),
        }
    }
    fn next_breakpoint(&self, after: f64) -> Option<f64> {
        self.system().next_breakpoint(after)
    }
    fn breakpoint_gap(&self, t0: f64, t1: f64) -> Option<f64> {
        self.system().breakpoint_gap(t0, t1)
    }
    fn kinks(&self) -> Vec<(usize, f64)> {
        self.system().kinks()
    }
    fn kink_jumps(&self) -> Option<Vec<f64>> {
        self.system().kink_jumps()
    }
    fn add_kink_column(
        &self,
        t: f64,
        c: usize,
        value: f64,
        rising: bool,
        scale: f64,
        out: &mut [f64],
    ) -> bool {
        self.system()
            .add_kink_column(t, c, value, rising, scale, out)
    }
    fn linear_invariants(&self) -> Vec<LinearInvariant> {
        self.system().linear_invariants()
    }
    fn storage(&self, t: f64, x: &[f64]) -> Option<f64> {
        self.system().storage(t, x)
    }
    fn dissipation(&self, t: f64, x: &[f64]) -> Option<f64> {
        self.system().dissipation(t, x)
    }
    fn order_range(&self) -> Option<Range<usize>> {
        self.system().order_range()
    }
    fn motion_bound(&self, t: f64, x: &[f64], dx: &[f64]) -> f64 {
        self.system().motion_bound(t, x, dx)
    }
    fn lipschitz_bound(&self) -> Option<f64> {
        self.system().lipschitz_bound()
    }
    fn linear_tail(&self, t: f64, x: &[f64]) -> Option<LinearTail> {
        self.system().linear_tail(t, x)
    }
    fn apply_linear(&self, t: f64, z: &[f64], out: &mut [f64]) {
        self.system().apply_linear(t, z, out)
    }
    fn spectral_radius(&self, t: f64) -> Option<f64> {
        self.system().spectral_radius(t)
    }
    fn real_spectrum(&self) -> bool {
        self.system().real_spectrum()
    }
    fn jacobian(&self, t: f64, x: &[f64]) -> Option<CscMatrix<f64>> {
        self.system().jacobian(t, x)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::saturation::Levels;

    #[test]
    fn kink_jumps_are_each_agents_column_of_the_laplacian() {
        // The largest entry of column c of L: the degree (hub 5, leaves 1)
        // on an undirected star; on a digraph also the weights on c.
        let sat = Saturation::symmetric(1.0).unwrap();
        let star = SingleIntegrator::fixed(Graph::star(5).unwrap(), sat.clone()).unwrap();
        assert_eq!(star.kink_jumps(), Some(vec![5.0, 1.0, 1.0, 1.0, 1.0, 1.0]));
        // Row sums (0 <- 1 weight 3, 1 <- 2 weight 0.5, 2 <- 0 weight 1):
        // d = [3, 0.5, 1]; the weights on each agent: 1, 3, 0.5.
        let g = Graph::from_edges(3, &[(0, 1, 3.0), (1, 2, 0.5), (2, 0, 1.0)], true).unwrap();
        let expected: Vec<f64> = (0..3)
            .map(|c| {
                let l = g.laplacian();
                (0..3)
                    .map(|i| l.get_entry(i, c).map_or(0.0, |e| e.into_value().abs()))
                    .fold(0.0, f64::max)
            })
            .collect();
        let directed = SingleIntegrator::fixed(g, sat.clone()).unwrap();
        assert_eq!(directed.kink_jumps(), Some(expected));
        let double = DoubleIntegrator::new(Graph::star(2).unwrap(), sat).unwrap();
        assert_eq!(
            double.kink_jumps(),
            Some(vec![2.0, 1.0, 1.0, 2.0, 1.0, 1.0])
        );
    }

    /// `(J_after - J_before) e_c` from the system's own one-sided
    /// Jacobians, each taken just beyond the kink.
    fn column_change(sys: &dyn OdeSystem, x: &[f64], c: usize, v: f64, rising: bool) -> Vec<f64> {
        column_change_at(sys, 0.0, x, c, v, rising)
    }

    fn column_change_at(
        sys: &dyn OdeSystem,
        t: f64,
        x: &[f64],
        c: usize,
        v: f64,
        rising: bool,
    ) -> Vec<f64> {
        let at = |xc: f64| {
            let mut y = x.to_vec();
            y[c] = xc;
            let j = sys.jacobian(t, &y).unwrap();
            (0..x.len())
                .map(|i| j.get_entry(i, c).map_or(0.0, |e| e.into_value()))
                .collect::<Vec<f64>>()
        };
        let (below, above) = (at(v - 1e-9), at(v + 1e-9));
        let (before, after) = if rising {
            (below, above)
        } else {
            (above, below)
        };
        after.iter().zip(&before).map(|(a, b)| a - b).collect()
    }

    #[test]
    fn kink_columns_are_the_change_of_the_jacobian() {
        let sat = Saturation::asymmetric(Levels::Uniform(-0.5), Levels::Uniform(2.0)).unwrap();
        let g = Graph::from_edges(
            4,
            &[(0, 1, 2.0), (1, 2, 0.5), (1, 3, 1.0), (2, 3, 3.0)],
            false,
        )
        .unwrap();
        let single = SingleIntegrator::fixed(g.clone(), sat.clone()).unwrap();
        let double = DoubleIntegrator::new(g, sat).unwrap();
        let x = [0.3, -0.2, 1.0, 0.1, 0.2, 0.4, -0.1, 0.0];
        let systems: [(&dyn OdeSystem, &[f64]); 2] = [(&single, &x[..4]), (&double, &x)];
        for (sys, x) in systems {
            for (c, v) in sys.kinks() {
                for rising in [true, false] {
                    let mut out = vec![0.0; x.len()];
                    assert!(sys.add_kink_column(0.0, c, v, rising, 2.0, &mut out));
                    let expected: Vec<f64> = column_change(sys, x, c, v, rising)
                        .iter()
                        .map(|d| 2.0 * d)
                        .collect();
                    assert_eq!(out, expected, "component {c}, kink {v}, rising {rising}");
                }
            }
        }
        // A directed graph's columns come from its transposed adjacency.
        let directed = Graph::from_edges(
            3,
            &[(0, 1, 3.0), (1, 2, 0.5), (2, 0, 1.0), (2, 1, 2.0)],
            true,
        )
        .unwrap();
        let sat = Saturation::symmetric(1.0).unwrap();
        let single = SingleIntegrator::fixed(directed.clone(), sat.clone()).unwrap();
        let double = DoubleIntegrator::new(directed, sat).unwrap();
        let x = [0.2, -0.4, 0.9, 0.5, -0.3, 0.8];
        let systems: [(&dyn OdeSystem, &[f64]); 2] = [(&single, &x[..3]), (&double, &x)];
        for (sys, x) in systems {
            for (c, v) in sys.kinks() {
                let mut out = vec![0.0; x.len()];
                assert!(sys.add_kink_column(0.0, c, v, false, -1.5, &mut out));
                let expected: Vec<f64> = column_change(sys, x, c, v, false)
                    .iter()
                    .map(|d| -1.5 * d)
                    .collect();
                assert_eq!(out, expected, "directed, component {c}, kink {v}");
            }
        }
    }

    #[test]
    fn kink_columns_on_schedules_are_the_active_segments() {
        use crate::schedule::{Segment, WeightLaw};
        let sine = WeightLaw::Sine {
            offset: 2.0,
            amplitude: 0.5,
            omega: 3.0,
            phase: 0.1,
        };
        let c = |a: f64| WeightLaw::Const { a };
        let segments = vec![
            Segment {
                duration: 1.0,
                edges: vec![(0, 1, c(1.0)), (1, 2, c(2.0))],
            },
            Segment {
                duration: 2.0,
                edges: vec![(0, 2, sine), (2, 1, c(0.5)), (1, 3, c(1.5)), (3, 0, c(3.0))],
            },
        ];
        let sat = Saturation::symmetric(1.0).unwrap();
        let x = [0.3, -0.2, 0.7, 0.1, 0.6, -0.5, 0.2, 0.9];
        for directed in [false, true] {
            let s = if directed {
                Schedule::new_directed(4, segments.clone(), true)
            } else {
                Schedule::new(4, segments.clone(), true)
            }
            .unwrap();
            let single = SingleIntegrator::switching(s.clone(), sat.clone()).unwrap();
            let double = DoubleIntegrator::switching(s, sat.clone()).unwrap();
            let systems: [(&dyn OdeSystem, &[f64]); 2] = [(&single, &x[..4]), (&double, &x)];
            for (sys, x) in systems {
                for t in [0.4, 1.7, 5.2] {
                    for (k, v) in sys.kinks() {
                        let mut out = vec![0.0; x.len()];
                        assert!(sys.add_kink_column(t, k, v, true, 0.5, &mut out));
                        let expected = column_change_at(sys, t, x, k, v, true);
                        for (o, e) in out.iter().zip(&expected) {
                            assert!(
                                (o - 0.5 * e).abs() < 1e-14,
                                "directed {directed}, t {t}, {k}: {out:?} {expected:?}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn decision_quantities_of_huge_states_do_not_overflow() {
        let sat = Saturation::symmetric(1.0).unwrap();
        let single: Model = SingleIntegrator::fixed(Graph::path(4).unwrap(), sat.clone())
            .unwrap()
            .into();
        let big = 1.7e308;
        for x in [[big, big, -big, -big], [big, -big, big, -big]] {
            assert_eq!(single.decision_value(&x), Some(0.0));
        }
        assert_eq!(single.decision_value(&[big, big, big, big]), Some(big));
        let double: Model = DoubleIntegrator::new(Graph::path(2).unwrap(), sat)
            .unwrap()
            .into();
        assert_eq!(double.decision_value(&[0.0, 0.0, big, big]), Some(big));
        // A state too short for the model has no decision quantity.
        assert_eq!(double.decision_value(&[0.0]), None);
        // On a directed graph `sum v` moves: there is none to decide on.
        let g = Graph::from_edges(3, &[(0, 1, 1.0), (1, 2, 1.0), (2, 0, 2.0)], true).unwrap();
        let directed: Model = DoubleIntegrator::new(g.clone(), Saturation::symmetric(1.0).unwrap())
            .unwrap()
            .into();
        let z0 = [0.0, 1.0, -1.0, 0.5, -0.2, 0.1];
        assert_eq!(directed.decision_value(&z0), None);
        let mut dz = [0.0; 6];
        directed.rhs(0.0, &z0, &mut dz);
        assert!(
            dz[3..].iter().sum::<f64>().abs() > 1e-3,
            "sum v is not conserved"
        );
        assert_eq!(single.decision_value(&[1.0, 2.0, 3.0, 6.0]), Some(3.0));
    }

    /// Central differences of the right-hand side at `(t, x)`, one column
    /// per component (for checks of any model's Jacobian).
    pub(crate) fn finite_difference_jacobian(
        m: &dyn OdeSystem,
        t: f64,
        x: &[f64],
    ) -> Vec<Vec<f64>> {
        let n = x.len();
        let (mut up, mut down) = (vec![0.0; n], vec![0.0; n]);
        let mut cols = Vec::new();
        for j in 0..n {
            let h = 1e-6;
            let mut z = x.to_vec();
            z[j] = x[j] + h;
            m.rhs(t, &z, &mut up);
            z[j] = x[j] - h;
            m.rhs(t, &z, &mut down);
            cols.push((0..n).map(|i| (up[i] - down[i]) / (2.0 * h)).collect());
        }
        cols
    }

    #[test]
    fn jacobians_match_differences_of_the_right_hand_side() {
        let directed = Graph::from_edges(
            4,
            &[
                (0, 1, 2.0),
                (1, 2, 1.0),
                (2, 3, 0.5),
                (3, 0, 1.5),
                (0, 2, 1.0),
            ],
            true,
        )
        .unwrap();
        let schedule = crate::schedule::Schedule::paper_section_6_2();
        let models = [
            (
                SingleIntegrator::fixed(
                    Graph::path(4).unwrap(),
                    Saturation::symmetric(1.0).unwrap(),
                ),
                0.0,
            ),
            (
                SingleIntegrator::fixed(directed, Saturation::symmetric(1.0).unwrap()),
                0.0,
            ),
            (
                SingleIntegrator::fixed(
                    Graph::ring(4, 1).unwrap(),
                    Saturation::smooth(crate::saturation::Levels::Uniform(0.7)).unwrap(),
                ),
                0.0,
            ),
            (
                SingleIntegrator::switching(schedule, Saturation::symmetric(1.0).unwrap()),
                0.3,
            ),
        ];
        for (m, t) in models {
            let m = m.unwrap();
            let x: Vec<f64> = (0..m.n())
                .map(|i| [-2.0, 0.5, 0.9, -0.25, 1.7][i % 5])
                .collect();
            let j = m.jacobian(t, &x).unwrap();
            let fd = finite_difference_jacobian(&m, t, &x);
            let dense = nalgebra::DMatrix::from(&j);
            for (c, col) in fd.iter().enumerate() {
                for (r, v) in col.iter().enumerate() {
                    assert!(
                        (dense[(r, c)] - v).abs() < 1e-8,
                        "({r}, {c}): {} vs {v}",
                        dense[(r, c)]
                    );
                }
            }
        }
    }

    #[test]
    fn the_double_integrator_jacobian_matches_differences_of_the_right_hand_side() {
        let directed =
            Graph::from_edges(3, &[(0, 1, 2.0), (1, 2, 1.0), (2, 0, 0.5)], true).unwrap();
        for (g, sat) in [
            (Graph::path(4).unwrap(), Saturation::symmetric(1.0).unwrap()),
            (directed, Saturation::symmetric(0.8).unwrap()),
            (
                Graph::ring(4, 1).unwrap(),
                Saturation::smooth(crate::saturation::Levels::Uniform(0.7)).unwrap(),
            ),
        ] {
            let m = DoubleIntegrator::new(g, sat).unwrap();
            let n = 2 * m.n();
            // Velocities on both sides of the saturation levels.
            let x: Vec<f64> = (0..n)
                .map(|i| [-2.0, 0.5, 0.9, -0.25, 1.7, -0.6, 0.3][i % 7])
                .collect();
            let j = nalgebra::DMatrix::from(&m.jacobian(0.0, &x).unwrap());
            for (c, column) in finite_difference_jacobian(&m, 0.0, &x).iter().enumerate() {
                for (r, &fd) in column.iter().enumerate() {
                    assert!(
                        (j[(r, c)] - fd).abs() < 1e-8,
                        "({r}, {c}): {} vs {fd}",
                        j[(r, c)]
                    );
                }
            }
        }
    }

    #[test]
    fn a_fixed_graph_without_its_kernel_yet_makes_it_from_the_graph() {
        let g = Graph::path(5).unwrap();
        let built = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap()).unwrap();
        let bare = SingleIntegrator {
            kernel: OnceLock::new(),
            ..built.clone()
        };
        assert_eq!(bare, built);
        let x = [-2.0, 0.5, 3.0, -0.25, 1.0];
        let (mut a, mut b) = ([0.0; 5], [0.0; 5]);
        built.rhs(0.0, &x, &mut a);
        bare.rhs(0.0, &x, &mut b);
        assert_eq!(a, b);
        assert_eq!(bare.kernel(), built.kernel());
        let schedule = crate::schedule::Schedule::paper_section_6_2();
        let switching = SingleIntegrator::switching(schedule, Saturation::Identity).unwrap();
        assert!(switching.kernel().is_none());
    }
}
