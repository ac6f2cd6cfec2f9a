//! Named test problems: one set, shared by the tests, the criterion benches
//! and `benches/compare.py` (as diffsol's `test_models` is).
//!
//! Each [`Problem`] gives a model, an initial state, a span and, where one
//! exists, a [`Reference`]: the closed form, or what the paper's theorem says
//! (from [`crate::theory::predict`]). Where a problem is also a scenario
//! file of the paper (`examples/scenarios/*.toml`, shipped with the Python
//! package as `satcons/scenarios`), it has that file's name, and the file
//! builds the identical problem, bit for bit: that is how the Python side
//! (`benches/compare.py`, the Python tests' `small_case`) draws on the same
//! problems (a test in `tests/it/problems.rs` holds the two together).
//!
//! | name | what | span | reference |
//! |---|---|---|---|
//! | `fig2a` | Section 6.1: ER(50, 0.08, seed 1135), s = 1, mean x0 = -0.9821 | [0, 150] | Theorem 3.1: consensus on -0.9821 |
//! | `fig2b` = [`small_case`] | the same graph and draws, mean x0 = 1.306 | [0, 150] | Theorem 3.1: no consensus, limits |
//! | `fig3a` | heterogeneous levels in [1, 7], mean x0 = -0.9821 | [0, 400] | Theorem 3.1: consensus |
//! | `fig3b` | heterogeneous levels in [1, 7], mean x0 = 1.306 | [0, 400] | Theorem 3.1: no consensus |
//! | `regular6` | [`regular`]: random 6-regular graph of `n` agents, s = 1 | [0, 0.2] | Theorem 3.1: consensus on 0.3 |
//! | `grid` | [`grid`]: a lattice, s = 1, x0 uniform on [-5, 5] (seed 0) shifted to a mean | given | Theorem 3.1 |
//! | `arenstorf` | the restricted three-body orbit (Hairer I, §II.0) | one period | `x(T) = x0` |
//! | `smooth` | `x' = cos(t) x` and a harmonic oscillator | [0, 10] | closed form |
//!
//! ```
//! use satcons_core::problems;
//! use satcons_core::ode::{solve, Options};
//! let p = problems::small_case().unwrap();
//! assert_eq!((p.name, p.model.n(), p.t_span), ("fig2b", 50, (0.0, 150.0)));
//! let sol = solve(&p.model, (0.0, 10.0), &p.x0, &Options::default()).unwrap();
//! assert!(sol.success());
//! let pred = p.prediction().unwrap();
//! assert_eq!(pred.consensus, Some(false)); // mean x0 = 1.306 > s = 1
//! ```

use crate::error::Result;
use crate::graph::Graph;
use crate::model::{Model, SingleIntegrator};
use crate::ode::OdeSystem;
use crate::rng::Draw;
use crate::saturation::Saturation;
use crate::theory::{predict, Prediction};

/// A named problem: a model, where it starts, over what span, and what the
/// answer is known to be.
#[derive(Debug, Clone)]
pub struct Problem<M> {
    /// Its name (the scenario file's, where there is one).
    pub name: &'static str,
    /// One line on what it is.
    pub description: &'static str,
    /// The system.
    pub model: M,
    /// The initial state.
    pub x0: Vec<f64>,
    /// The span it is posed on.
    pub t_span: (f64, f64),
    /// What the answer is known to be, if anything is.
    pub reference: Option<Reference>,
}

/// What is known of a problem's answer.
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    /// The exact state at the end of the span.
    Exact(Vec<f64>),
    /// What the paper's theorems predict (consensus or not, the decision
    /// value, the limits known in closed form).
    Theorem(Prediction),
}

impl<M> Problem<M> {
    /// The theorem's prediction, if that is the reference.
    pub fn prediction(&self) -> Option<&Prediction> {
        match &self.reference {
            Some(Reference::Theorem(p)) => Some(p),
            _ => None,
        }
    }

    /// The exact final state, if that is the reference.
    pub fn exact_final(&self) -> Option<&[f64]> {
        match &self.reference {
            Some(Reference::Exact(x)) => Some(x),
            _ => None,
        }
    }
}

