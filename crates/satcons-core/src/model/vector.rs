//! Single-integrator agents with states in `R^d` on a fixed graph:
//! `x_i' = sum_j a_ij (y_j - y_i)`, `y_i = sigma_i(x_i)`, `x_i, y_i in R^d`.
//!
//! The state is stored flat and agent-major: component `k` of agent `i` is
//! `x[i * d + k]`. Two output maps:
//!
//! - [`VectorOutput::Componentwise`]: a scalar [`Saturation`] applied to
//!   each component (agent `i`'s level for all of its components). The
//!   dynamics decouple into `d` copies of the scalar model on the same
//!   graph, so the paper's theorems hold per component
//!   ([`crate::theory::vector::predict_components`]).
//! - [`VectorOutput::Radial`]: `y_i = x_i min(1, s_i / ||x_i||_2)`, the
//!   projection onto the ball of radius `s_i`. No theorem of the paper
//!   covers it; it is only simulated.
//!
//! Whatever the output map, `sum_i p_i x_i` is conserved (`p^T L = 0`), and
//! `W = 2 sum_i p_i Psi_i(x_i)`, with `Psi_i` the potential whose gradient is
//! the output map, never rises: `-W' = sum_ij p_i a_ij ||y_i - y_j||^2`.
//!
//! The right-hand side is the scalar model's kernel applied once per
//! component, gathering that component into a per-thread scratch vector.
//!
//! ```
//! use satcons_core::{graph::Graph, saturation::Saturation, ode::OdeSystem};
//! use satcons_core::model::vector::{VectorIntegrator, VectorOutput};
//! let sat = VectorOutput::componentwise(Saturation::symmetric(1.0).unwrap());
//! let m = VectorIntegrator::new(Graph::path(2).unwrap(), 2, sat).unwrap();
//! let mut dx = [0.0; 4];
//! m.rhs(0.0, &[3.0, 0.0, 0.0, 0.5], &mut dx); // agents (3, 0) and (0, 0.5)
//! assert_eq!(dx, [-1.0, 0.5, 1.0, -0.5]);
//! ```

use std::cell::RefCell;
use std::ops::Range;

use nalgebra_sparse::{CooMatrix, CscMatrix};
use serde::{Deserialize, Serialize};

use super::SingleIntegrator;
use crate::error::{Error, Result};
use crate::graph::Graph;
use crate::kernel::Kernel;
use crate::limits;
use crate::ode::{LinearFlow, LinearInvariant, LinearTail, OdeSystem};
use crate::saturation::{Levels, Saturation};

thread_local! {
    /// This thread's scratch: one component gathered (`n`), its image (`n`),
    /// and the outputs `y` of every agent (`n d`, radial output only).
    static SCRATCH: RefCell<[Vec<f64>; 3]> = const { RefCell::new([Vec::new(), Vec::new(), Vec::new()]) };
}

/// The output map of vector agents.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum VectorOutput {
    /// A scalar saturation on each component.
    Componentwise {
        /// The scalar nonlinearity (agent `i`'s for all its components).
        saturation: Saturation,
    },
    /// `y_i = x_i min(1, s_i / ||x_i||_2)`.
    Radial {
        /// The radii `s_i > 0`.
        levels: Levels,
    },
}

impl VectorOutput {
    /// A componentwise saturation.
    pub fn componentwise(saturation: Saturation) -> Self {
        VectorOutput::Componentwise { saturation }
    }

    /// Radial saturation with radius `s` for every agent.
    ///
    /// # Errors
    /// `s` not positive and finite.
    pub fn radial(levels: Levels) -> Result<Self> {
        let out = VectorOutput::Radial { levels };
        out.validate()?;
        Ok(out)
    }

    /// The scalar saturation whose checks the output's parameters share.
    fn as_scalar(&self) -> Saturation {
        match self {
            VectorOutput::Componentwise { saturation } => saturation.clone(),
            VectorOutput::Radial { levels } => Saturation::Symmetric {
                levels: levels.clone(),
            },
        }
    }

