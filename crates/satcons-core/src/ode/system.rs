//! The problem side of the integrator: what a system must say about itself.

use std::ops::Range;

use nalgebra_sparse::CscMatrix;

use crate::ode::linalg::sums::dot_and_scale;

/// A linear first integral `c(t, x) = (w + t w_t) . x` that the exact flow
/// keeps constant (for example `sum x_i`, or `sum x_i - t sum v_i`).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearInvariant {
    /// A short name for reports (`"sum x"`).
    pub name: String,
    /// The constant weights `w`.
    pub weights: Vec<f64>,
    /// Weights multiplied by `t`, if the invariant depends on time.
    pub time_weights: Option<Vec<f64>>,
}

impl LinearInvariant {
    /// `(value, scale)` at `(t, x)`: the value and `sum |w_i(t) x_i|`, the
    /// size to which round-off is compared.
    pub fn eval(&self, t: f64, x: &[f64]) -> (f64, f64) {
        let [v, s] = match &self.time_weights {
            None => dot_and_scale(&self.weights, x),
            Some(tw) => {
                let n = self.weights.len().min(x.len()).min(tw.len());
                let (w, tw, x) = (&self.weights[..n], &tw[..n], &x[..n]);
                let (mut v, mut s) = (0.0, 0.0);
                for i in 0..n {
                    let p = (w[i] + t * tw[i]) * x[i];
                    v += p;
                    s += p.abs();
                }
                [v, s]
            }
        };
        (v, s)
    }
}

/// What [`OdeSystem::linear_tail`] proves about the rest of a flow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearTail {
    /// An upper bound on the spectral radius of `M` (with a `rate`, of
    /// `M0`).
    pub radius: f64,
    /// What kind of matrix `M` (or `M0`) is.
    pub flow: LinearFlow,
    /// Where the matrix varies with time through one scalar rate, `M(t) =
    /// f(t) M0` up to the next breakpoint: the rate `f`, and a time `base`
    /// before that breakpoint with `f(base) > 0`, at which
    /// [`OdeSystem::apply_linear`] and [`OdeSystem::jacobian`] give
    /// `f(base) M0`. Then `x(t) = exp((F(t) - F(s)) M0) x(s)` with `F` an
    /// antiderivative of `f`, exactly.
    pub rate: Option<(Rate, f64)>,
}

/// A rate `f(t) = offset + amplitude sin(omega t + phase)`, nonnegative.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rate {
    /// The mean.
    pub offset: f64,
    /// The amplitude.
    pub amplitude: f64,
    /// The angular frequency.
    pub omega: f64,
    /// The phase.
    pub phase: f64,
}

impl Rate {
    /// `f(t)`.
    pub fn at(&self, t: f64) -> f64 {
        self.offset + self.amplitude * (self.omega * t + self.phase).sin()
    }

    /// `int_a^b f`, with the difference of cosines in product form, which
    /// keeps its relative accuracy over short intervals.
    ///
    /// ```
    /// use satcons_core::ode::Rate;
    /// let f = Rate { offset: 1.0, amplitude: 0.5, omega: 2.0, phase: 0.3 };
    /// let (a, b) = (0.7, 0.7 + 1e-9);
    /// // The midpoint rule errs by (b - a)^3 |f''| / 24 here: nothing.
    /// let exact = (b - a) * f.at(0.5 * (a + b));
    /// assert!((f.integral(a, b) - exact).abs() < 1e-14 * exact);
    /// ```
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        let w = self.omega;
        if w == 0.0 {
            return self.at(0.0) * (b - a);
        }
        self.offset * (b - a)
            + 2.0 * self.amplitude / w
                * (w * 0.5 * (a + b) + self.phase).sin()
                * (w * 0.5 * (b - a)).sin()
    }

    /// Bounds on the absolute values of `f` and of its first three
    /// derivatives, over all time.
    pub fn derivative_bounds(&self) -> [f64; 4] {
        let (a, w) = (self.amplitude.abs(), self.omega.abs());
        [self.offset.abs() + a, a * w, a * w * w, a * w * w * w]
    }
}