/// `n` uniform draws on `[lo, hi)` from [`Draw::new`]`(seed)`, shifted so
/// that their mean is `mean`: the scenario files' `[initial] kind =
/// "uniform"` with `mean`, the same arithmetic, so the same bits.
pub fn uniform_state(n: usize, lo: f64, hi: f64, mean: f64, seed: u64) -> Vec<f64> {
    let mut d = Draw::new(seed);
    let mut x: Vec<f64> = (0..n).map(|_| d.uniform_in(lo, hi)).collect();
    let m = x.iter().sum::<f64>() / n.max(1) as f64;
    for v in &mut x {
        *v += mean - m;
    }
    x
}

/// The graph of the paper's Section 6.1: G(50, 0.08) drawn with seed 1135,
/// `lambda_2 = 0.5331`, `lambda_50 = 12.3237` (the paper's 0.5327 and
/// 12.3631; found by `examples/find_paper_graph.rs`).
///
/// # Errors
/// None in practice (the parameters are valid); the generator's `Result`.
pub fn paper_graph() -> Result<Graph> {
    Graph::erdos_renyi(50, 0.08, 1135)
}

/// The heterogeneous levels of Figs. 3(a) and 3(b): uniform on [1, 7]
/// (numpy `default_rng(7)`), rounded to three decimals, three set to 1.
pub const PAPER_LEVELS: [f64; 50] = [
    4.751, 6.383, 5.654, 2.351, 2.801, 6.241, 1.032, 5.927, 5.782, 3.808, 2.818, 2.671, 2.529,
    3.67, 4.027, 4.321, 6.973, 1.0, 4.733, 6.934, 2.292, 1.961, 4.675, 1.264, 1.214, 4.089, 3.797,
    6.503, 4.775, 4.085, 3.981, 2.485, 1.0, 2.154, 5.152, 2.204, 3.217, 1.022, 5.98, 1.927, 2.606,
    6.282, 4.059, 6.083, 4.838, 5.451, 1.549, 4.247, 4.047, 1.0,
];

/// The mean of x0 in Figs. 2(a) and 3(a) (consensus).
pub const PAPER_MEAN_CONSENSUS: f64 = -0.9821;
/// The mean of x0 in Figs. 2(b) and 3(b) (no consensus).
pub const PAPER_MEAN_NO_CONSENSUS: f64 = 1.306;

/// A single-integrator problem on `g` with reference `predict`'s answer.
fn consensus_problem(
    name: &'static str,
    description: &'static str,
    model: SingleIntegrator,
    x0: Vec<f64>,
    t_span: (f64, f64),
) -> Result<Problem<SingleIntegrator>> {
    let pred = predict(&Model::from(model.clone()), &x0)?;
    Ok(Problem {
        name,
        description,
        model,
        x0,
        t_span,
        reference: Some(Reference::Theorem(pred)),
    })
}

/// A Section 6.1 problem: the paper's graph, x0 uniform on [-10, 10] (seed
/// 2024) shifted to `mean`.
fn section_6_1(
    name: &'static str,
    description: &'static str,
    sat: Saturation,
    mean: f64,
    t1: f64,
) -> Result<Problem<SingleIntegrator>> {
    let model = SingleIntegrator::fixed(paper_graph()?, sat)?;
    let x0 = uniform_state(50, -10.0, 10.0, mean, 2024);
    consensus_problem(name, description, model, x0, (0.0, t1))
}

/// Fig. 2(a): the paper's graph, s = 1, mean x0 = -0.9821, t in [0, 150]
/// (`examples/scenarios/fig2a.toml`). Theorem 3.1: consensus on the mean.
///
/// # Errors
/// None in practice; the constructors' `Result`.
pub fn paper_fig2a() -> Result<Problem<SingleIntegrator>> {
    section_6_1(
        "fig2a",
        "Section 6.1: ER(50, 0.08, seed 1135), homogeneous s = 1, mean x0 = -0.9821",
        Saturation::symmetric(1.0)?,
        PAPER_MEAN_CONSENSUS,
        150.0,
    )
}