    fn validate(&self) -> Result<()> {
        self.as_scalar().validate()
    }

    /// Checks that per-agent parameters (levels, radii) are given for `n`
    /// agents.
    ///
    /// # Errors
    /// [`crate::ode::Error::LengthMismatch`] naming the saturation levels.
    pub fn check_agents(&self, n: usize) -> Result<()> {
        self.as_scalar().check_agents(n)
    }

    /// Whether this is the radial map.
    pub fn is_radial(&self) -> bool {
        matches!(self, VectorOutput::Radial { .. })
    }
}

/// `||v||_2`, scaled by the largest entry when the plain sum of squares
/// overflows or underflows.
fn norm(v: &[f64]) -> f64 {
    let plain = v.iter().map(|a| a * a).sum::<f64>();
    if plain.is_finite() && plain > f64::MIN_POSITIVE {
        return plain.sqrt();
    }
    let big = v.iter().fold(0.0f64, |m, a| m.max(a.abs()));
    if big == 0.0 || !big.is_finite() {
        return if big == 0.0 { 0.0 } else { plain.sqrt() };
    }
    big * v.iter().map(|a| (a / big).powi(2)).sum::<f64>().sqrt()
}

/// The radial projection of one agent's state `x` onto the ball of radius
/// `s`, into `y` (of the same length): `y = x min(1, s / ||x||_2)`.
///
/// ```
/// let mut y = [0.0; 2];
/// satcons_core::model::vector::project(1.0, &[3e200, 4e200], &mut y);
/// assert!((y[0] - 0.6).abs() < 1e-15 && (y[1] - 0.8).abs() < 1e-15);
/// ```
pub fn project(s: f64, x: &[f64], y: &mut [f64]) {
    let r = norm(x);
    if r <= s {
        y.copy_from_slice(x);
    } else {
        let c = s / r;
        for (yk, &xk) in y.iter_mut().zip(x) {
            *yk = c * xk;
        }
    }
}

/// Single integrators in `R^d` on a fixed graph.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "VectorData", into = "VectorData")]
pub struct VectorIntegrator {
    d: usize,
    output: VectorOutput,
    /// The scalar model on the same graph with the componentwise saturation
    /// (the identity for the radial map): its kernel, its invariant weights
    /// and its theorems are the vector model's, per component.
    scalar: SingleIntegrator,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct VectorData {
    graph: Graph,
    dim: usize,
    output: VectorOutput,
}

impl PartialEq for VectorIntegrator {
    fn eq(&self, other: &Self) -> bool {
        self.d == other.d && self.output == other.output && self.scalar == other.scalar
    }
}

impl TryFrom<VectorData> for VectorIntegrator {
    type Error = Error;
    fn try_from(v: VectorData) -> Result<Self> {
        VectorIntegrator::new(v.graph, v.dim, v.output)
    }
}

impl From<VectorIntegrator> for VectorData {
    fn from(m: VectorIntegrator) -> Self {
        VectorData {
            graph: m.graph().clone(),
            dim: m.d,
            output: m.output,
        }
    }
}

impl VectorIntegrator {
    /// Builds the model: `n` agents of `graph`, each with a state in
    /// `R^d`.
    ///
    /// # Errors
    /// `d = 0`; `n d` too large for the memory budget (a state, and the
    /// scratch of the right-hand side); output parameters that are invalid
    /// or do not match the number of agents.
    pub fn new(graph: Graph, d: usize, output: VectorOutput) -> Result<Self> {
        if d == 0 {
            return Err(Error::Ode(crate::ode::Error::BadParameter {
                name: "dim",
                value: "0".into(),
                why: "agents need at least one component".into(),
            }));
        }
        let n = graph.n();
        let total = n.checked_mul(d).ok_or_else(|| {
            Error::Ode(crate::ode::Error::BadParameter {
                name: "dim",
                value: d.to_string(),
                why: format!("n * dim overflows for n = {n}: the state could not be stored"),
            })
        })?;
        // The state and the scratch of the right-hand side, each n d.
        limits::check(
            "state of n * dim components",
            limits::bytes::<f64>(total).saturating_mul(2),
        )?;
        output.validate()?;
        let sat = match &output {
            VectorOutput::Componentwise { saturation } => saturation.clone(),
            VectorOutput::Radial { .. } => {
                output.as_scalar().check_agents(n)?;
                Saturation::Identity
            }
        };
        let scalar = SingleIntegrator::fixed(graph, sat)?;
        Ok(VectorIntegrator { d, output, scalar })
    }

