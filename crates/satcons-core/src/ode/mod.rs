//! The integrator. It knows nothing of graphs: a problem is anything that
//! implements [`OdeSystem`]. One driver (the step loop, in `run.rs`, whose
//! module docs write down the contract a method keeps) runs the methods of
//! [`Method`]: Dormand–Prince 5(4), the stabilised explicit RKC
//! ([`solve_rkc`]), the linearly implicit RODAS ([`solve_rodas`]), and
//! under [`Method::Auto`] the exact linear tail and the switches between
//! them. The memory budget ([`limits`]), interrupt polling ([`interrupt`])
//! and the linear algebra ([`linalg`]) live here too, and the rest of the
//! crate uses them from here.
//!
//! Dormand–Prince and its defaults follow Hairer's DOPRI5 (Hairer, Nørsett & Wanner,
//! *Solving ODEs I*, 2nd ed., §II.4–II.6): FSAL stages, the PI (Lund)
//! controller, `hinit`, Shampine's 4th-order dense output and the
//! `h * lambda > 3.25` stiffness test. On top of it: exact stops at declared
//! breakpoints, optional location of declared kinks, and invariant monitors.
//!
//! # The exact linear tail, on by default
//!
//! Under [`Method::Auto`] the run asks the system, after every accepted
//! step, whether the rest of its flow is provably linear
//! ([`OdeSystem::linear_tail`]); from the first state where it is, steps are
//! taken with the Chebyshev propagator of `exp(h M)` ([`expmv`]), or on long
//! horizons the shift-and-invert Krylov one ([`shift_invert`]), or for a
//! directed flow shift-and-invert Arnoldi ([`arnoldi`]), which have no
//! stability limit (`docs/linear-tail.md` has the argument and the step
//! rule). A system that never says so is integrated by Dormand–Prince alone,
//! bit for bit as under [`Method::Dopri5`], unless its stiffness test fires:
//! on a system whose Jacobian has a real spectrum
//! ([`OdeSystem::real_spectrum`]: consensus on undirected graphs) the run
//! then goes on with RKC ([`solve_rkc`]), and on to the linear tail where
//! that is proven. The tail is a stepper of its own, which hands the run
//! back to Dormand–Prince where it cannot go on. The steppers take turns on one run (one output, one
//! invariant monitor, one step limit and budget); [`Solution::method`] names
//! them and when each took over.
//!
//! # Error control across kinks
//!
//! Dormand–Prince's embedded estimate assumes a smooth right-hand side. A
//! step across a kink (for a saturation, `x_i = ±s_i`, where the slope of
//! `f` along the solution jumps by `delta`) errs by about `e(theta) delta
//! h^2`, with `e` up to 0.023 depending on where in the step the kink lies;
//! the embedded estimate responds to the same kink 10 to 85 times more
//! weakly (`tableau::ramp_error` has the model). Left alone, a saturated
//! network's error runs 100 to 7000 times past `rtol`.
//!
//! With [`StepControl::locate_kinks`] (the default) every accepted step is
//! checked for crossings of the system's kinks ([`OdeSystem::kinks`]): each
//! is located by Illinois regula falsi on the dense output and its error
//! estimated from the model above, the bound on the Jacobian's jump
//! ([`OdeSystem::kink_jumps`]) and the component's speed. Crossings within
//! the tolerance are kept, and the next step is sized so that its own stay
//! so; at the first that is not, the step is shortened to end there (one
//! extra step). A system without a jump bound lands on every crossing.
//! Where the system also gives the Jacobian's change across the kink
//! ([`OdeSystem::add_kink_column`]) and its Lipschitz bound `lambda`, a kept
//! crossing's leading error is removed from the step's end (and `f` is
//! evaluated there again) in steps with `4 h lambda < 1`; what is left is
//! taken as `4 h lambda` of it, so such crossings are sized as `h^3`
//! rather than `h^2`. The embedded estimate's own response to those
//! crossings (`tableau::embedded_ramp_response`) is taken out of it before
//! its norm, so that it judges the smooth part of the error alone.
//! With [`ErrorNorm::Max`] (the default) every component's error is held to
//! its tolerance, not their root mean square: the error of a step on a
//! network sits in the few agents that cross a level. `docs/accuracy.md`
//! has the measurements; `locate_kinks = false` with [`ErrorNorm::Rms`] is
//! Hairer's `dopri5.f` step for step.
//!
//! # Steady state
//!
//! With [`Monitors::steady_tol`] a run stops once the state can no longer
//! move by more than the tolerance, held for [`STEADY_HOLD`] accepted steps
//! in a row so that a passing zero of `x'` does not end it. What "can no
//! longer move" means is the system's to say
//! ([`OdeSystem::motion_bound`]): for a system that does not change with
//! time it is `||x'||_inf`; for a consensus network on a switching graph it
//! is the motion that any edge of any segment, at its largest weight, would
//! cause. That is sound because of the theory of time-varying graphs
//! (Theorem 4.1; `docs/theory.md`): only the edges that are active often
//! enough (integral connectivity) move the state, and each of them is in the
//! bound, so a state where none of them moves it is at rest for every
//! segment to come,
//! whereas `x' = 0` at one instant (the active edge joins two agents that
//! already agree) says nothing about the next segment.
//!
//! ```
//! use satcons_core::ode::{solve, OdeSystem, Options};
//! struct Decay;
//! impl OdeSystem for Decay {
//!     fn dim(&self) -> usize { 1 }
//!     fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) { dx[0] = -x[0]; }
//! }
//! let opts = Options { rtol: 1e-9, atol: 1e-12, ..Options::default() };
//! let sol = solve(&Decay, (0.0, 1.0), &[1.0], &opts).unwrap();
//! assert!((sol.last()[0] - (-1.0f64).exp()).abs() < 1e-9);
//! assert!(sol.stats.nfev > 0 && sol.success());
//! ```