/// Fig. 2(b): the paper's graph, s = 1, mean x0 = 1.306, t in [0, 150]
/// (`examples/scenarios/fig2b.toml`). Theorem 3.1: no consensus (the mean
/// exceeds s); the conserved mean and the closed-form limits are in the
/// prediction.
///
/// # Errors
/// None in practice; the constructors' `Result`.
pub fn paper_fig2b() -> Result<Problem<SingleIntegrator>> {
    section_6_1(
        "fig2b",
        "Section 6.1: ER(50, 0.08, seed 1135), homogeneous s = 1, mean x0 = 1.306",
        Saturation::symmetric(1.0)?,
        PAPER_MEAN_NO_CONSENSUS,
        150.0,
    )
}

/// Fig. 3(a): the paper's graph, the levels [`PAPER_LEVELS`], mean x0 =
/// -0.9821, t in [0, 400] (`examples/scenarios/fig3a.toml`).
///
/// # Errors
/// None in practice; the constructors' `Result`.
pub fn paper_fig3a() -> Result<Problem<SingleIntegrator>> {
    section_6_1(
        "fig3a",
        "Section 6.1: ER(50, 0.08, seed 1135), heterogeneous levels in [1, 7], mean x0 = -0.9821",
        Saturation::heterogeneous(PAPER_LEVELS.to_vec())?,
        PAPER_MEAN_CONSENSUS,
        400.0,
    )
}

/// Fig. 3(b): the paper's graph, the levels [`PAPER_LEVELS`], mean x0 =
/// 1.306, t in [0, 400] (`examples/scenarios/fig3b.toml`).
///
/// # Errors
/// None in practice; the constructors' `Result`.
pub fn paper_fig3b() -> Result<Problem<SingleIntegrator>> {
    section_6_1(
        "fig3b",
        "Section 6.1: ER(50, 0.08, seed 1135), heterogeneous levels in [1, 7], mean x0 = 1.306",
        Saturation::heterogeneous(PAPER_LEVELS.to_vec())?,
        PAPER_MEAN_NO_CONSENSUS,
        400.0,
    )
}

/// The small case: the problem the benches and tests mean by it, Fig. 2(b)
/// ([`paper_fig2b`]): 50 agents, no consensus, t in [0, 150].
///
/// # Errors
/// None in practice; the constructors' `Result`.
pub fn small_case() -> Result<Problem<SingleIntegrator>> {
    paper_fig2b()
}

/// `regular6`: a random 6-regular graph of `n` agents (seed 1), s = 1, x0
/// uniform on [-5, 5] (seed 0) shifted to mean 0.3, t in [0, 0.2] (ten steps
/// of 0.02 in the benches). Theorem 3.1: consensus on 0.3.
///
/// # Errors
/// The generator's, for `n` with no 6-regular graph (`n <= 6`) or one
/// beyond the memory budget.
pub fn regular(n: usize) -> Result<Problem<SingleIntegrator>> {
    let g = Graph::random_regular(6, n, 1)?;
    let model = SingleIntegrator::fixed(g, Saturation::symmetric(1.0)?)?;
    let x0 = uniform_state(n, -5.0, 5.0, 0.3, 0);
    consensus_problem(
        "regular6",
        "random 6-regular graph (seed 1), s = 1, x0 uniform on [-5, 5] (seed 0), mean 0.3",
        model,
        x0,
        (0.0, 0.2),
    )
}

/// `grid`: the `shape` lattice ([`Graph::grid`]), s = 1, x0 uniform on
/// [-5, 5] (seed 0) shifted to `mean`, t in [0, `t_end`]. The geometric
/// network where an explicit method is stability-bound: `lambda_max` near
/// `4 d` for `d` axes while `lambda_2 = 2 - 2 cos(pi / side)` is small.
/// Theorem 3.1: consensus on `mean` when `|mean| < 1`, otherwise not.
///
/// # Errors
/// A shape [`Graph::grid`] refuses, or beyond the memory budget.
pub fn grid(shape: &[usize], mean: f64, t_end: f64) -> Result<Problem<SingleIntegrator>> {
    let g = Graph::grid(shape)?;
    let n = g.n();
    let model = SingleIntegrator::fixed(g, Saturation::symmetric(1.0)?)?;
    let x0 = uniform_state(n, -5.0, 5.0, mean, 0);
    consensus_problem(
        "grid",
        "rectangular lattice, s = 1, x0 uniform on [-5, 5] (seed 0) shifted to the mean",
        model,
        x0,
        (0.0, t_end),
    )
}