    /// The graph.
    pub fn graph(&self) -> &Graph {
        match self.scalar.topology() {
            crate::model::Topology::Fixed(g) => g,
            crate::model::Topology::Switching(_) => unreachable!("built on a fixed graph"),
        }
    }

    /// Number of agents.
    pub fn n(&self) -> usize {
        self.scalar.n()
    }

    /// Components per agent, `d`.
    pub fn components(&self) -> usize {
        self.d
    }

    /// The output map.
    pub fn output(&self) -> &VectorOutput {
        &self.output
    }

    /// The componentwise saturation, or for the radial map the symmetric
    /// clamp with the same levels (the bounds of each output component).
    pub fn saturation(&self) -> Saturation {
        self.output.as_scalar()
    }

    /// The scalar model on the same graph with the componentwise
    /// saturation (the identity for the radial map).
    pub fn scalar(&self) -> &SingleIntegrator {
        &self.scalar
    }

    /// The weights `p` of the invariants `p . x[., k]`.
    pub fn invariant_weights(&self) -> Option<&[f64]> {
        self.scalar.invariant_weights()
    }

    fn kernel(&self) -> &Kernel {
        self.scalar.kernel().expect("built on a fixed graph")
    }

    /// Component `k` of every agent: `x[i d + k]` for `i in 0..n`.
    ///
    /// # Errors
    /// `x` not of length `n d`, or `k >= d`.
    pub fn component(&self, x: &[f64], k: usize) -> Result<Vec<f64>> {
        crate::error::check_len("x", x.len(), self.dim())?;
        if k >= self.d {
            return Err(Error::Ode(crate::ode::Error::BadParameter {
                name: "component",
                value: k.to_string(),
                why: format!("agents have components 0..{}", self.d),
            }));
        }
        Ok(x.iter().skip(k).step_by(self.d).copied().collect())
    }

    /// The output `y_i` of agent `i` at its state `xi` (length `d`).
    pub fn output_of(&self, i: usize, xi: &[f64], yi: &mut [f64]) {
        match &self.output {
            VectorOutput::Componentwise { saturation } => {
                for (y, &x) in yi.iter_mut().zip(xi) {
                    *y = saturation.value(i, x);
                }
            }
            VectorOutput::Radial { levels } => project(levels.get(i), xi, yi),
        }
    }

    /// `Psi_i(x_i)`, the potential whose gradient is the output map.
    fn potential(&self, i: usize, xi: &[f64]) -> f64 {
        match &self.output {
            VectorOutput::Componentwise { saturation } => {
                xi.iter().map(|&x| saturation.antiderivative(i, x)).sum()
            }
            VectorOutput::Radial { levels } => {
                let (s, r) = (levels.get(i), norm(xi));
                if r <= s {
                    0.5 * r * r
                } else {
                    s * r - 0.5 * s * s
                }
            }
        }
    }

    /// The `p`-weighted mean of each component at `x` (`mean x[., k]` when
    /// undirected), `None` without invariant weights.
    pub fn decision_values(&self, x: &[f64]) -> Option<Vec<f64>> {
        if x.len() != self.dim() {
            return None;
        }
        let single = crate::model::Model::Single(self.scalar.clone());
        (0..self.d)
            .map(|k| single.decision_value(&self.component(x, k).ok()?))
            .collect()
    }