mod auto;
mod common;
mod dopri5;
pub mod error;
pub mod interrupt;
pub mod limits;
pub mod linalg;
mod linear_tail;
pub mod monitor;
mod options;
pub mod rkc;
pub mod rodas;
mod run;
mod settings;
mod solution;
mod system;
mod tableau;

pub use common::{check_breakpoint_gap, steady_floor, STEADY_HOLD};
pub use error::{Error, Result};
pub use linalg::{arnoldi, expmv, shift_invert};
pub use options::{
    ErrorNorm, Limits, Method, Monitors, Options, Output, StepControl, RKC_RTOL, RKC_TIGHTER,
};
pub use rkc::solve_rkc;
pub use rodas::solve_rodas;
pub use settings::{Setting, SettingProblem};
pub use solution::{DenseOutput, Solution, Stats, StopReason, EVALUATIONS_PER_STEP};
pub use system::{LinearFlow, LinearInvariant, LinearTail, OdeSystem, Rate};

/// Integrates `sys` over `span` from `x0` with the integrator of
/// `opts.method` (see [`Method`]): Dormand–Prince, with the exact linear tail
/// under [`Method::Auto`], [`solve_rkc`] or [`solve_rodas`].
///
/// # Errors
/// An empty system, `x0` of the wrong length or not finite, a span that is
/// not finite or not increasing, a bad option, breakpoints closer than the
/// time resolution, or work vectors beyond the memory budget. A run that
/// starts returns a [`Solution`] whatever happens next: how it ended is its
/// [`StopReason`].
pub fn solve<S: OdeSystem + ?Sized>(
    sys: &S,
    span: (f64, f64),
    x0: &[f64],
    opts: &Options,
) -> Result<Solution> {
    match opts.method {
        Method::Auto => auto::solve_auto(sys, span, x0, opts),
        Method::Dopri5 => dopri5::solve_dopri5(sys, span, x0, opts),
        Method::Rkc => solve_rkc(sys, span, x0, opts),
        Method::Rodas => solve_rodas(sys, span, x0, opts),
    }
}

#[cfg(test)]
mod stands_alone {
    /// Every `crate::` path in `ode/` outside its tests names `crate::ode`:
    /// the integrator imports nothing of graphs, models or analysis.
    #[test]
    fn the_integrator_imports_nothing_from_the_rest_of_the_crate() {
        fn visit(dir: &std::path::Path, bad: &mut Vec<String>) {
            for entry in std::fs::read_dir(dir).expect("ode/ is readable") {
                let path = entry.expect("a directory entry").path();
                if path.is_dir() {
                    visit(&path, bad);
                    continue;
                }
                let text = std::fs::read_to_string(&path).expect("a source file");
                // Test modules may build graphs and models to drive a run.
                let code = text.split("#[cfg(test)]").next().unwrap_or("");
                for (k, line) in code.lines().enumerate() {
                    let code_part = line.split("//").next().unwrap_or("");
                    let mut rest = code_part;
                    while let Some(at) = rest.find("crate::") {
                        let after = &rest[at + "crate::".len()..];
                        if !after.starts_with("ode") {
                            bad.push(format!("{}:{}: {}", path.display(), k + 1, line.trim()));
                        }
                        rest = after;
                    }
                }
            }
        }
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/ode");
        let mut bad = Vec::new();
        visit(&root, &mut bad);
        assert!(
            bad.is_empty(),
            "ode/ reaches outside itself:\n{}",
            bad.join("\n")
        );
    }
}