/// The kinds of linear flow `x' = M x` the linear tail propagates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinearFlow {
    /// `M` symmetric and negative semidefinite (minus an undirected
    /// Laplacian). Every [`LinearInvariant`] without time weights is in its
    /// kernel.
    Symmetric,
    /// `M` with nonnegative off-diagonal entries and zero row sums (minus
    /// the Laplacian of a directed graph), so that `exp(t M)` is a
    /// stochastic matrix. The tail propagates it only where the system
    /// gives its left null vector as a [`LinearInvariant`] without time
    /// weights.
    Stochastic,
}

/// A right-hand side `x' = f(t, x)` together with what the integrator needs
/// to treat it well. Only [`OdeSystem::dim`] and [`OdeSystem::rhs`] are
/// required; everything else has a default that declares nothing.
pub trait OdeSystem: Sync {
    /// Number of state components.
    fn dim(&self) -> usize;

    /// Writes `f(t, x)` into `dx` (both of length [`OdeSystem::dim`]). Must
    /// not allocate: it is called six times per step.
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]);

    /// The first time strictly after `after` where `f` is discontinuous in
    /// `t`, if any; the integrator lands on each exactly, asking for the next
    /// one when it passes one (so a system may have as many as it likes: none
    /// is listed up front). At a breakpoint `f` is taken to be
    /// right-continuous: a step ending there evaluates its last stages just
    /// before it. An answer that is not after `after` is ignored.
    fn next_breakpoint(&self, _after: f64) -> Option<f64> {
        None
    }

    /// The shortest gap between consecutive breakpoints in `[t0, t1]`, when
    /// there are any there. The integrator refuses a span where this is
    /// below its time resolution (it could not step from one to the next).
    fn breakpoint_gap(&self, _t0: f64, _t1: f64) -> Option<f64> {
        None
    }

    /// How fast the state can move from `x` at time `t` on, given `dx = f(t, x)`:
    /// the steady-state test stops only when this is at most its tolerance.
    /// The default, `||dx||_inf`, is right for a system that does not change
    /// with time. A time-varying one must bound what any later right-hand
    /// side would do at `x` (for a switching graph: every edge that can become
    /// active, at its largest weight), since `f(t, x) = 0` at one instant says
    /// nothing about the next segment.
    fn motion_bound(&self, _t: f64, _x: &[f64], dx: &[f64]) -> f64 {
        dx.iter().fold(0.0, |m: f64, v| m.max(v.abs()))
    }

    /// A bound on the Lipschitz constant of `f` in `x` (max norm), if known.
    /// Errors of size `atol + rtol |x|` in the state move `f` by up to this
    /// times as much, so a steady-state tolerance below that cannot be told
    /// apart from noise.
    fn lipschitz_bound(&self) -> Option<f64> {
        None
    }

    /// Kinks of `f` in the state: `(component, value)` pairs such that `f` is
    /// not smooth where `x[component] = value` (for a saturation, `x_i = ±s_i`).
    fn kinks(&self) -> Vec<(usize, f64)> {
        Vec::new()
    }

    /// For each component, a bound on how much any entry of its column of
    /// the Jacobian `df/dx` changes across one of its
    /// [`OdeSystem::kinks`], if known (one value per component). A step
    /// across a kink errs by about this times the kinked component's speed
    /// times `h^2`, far more than an embedded error estimate sees; with the
    /// bounds the integrator accepts the crossings whose error is within
    /// the tolerance and lands on the others (see [`crate::ode`]), without
    /// them it lands on every one.
    fn kink_jumps(&self) -> Option<Vec<f64>> {
        None
    }

    /// Adds `scale` times `(J_after - J_before) e_c` to `out`: the change
    /// of column `c` of the Jacobian `df/dx` where `x[c]` crosses its kink
    /// at `value` (one of [`OdeSystem::kinks`]) upwards (`rising`) or
    /// downwards, at time `t`. With it the integrator removes the leading
    /// error of a step across the kink instead of shortening the step (see
    /// [`crate::ode`]). Answers `false`, adding nothing, where the change is
    /// not known (the default). Called once per crossing: it should not
    /// allocate, beyond an index a system builds once on first use.
    fn add_kink_column(
        &self,
        _t: f64,
        _c: usize,
        _value: f64,
        _rising: bool,
        _scale: f64,
        _out: &mut [f64],
    ) -> bool {
        false
    }

    /// Linear first integrals of the exact flow.
    fn linear_invariants(&self) -> Vec<LinearInvariant> {
        Vec::new()
    }

    /// A storage (Lyapunov) function `W(t, x)` that never rises along the flow.
    fn storage(&self, _t: f64, _x: &[f64]) -> Option<f64> {
        None
    }

    /// The dissipation `-dW/dt >= 0` at `(t, x)`, for the energy balance.
    fn dissipation(&self, _t: f64, _x: &[f64]) -> Option<f64> {
        None
    }

    /// Components whose maximum never rises and whose minimum never falls.
    fn order_range(&self) -> Option<Range<usize>> {
        None
    }

    /// Whether the rest of the flow from `(t, x)`, up to the next
    /// breakpoint, is provably the linear flow `x' = M x` of a constant `M`
    /// (the one of [`OdeSystem::apply_linear`]) of one of the kinds of
    /// [`LinearFlow`]: then the integrator may propagate the state exactly
    /// instead of stepping. Answer only where it is proven for every state
    /// the exact flow reaches (for consensus: every agent inside the linear
    /// region common to all, which the flow cannot leave because a
    /// Laplacian flow never raises its maximum nor lowers its minimum). The
    /// default proves nothing.
    fn linear_tail(&self, _t: f64, _x: &[f64]) -> Option<LinearTail> {
        None
    }

    /// `out = M z` for the `M` of [`OdeSystem::linear_tail`] at `t`, for
    /// any `z` (also far outside the states the flow reaches: the
    /// propagator's intermediate vectors are). Called only where
    /// `linear_tail` answered; the default is `rhs`, right only for a
    /// system that is linear everywhere.
    fn apply_linear(&self, t: f64, z: &[f64], out: &mut [f64]) {
        self.rhs(t, z, out);
    }

    /// The Jacobian `df/dx` at `(t, x)` as a sparse matrix, if the system
    /// can give one (an implicit method factors it; the linear tail takes
    /// it as `M` where [`OdeSystem::linear_tail`] answered). Where `f` has a
    /// kink at `x`, either one-sided Jacobian. The default gives none.
    fn jacobian(&self, _t: f64, _x: &[f64]) -> Option<CscMatrix<f64>> {
        None
    }

    /// An upper bound on the spectral radius of the Jacobian `df/dx`, valid
    /// at every state for `t` and until the next breakpoint after it, if
    /// known. A stabilised explicit method (see [`crate::ode::solve_rkc`])
    /// sizes its stability interval from it; without one it estimates the
    /// radius by a power iteration on `f`. Too small a bound makes its steps
    /// unstable, too large wastes stages.
    fn spectral_radius(&self, _t: f64) -> Option<f64> {
        None
    }

    /// Whether the Jacobian's eigenvalues are real and nonpositive at every
    /// state (for consensus on an undirected graph, `-L diag(sigma')` is
    /// similar to a symmetric negative semidefinite matrix): where they
    /// are, the automatic method may go on with the stabilised explicit
    /// method when Dormand–Prince finds the problem stiff. The default
    /// claims nothing.
    fn real_spectrum(&self) -> bool {
        false
    }
}