/// The restricted three-body Arenstorf orbit (Hairer, Nørsett & Wanner,
/// vol. I, §II.0): periodic with [`ARENSTORF_PERIOD`].
#[derive(Debug, Clone, Copy, Default)]
pub struct Arenstorf;

/// The period of the Arenstorf orbit.
#[allow(clippy::excessive_precision)]
pub const ARENSTORF_PERIOD: f64 = 17.065_216_560_157_962_558_891_720_624_9;
/// Its initial state `(x, y, x', y')`.
#[allow(clippy::excessive_precision)] // the value as Hairer prints it
pub const ARENSTORF_X0: [f64; 4] = [0.994, 0.0, 0.0, -2.001_585_106_379_082_522_405_378_622_23];

impl OdeSystem for Arenstorf {
    fn dim(&self) -> usize {
        4
    }
    /// Other lengths than 4 give NaN.
    fn rhs(&self, _t: f64, y: &[f64], f: &mut [f64]) {
        if let (&[y0, y1, y2, y3], [f0, f1, f2, f3]) = (y, &mut *f) {
            let mu = 0.012_277_471;
            let mup = 1.0 - mu;
            let r1 = ((y0 + mu).powi(2) + y1 * y1).powf(1.5);
            let r2 = ((y0 - mup).powi(2) + y1 * y1).powf(1.5);
            *f0 = y2;
            *f1 = y3;
            *f2 = y0 + 2.0 * y3 - mup * (y0 + mu) / r1 - mu * (y0 - mup) / r2;
            *f3 = y1 - 2.0 * y2 - mup * y1 / r1 - mu * y1 / r2;
            return;
        }
        f.fill(f64::NAN);
    }
}

/// `arenstorf`: one period of [`Arenstorf`]; the orbit closes, so the exact
/// final state is `x0`.
pub fn arenstorf() -> Problem<Arenstorf> {
    Problem {
        name: "arenstorf",
        description: "the restricted three-body Arenstorf orbit over one period (Hairer I, II.0)",
        model: Arenstorf,
        x0: ARENSTORF_X0.to_vec(),
        t_span: (0.0, ARENSTORF_PERIOD),
        reference: Some(Reference::Exact(ARENSTORF_X0.to_vec())),
    }
}

/// A smooth problem with a closed form ([`Smooth::exact`]): `x' = cos(t) x`
/// (so `x = exp(sin t)`) and a harmonic oscillator.
#[derive(Debug, Clone, Copy, Default)]
pub struct Smooth;

impl OdeSystem for Smooth {
    fn dim(&self) -> usize {
        3
    }
    /// Other lengths than 3 give NaN.
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        if let (&[x0, x1, x2], [d0, d1, d2]) = (x, &mut *dx) {
            *d0 = t.cos() * x0;
            *d1 = x2;
            *d2 = -x1;
            return;
        }
        dx.fill(f64::NAN);
    }
}

impl Smooth {
    /// The initial state at `t = 0`.
    pub const X0: [f64; 3] = [1.0, 0.0, 1.0];

    /// The exact solution at `t`.
    pub fn exact(t: f64) -> [f64; 3] {
        [t.sin().exp(), t.sin(), t.cos()]
    }
}

/// `smooth`: [`Smooth`] on [0, 10] with its closed form.
pub fn smooth() -> Problem<Smooth> {
    let t1 = 10.0;
    Problem {
        name: "smooth",
        description: "x' = cos(t) x and a harmonic oscillator, with their closed form",
        model: Smooth,
        x0: Smooth::X0.to_vec(),
        t_span: (0.0, t1),
        reference: Some(Reference::Exact(Smooth::exact(t1).to_vec())),
    }
}