    /// Whether every agent's output is the identity at `x` (componentwise:
    /// each component inside its agent's linear interval; radial:
    /// `||x_i|| <= s_i`), `None` where the output map is nowhere the
    /// identity (the smooth saturation) or `x` is not `n d` long.
    pub fn is_linear_at(&self, x: &[f64]) -> Option<bool> {
        if x.len() != self.dim() {
            return None;
        }
        let d = self.d;
        match &self.output {
            VectorOutput::Componentwise { saturation } => {
                let mut inside = true;
                for (i, xi) in x.chunks_exact(d).enumerate() {
                    let r = saturation.linear_region(i).ok()??;
                    inside &= xi.iter().all(|&v| r.lo <= v && v <= r.hi);
                }
                Some(inside)
            }
            VectorOutput::Radial { levels } => Some(
                x.chunks_exact(d)
                    .enumerate()
                    .all(|(i, xi)| norm(xi) <= levels.get(i)),
            ),
        }
    }

    /// The spread of `x`: the largest over components of the scalar spread
    /// `max_i x_ik - min_i x_ik`. Within a factor `sqrt(d)` of the largest
    /// distance between two agents, zero exactly at consensus.
    pub fn spread(&self, x: &[f64]) -> f64 {
        let d = self.d;
        (0..d)
            .map(|k| {
                let (hi, lo) = x
                    .iter()
                    .skip(k)
                    .step_by(d)
                    .fold((f64::NEG_INFINITY, f64::INFINITY), |(a, b), &v| {
                        (a.max(v), b.min(v))
                    });
                hi - lo
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// `out = -(L kron I_d) g(x)`, where `fill(k, first, chunk)` writes
    /// component `k` of `g(x)` for the agents `first..first + chunk.len()`,
    /// or in difference form when `diff`.
    fn per_component(
        &self,
        out: &mut [f64],
        diff: bool,
        fill: impl Fn(usize, usize, &mut [f64]) + Sync,
    ) {
        let (n, d) = (self.n(), self.d);
        SCRATCH.with(|cell| {
            let mut bufs = cell.borrow_mut();
            let [zk, outk, _] = &mut *bufs;
            zk.resize(n, 0.0);
            outk.resize(n, 0.0);
            for k in 0..d {
                if diff {
                    fill(k, 0, zk);
                    self.kernel().apply_differences(zk, outk);
                } else {
                    self.kernel()
                        .apply_filled(outk, |first, z| fill(k, first, z));
                }
                for (i, &v) in outk.iter().enumerate() {
                    out[i * d + k] = v;
                }
            }
        });
    }

    /// The common radius inside which every agent's output is the identity
    /// (componentwise: the common linear interval), if any.
    fn linear_region(&self) -> Option<(f64, f64)> {
        let n = self.n();
        match &self.output {
            VectorOutput::Componentwise { saturation } => {
                let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
                for i in 0..n {
                    let r = saturation.linear_region(i).ok()??;
                    lo = lo.max(r.lo);
                    hi = hi.min(r.hi);
                }
                (lo <= hi).then_some((lo, hi))
            }
            VectorOutput::Radial { levels } => {
                let r = (0..n).map(|i| levels.get(i)).fold(f64::INFINITY, f64::min);
                Some((0.0, r))
            }
        }
    }

    /// The `d x d` Jacobian of agent `i`'s output map at `xi`, row-major.
    fn output_jacobian(&self, i: usize, xi: &[f64], block: &mut [f64]) {
        let d = self.d;
        block.fill(0.0);
        match &self.output {
            VectorOutput::Componentwise { saturation } => {
                for k in 0..d {
                    block[k * d + k] = saturation.slope(i, xi[k]);
                }
            }
            VectorOutput::Radial { levels } => {
                let (s, r) = (levels.get(i), norm(xi));
                if r <= s {
                    for k in 0..d {
                        block[k * d + k] = 1.0;
                    }
                } else {
                    // d/dx (s x / |x|) = (s / r) (I - x x^T / r^2).
                    let c = s / r;
                    for k in 0..d {
                        for l in 0..d {
                            let eye = if k == l { 1.0 } else { 0.0 };
                            block[k * d + l] = c * (eye - xi[k] * xi[l] / (r * r));
                        }
                    }
                }
            }
        }
    }
}

impl OdeSystem for VectorIntegrator {
    fn dim(&self) -> usize {
        self.n() * self.d
    }

    /// `2 max_i d_i` for the componentwise map (each component is the
    /// scalar model); `2 sqrt(d) max_i d_i` for the radial one, whose
    /// projection is 1-Lipschitz in the 2-norm and so at most `sqrt(d)` in
    /// the max norm.
    fn lipschitz_bound(&self) -> Option<f64> {
        let base = self.scalar.lipschitz_bound()?;
        Some(if self.output.is_radial() {
            base * (self.d as f64).sqrt()
        } else {
            base
        })
    }

    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        let (n, d) = (self.n(), self.d);
        if x.len() != n * d || dx.len() != n * d {
            dx.fill(f64::NAN);
            return;
        }
        match &self.output {
            VectorOutput::Componentwise { saturation } => {
                self.per_component(dx, false, |k, first, z| {
                    for (a, zi) in z.iter_mut().enumerate() {
                        let i = first + a;
                        *zi = saturation.value(i, x[i * d + k]);
                    }
                });
            }
            VectorOutput::Radial { levels } => {
                let mut y = SCRATCH.with(|cell| {
                    let mut bufs = cell.borrow_mut();
                    let mut y = std::mem::take(&mut bufs[2]);
                    y.resize(n * d, 0.0);
                    y
                });
                for ((i, xi), yi) in x.chunks_exact(d).enumerate().zip(y.chunks_exact_mut(d)) {
                    project(levels.get(i), xi, yi);
                }
                self.per_component(dx, false, |k, first, z| {
                    for (a, zi) in z.iter_mut().enumerate() {
                        *zi = y[(first + a) * d + k];
                    }
                });
                SCRATCH.with(|cell| cell.borrow_mut()[2] = y);
            }
        }
    }

    /// Componentwise: the scalar kinks `x_ik = ±s_i` on every component.
    /// Radial: none listed. Its kink is the sphere `||x_i|| = s_i`, not a
    /// level of one component, so no `(component, value)` pair describes
    /// it; the step-size control alone handles the crossing.
    /// The scalar model's, for the componentwise map (each component is
    /// the scalar model on its own): agent `i`'s bound on each of its `d`
    /// components.
    fn kink_jumps(&self) -> Option<Vec<f64>> {
        let d = self.d;
        let agents = self.scalar.kink_jumps()?;
        Some(
            agents
                .iter()
                .flat_map(|&j| std::iter::repeat_n(j, d))
                .collect(),
        )
    }

    fn kinks(&self) -> Vec<(usize, f64)> {
        let VectorOutput::Componentwise { saturation } = &self.output else {
            return Vec::new();
        };
        let d = self.d;
        (0..self.n())
            .flat_map(|i| {
                saturation
                    .kinks(i)
                    .into_iter()
                    .flatten()
                    .flat_map(move |v| (0..d).map(move |k| (i * d + k, v)))
            })
            .collect()
    }

    /// `p . x[., k]` for every component `k`, whatever the output map
    /// (`p^T L = 0`).
    fn linear_invariants(&self) -> Vec<LinearInvariant> {
        let Some(p) = self.invariant_weights() else {
            return Vec::new();
        };
        let d = self.d;
        let directed = self.graph().directed();
        (0..d)
            .map(|k| LinearInvariant {
                name: if directed {
                    format!("p . x[{k}]")
                } else {
                    format!("sum x[{k}]")
                },
                weights: (0..self.dim())
                    .map(|c| if c % d == k { p[c / d] } else { 0.0 })
                    .collect(),
                time_weights: None,
            })
            .collect()
    }

    /// `W = 2 sum_i p_i Psi_i(x_i)`.
    fn storage(&self, _t: f64, x: &[f64]) -> Option<f64> {
        let p = self.invariant_weights()?;
        let d = self.d;
        Some(
            2.0 * x
                .chunks_exact(d)
                .enumerate()
                .map(|(i, xi)| p[i] * self.potential(i, xi))
                .sum::<f64>(),
        )
    }

    /// `-W' = sum_ij p_i a_ij ||y_i - y_j||^2`.
    fn dissipation(&self, _t: f64, x: &[f64]) -> Option<f64> {
        let p = self.invariant_weights()?;
        let d = self.d;
        let mut y = vec![0.0; x.len()];
        for (i, (xi, yi)) in x.chunks_exact(d).zip(y.chunks_exact_mut(d)).enumerate() {
            self.output_of(i, xi, yi);
        }
        Some(
            self.graph()
                .adjacency()
                .triplet_iter()
                .map(|(i, j, &w)| {
                    let gap: f64 = (0..d).map(|k| (y[i * d + k] - y[j * d + k]).powi(2)).sum();
                    p[i] * w * gap
                })
                .sum(),
        )
    }

    /// Componentwise and homogeneous: every component's maximum over the
    /// agents never rises (the scalar result), so neither does the
    /// largest entry of the whole state; likewise the smallest. Not for
    /// the radial map, which does not preserve order per component.
    fn order_range(&self) -> Option<Range<usize>> {
        match &self.output {
            VectorOutput::Componentwise { saturation } if saturation.is_homogeneous() => {
                Some(0..self.dim())
            }
            _ => None,
        }
    }

    /// Linear from the moment every agent is inside the common linear
    /// region, on undirected graphs. Componentwise: every component in
    /// the common interval, which each component's Laplacian flow keeps.
    /// Radial: every `||x_i|| <= min_j s_j`; under `x' = -(L kron I) x`
    /// the largest `||x_i||` never rises (at a maximiser,
    /// `d/dt ||x_i||^2 / 2 = sum_j a_ij (x_i . x_j - ||x_i||^2) <= 0`), so
    /// no agent leaves that ball.
    fn linear_tail(&self, _t: f64, x: &[f64]) -> Option<LinearTail> {
        if self.graph().directed() || x.len() != self.dim() {
            return None;
        }
        let (lo, hi) = self.linear_region()?;
        let inside = if self.output.is_radial() {
            x.chunks_exact(self.d).all(|xi| norm(xi) <= hi)
        } else {
            x.iter().all(|&v| v >= lo && v <= hi)
        };
        let max_degree = self.graph().degrees().iter().copied().fold(0.0, f64::max);
        inside.then_some(LinearTail {
            radius: 2.0 * max_degree * (1.0 + 1e-12),
            flow: LinearFlow::Symmetric,
            rate: None,
        })
    }

    /// `-(L kron I_d) z`, in difference form.
    fn apply_linear(&self, _t: f64, z: &[f64], out: &mut [f64]) {
        let d = self.d;
        if z.len() != self.dim() || out.len() != self.dim() {
            out.fill(f64::NAN);
            return;
        }
        self.per_component(out, true, |k, first, chunk| {
            for (a, c) in chunk.iter_mut().enumerate() {
                *c = z[(first + a) * d + k];
            }
        });
    }

    /// `-(L kron I_d) blockdiag(J_i)`, with `J_i` the Jacobian of agent
    /// `i`'s output map. None where its assembly would not fit the memory
    /// budget.
    fn jacobian(&self, _t: f64, x: &[f64]) -> Option<CscMatrix<f64>> {
        let (n, d) = (self.n(), self.d);
        let a = self.graph().adjacency();
        let nnz = a
            .nnz()
            .saturating_add(n)
            .saturating_mul(d.saturating_mul(d));
        if x.len() != n * d || !crate::model::jacobian_fits(nnz) {
            return None;
        }
        let mut blocks = vec![0.0; n * d * d];
        for (i, (xi, b)) in x
            .chunks_exact(d)
            .zip(blocks.chunks_exact_mut(d * d))
            .enumerate()
        {
            self.output_jacobian(i, xi, b);
        }
        let mut coo = CooMatrix::new(n * d, n * d);
        let mut push = |i: usize, j: usize, w: f64| {
            for k in 0..d {
                for l in 0..d {
                    let v = blocks[j * d * d + k * d + l];
                    if v != 0.0 {
                        coo.push(i * d + k, j * d + l, w * v);
                    }
                }
            }
        };
        for (i, j, &w) in a.triplet_iter() {
            push(i, j, w);
        }
        for (i, &deg) in self.graph().degrees().iter().enumerate() {
            push(i, i, -deg);
        }
        Some(CscMatrix::from(&coo))
    }

    fn spectral_radius(&self, _t: f64) -> Option<f64> {
        self.lipschitz_bound()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn radial(s: f64) -> VectorOutput {
        VectorOutput::radial(Levels::Uniform(s)).unwrap()
    }

    #[test]
    fn componentwise_rhs_is_the_scalar_rhs_per_component_bit_for_bit() {
        let g = Graph::from_edges(
            4,
            &[(0, 1, 2.0), (1, 2, 1.0), (2, 3, 0.5), (3, 0, 1.5)],
            true,
        )
        .unwrap();
        let sat = Saturation::heterogeneous(vec![1.0, 0.5, 2.0, 0.8]).unwrap();
        let m =
            VectorIntegrator::new(g.clone(), 3, VectorOutput::componentwise(sat.clone())).unwrap();
        let scalar = SingleIntegrator::fixed(g, sat).unwrap();
        let x: Vec<f64> = (0..12).map(|c| ((c * 7) % 5) as f64 - 2.3).collect();
        let mut dx = vec![0.0; 12];
        m.rhs(0.0, &x, &mut dx);
        for k in 0..3 {
            let xk = m.component(&x, k).unwrap();
            let mut want = vec![0.0; 4];
            scalar.rhs(0.0, &xk, &mut want);
            assert_eq!(m.component(&dx, k).unwrap(), want);
        }
    }

    #[test]
    fn radial_output_projects_onto_the_ball() {
        let m = VectorIntegrator::new(Graph::path(2).unwrap(), 2, radial(1.0)).unwrap();
        let mut y = [0.0; 2];
        m.output_of(0, &[3.0, 4.0], &mut y);
        assert!(
            (y[0] - 0.6).abs() < 1e-15 && (y[1] - 0.8).abs() < 1e-15,
            "{y:?}"
        );
        m.output_of(0, &[0.3, -0.4], &mut y);
        assert_eq!(y, [0.3, -0.4]);
        // Huge entries do not overflow the norm.
        m.output_of(0, &[3e200, 4e200], &mut y);
        assert!((y[0] - 0.6).abs() < 1e-15 && (y[1] - 0.8).abs() < 1e-15);
        // x = (3, 4) and (0, 0.5): y = (0.6, 0.8), (0, 0.5).
        let mut dx = [0.0; 4];
        m.rhs(0.0, &[3.0, 4.0, 0.0, 0.5], &mut dx);
        let want = [-0.6, 0.5 - 0.8, 0.6, 0.8 - 0.5];
        for (a, b) in dx.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{dx:?}");
        }
    }

    #[test]
    fn radial_in_one_dimension_is_the_symmetric_clamp() {
        let g = Graph::ring(5, 1).unwrap();
        let levels = vec![1.0, 0.5, 2.0, 0.7, 1.2];
        let m = VectorIntegrator::new(
            g.clone(),
            1,
            VectorOutput::radial(Levels::PerAgent(levels.clone())).unwrap(),
        )
        .unwrap();
        let scalar =
            SingleIntegrator::fixed(g, Saturation::heterogeneous(levels).unwrap()).unwrap();
        let x = [3.0, -0.2, -5.0, 0.6, 1.1];
        let (mut a, mut b) = ([0.0; 5], [0.0; 5]);
        m.rhs(0.0, &x, &mut a);
        scalar.rhs(0.0, &x, &mut b);
        assert_eq!(a, b);
    }

    #[test]
    fn jacobians_match_differences_of_the_right_hand_side() {
        let directed =
            Graph::from_edges(3, &[(0, 1, 2.0), (1, 2, 1.0), (2, 0, 0.5)], true).unwrap();
        let outputs = [
            VectorOutput::componentwise(Saturation::symmetric(1.0).unwrap()),
            VectorOutput::componentwise(Saturation::smooth(Levels::Uniform(0.7)).unwrap()),
            radial(1.0),
            VectorOutput::radial(Levels::PerAgent(vec![0.5, 3.0, 1.0, 2.0])).unwrap(),
        ];
        for out in outputs {
            for g in [Graph::path(4).unwrap(), directed.clone()] {
                let Ok(m) = VectorIntegrator::new(g, 3, out.clone()) else {
                    continue; // per-agent levels for four agents on three
                };
                let dim = m.dim();
                let x: Vec<f64> = (0..dim)
                    .map(|c| [-2.0, 0.5, 0.9, -0.25, 1.7, -0.6, 0.3][c % 7])
                    .collect();
                let j = nalgebra::DMatrix::from(&m.jacobian(0.0, &x).unwrap());
                let fd = crate::model::tests::finite_difference_jacobian(&m, 0.0, &x);
                for (c, column) in fd.iter().enumerate() {
                    for (r, &fd) in column.iter().enumerate() {
                        assert!((j[(r, c)] - fd).abs() < 1e-7, "{out:?} ({r}, {c})");
                    }
                }
            }
        }
    }

    #[test]
    fn bad_shapes_and_sizes_are_refused() {
        let g = Graph::path(3).unwrap();
        let sat = VectorOutput::componentwise(Saturation::symmetric(1.0).unwrap());
        assert!(matches!(
            VectorIntegrator::new(g.clone(), 0, sat.clone()),
            Err(Error::Ode(crate::ode::Error::BadParameter {
                name: "dim",
                ..
            }))
        ));
        assert!(matches!(
            VectorIntegrator::new(g.clone(), usize::MAX / 2, sat.clone()),
            Err(Error::Ode(crate::ode::Error::BadParameter {
                name: "dim",
                ..
            }))
        ));
        let big = VectorIntegrator::new(g.clone(), usize::MAX / 8, sat.clone()).unwrap_err();
        assert!(big.to_string().contains("overflows"), "{big}");
        assert!(matches!(
            VectorIntegrator::new(g.clone(), 1 << 40, sat),
            Err(Error::Ode(crate::ode::Error::MemoryBudget { .. }))
        ));
        let bad = VectorOutput::Radial {
            levels: Levels::PerAgent(vec![1.0, 2.0]),
        };
        assert!(VectorIntegrator::new(g.clone(), 2, bad).is_err());
        assert!(VectorOutput::radial(Levels::Uniform(-1.0)).is_err());
        let m = VectorIntegrator::new(g, 2, radial(1.0)).unwrap();
        let mut dx = vec![0.0; 5];
        m.rhs(0.0, &[0.0; 5], &mut dx);
        assert!(dx.iter().all(|v| v.is_nan()));
        assert!(m.component(&[0.0; 6], 2).is_err());
    }

    #[test]
    fn serde_round_trips_and_refuses_bad_data() {
        for out in [
            radial(0.5),
            VectorOutput::componentwise(Saturation::heterogeneous(vec![1.0, 2.0, 3.0]).unwrap()),
        ] {
            let m = VectorIntegrator::new(Graph::path(3).unwrap(), 2, out).unwrap();
            let s = toml::to_string(&m).unwrap();
            let back: VectorIntegrator = toml::from_str(&s).unwrap();
            assert_eq!(back, m);
        }
        let m = VectorIntegrator::new(Graph::path(3).unwrap(), 2, radial(0.5)).unwrap();
        let s = toml::to_string(&m).unwrap().replace("dim = 2", "dim = 0");
        assert!(s.contains("dim = 0"));
        assert!(toml::from_str::<VectorIntegrator>(&s).is_err());
    }
}
