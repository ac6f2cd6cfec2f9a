//! Consensus verdicts tied to the solver's accuracy: the one place where a
//! run is judged (`simulate`, `sweep` and the command line all come here).
//!
//! A numerical solution that has reached consensus does not have a spread of
//! zero: its spread hovers at the level of the error the step control
//! allows. A fixed consensus test such as `spread <= 1e-6` at `rtol = 1e-6`
//! therefore compares noise with noise, and its verdict flips from one
//! initial state to the next. So a verdict here is one of three:
//!
//! - **consensus**: the spread is at most the consensus tolerance, and that
//!   tolerance lies above the noise band;
//! - **no consensus**: the spread is above the tolerance and above the noise
//!   band, and the run's output shows that it has stopped shrinking, or
//!   that it is settling to a level above the tolerance;
//! - **undecided**: anything else, with the reason saying what would decide
//!   it: the spread (or the tolerance) lies inside the noise band, `rtol` is
//!   too loose to tell, or the spread is still shrinking when the run ends.
//!
//! # What the integration resolves
//! The noise band is [`NOISE_FACTOR`] times `atol + rtol * scale`, the
//! default consensus tolerance [`DEFAULT_FACTOR`] times the same. The scale
//! is that of the spread, not of the state's offset ([`resolution_scale`]):
//! a Laplacian flow moves the differences between agents, and the error the
//! step control commits on them is relative to their size, so agents 30
//! apart at rest around 1e6 are 30 apart, not "within 100 of each other".
//! For double integrators the scale also holds the largest `|v_i|`: their
//! velocities never come to rest where the agents agree on a moving
//! consensus, and the step control resolves them relative to their size;
//! the positions, which drift as `t * mean v0`, set nothing.
//!
//! With the scale the final spread, the default tolerance is `100 atol +
//! 100 rtol * spread`: consensus at the defaults means a spread below about
//! `100 atol`. From `rtol = `[`COARSE_RTOL`] up, `100 rtol` of a spread is
//! half of it or more, so the default tolerance no longer tells a spread
//! from zero: a spread inside the noise band is then undecided ("tighten
//! rtol"), and one above it is judged against the band.
//!
//! # Still shrinking, or settling to a level
//! "Still shrinking" is read from the spread's history over the last tenth of
//! the run: if it fell by more than the noise band and by more than
//! [`SETTLED_CHANGE`] of its value, the run ended too soon to say. A fall
//! below that fraction is not yet settled either when it is not slowing
//! down: saturated agents drift at a constant speed, so a large spread can
//! lose a thousandth of itself over a short run's last tenth and still reach
//! consensus. The fall over the tenths before the last gives its
//! deceleration, and with it the fall still to come (an exponential
//! slowdown's `v / decay`, unbounded when it does not slow); more than
//! [`SETTLED_CHANGE`] of the spread to come is still shrinking.
//!
//! A spread still falling, but slowing at one steady exponential rate over
//! the last three tenths, is settling to the level `spread - fall to come`.
//! Where that level is above twice the tolerance, at least
//! [`LIMIT_SHARE`] of the spread, and the three tenths span at least one of
//! the network's slowest time constants (so that the slowest mode has shown
//! itself), the run is no consensus: it settles above the tolerance. A
//! spread settling to zero has all of itself still to come. The time still
//! needed is, for a spread heading to zero, `ln(spread / tol) / rate` (the
//! rate of the last tenth's fall), and for one settling to a level, the time
//! until what is still to come falls below [`SETTLED_CHANGE`] of it.
//!
//! # Double integrators
//! Where the consensus fails (Theorem 5.1, `|mean v0| > s`), the velocities
//! above the level keep an undamped oscillation: the spread never settles.
//! Their verdict is read from the disagreement energy `E_d = 1/2 sum_ij
//! a_ij (x_i - x_j)^2 + sum_i (v_i - mean v)^2`, which the dynamics never
//! raise (`E_d' = -sum_ij a_ij (v_i - v_j)(y_i - y_j) <= 0`, the storage
//! function less its constant `n mean(v)^2`). A spread at most the
//! tolerance over the whole last tenth, or the last period of the slowest
//! mode where longer, is consensus (the energy, hence the spread, stays
//! small from then on). Otherwise `sqrt(E_d)` is judged
//! over [`OSC_PERIODS`] periods of the slowest mode, `2 pi /
//! sqrt(lambda_2)`, as a spread is above: one that has stopped falling, or
//! settles to a level, is an oscillation that does not decay:
//! no consensus, and the reason says which of three it rests on: every
//! velocity stayed beyond its saturation over that stretch (where the
//! dynamics dissipate nothing, and `mean v` lies beyond the level, where
//! the theorem proves no consensus comes); the energy stopped falling; or
//! it decays at less than [`SLOW_SHARE`] of the network's slowest linear
//! rate (only brief dips of some velocities inside the level dissipate it,
//! while a run heading for consensus keeps most of them inside).
//! The stretch read is the last tenth of the run, or its last
//! [`OSC_PERIODS`] periods where that is longer (a run shorter than twice
//! that is too short to tell).
//!
//! ```
//! use satcons_core::verdict::{judge, Accuracy, Verdict};
//! let acc = Accuracy { rtol: 1e-6, atol: 1e-9, scale: 1.0 };
//! let tol = acc.default_tol();
//! // A spread that fell from 1e-2 to 1e-3 over the last tenth: still shrinking.
//! let j = judge(&[(0.0, 1.0), (90.0, 1e-2), (100.0, 1e-3)], tol, acc);
//! assert_eq!(j.verdict, Verdict::Undecided);
//! assert!(j.time_needed.unwrap() > 0.0);
//! // Settled at 0.5: no consensus; at noise level: consensus.
//! assert_eq!(judge(&[(0.0, 1.0), (90.0, 0.5), (100.0, 0.5)], tol, acc).verdict, Verdict::NoConsensus);
//! assert_eq!(judge(&[(0.0, 1.0), (100.0, 2e-6)], tol, acc).verdict, Verdict::Consensus);
//! ```

use crate::error::{Error, Result};
use crate::model::Model;
use crate::ode::{OdeSystem, Solution};

/// The noise band, in multiples of `atol + rtol * scale`.
pub const NOISE_FACTOR: f64 = 10.0;

/// The default consensus tolerance, in multiples of `atol + rtol * scale`.
pub const DEFAULT_FACTOR: f64 = 100.0;

/// A spread whose relative fall over the last tenth of a run is at most this
/// has settled.
pub const SETTLED_CHANGE: f64 = 1e-3;

/// The fraction of a run, at its end, over which "still shrinking" is read.
pub const TAIL_FRACTION: f64 = 0.1;

/// From this `rtol` up, the default tolerance (`100 rtol` of the spread's
/// scale) is half the spread or more: it cannot tell a spread from zero.
pub const COARSE_RTOL: f64 = 0.5 / DEFAULT_FACTOR;

/// A projected level is trusted only where at most this share of the spread
/// is still to fall.
pub const LIMIT_SHARE: f64 = 0.5;

/// Double integrators: the last tenth of a run must span this many periods
/// of the slowest mode before an oscillation is judged not to decay.
pub const OSC_PERIODS: f64 = 3.0;

/// Double integrators: a disagreement energy decaying at most this share
/// of the network's slowest linear rate is not decaying toward consensus.
pub const SLOW_SHARE: f64 = 1e-2;

/// What the solver's accuracy says about a spread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accuracy {
    /// Relative tolerance of the run.
    pub rtol: f64,
    /// Absolute tolerance of the run.
    pub atol: f64,
    /// The scale at which the spread is resolved ([`resolution_scale`]).
    pub scale: f64,
}

impl Accuracy {
    /// `atol + rtol * scale`: the error the step control allows on the
    /// spread.
    pub fn unit(&self) -> f64 {
        self.atol + self.rtol * self.scale.abs()
    }

    /// The band within which a spread is integration noise.
    pub fn noise(&self) -> f64 {
        NOISE_FACTOR * self.unit()
    }

    /// The consensus tolerance used when none is given.
    pub fn default_tol(&self) -> f64 {
        DEFAULT_FACTOR * self.unit()
    }

    /// Whether `rtol` is too loose for the default tolerance to tell a
    /// spread from zero (`rtol >= ` [`COARSE_RTOL`]).
    pub fn coarse(&self) -> bool {
        !(self.rtol < COARSE_RTOL)
    }
}

/// One of the three verdicts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The agents agree to within the tolerance, above the noise band.
    Consensus,
    /// The spread has settled above the tolerance and the noise band.
    NoConsensus,
    /// The run cannot tell: inside the noise band, or still shrinking.
    Undecided,
}

impl Verdict {
    /// `"consensus"`, `"no consensus"` or `"undecided"`.
    pub fn label(&self) -> &'static str {
        match self {
            Verdict::Consensus => "consensus",
            Verdict::NoConsensus => "no consensus",
            Verdict::Undecided => "undecided",
        }
    }

    /// `Some(true)`, `Some(false)`, or `None` when undecided.
    pub fn decided(&self) -> Option<bool> {
        match self {
            Verdict::Consensus => Some(true),
            Verdict::NoConsensus => Some(false),
            Verdict::Undecided => None,
        }
    }
}

/// A verdict with the numbers behind it.
#[derive(Debug, Clone, PartialEq)]
pub struct Judgement {
    /// The verdict.
    pub verdict: Verdict,
    /// The final spread.
    pub spread: f64,
    /// The tolerance it was held to.
    pub tol: f64,
    /// The noise band.
    pub noise: f64,
    /// How fast the spread fell over the last tenth of the run:
    /// `-d ln(spread) / dt`, 0 when it did not fall.
    pub rate: f64,
    /// Time still needed to decide, when the run ended while still
    /// shrinking: to reach `tol` at that rate, or, for a spread settling to
    /// a level, until it has settled there.
    pub time_needed: Option<f64>,
    /// Why, in a sentence; for an undecided run, what would decide it.
    pub reason: String,
}

impl Judgement {
    /// The same judgement with another reason.
    pub fn with_reason(mut self, reason: String) -> Self {
        self.reason = reason;
        self
    }
}

/// Judges a run from its spread history `(t, spread)`, in time order (the
/// last entry is the end of the run), against the consensus tolerance `tol`.
///
/// An empty history, or a non-finite final spread, is undecided.
pub fn judge(history: &[(f64, f64)], tol: f64, acc: Accuracy) -> Judgement {
    judge_stopped(history, tol, acc, false)
}

/// [`judge`] for a run that may have stopped at a steady state
/// (`steady = true`: the integrator's steady-state test held at the end).
/// The state then no longer moves, so a spread above the tolerance and the
/// noise band is no consensus even when the history is too short to show
/// it settling (an equilibrium from the start stops after one output);
/// unless the history shows it still falling (a steady-state tolerance
/// coarser than the motion that remains): then it is undecided.
pub fn judge_stopped(history: &[(f64, f64)], tol: f64, acc: Accuracy, steady: bool) -> Judgement {
    judge_moving(history, tol, acc, steady, None)
}

/// [`judge_stopped`], told how far the final state still moves on the
/// system's fastest time scale (`|x'|_inf / L`, `L` a Lipschitz bound of
/// the right-hand side): a spread that has not changed over the end of the
/// run is no consensus only if that is at most [`SETTLED_CHANGE`] of the
/// spread. A run too short for the dynamics (the extreme agents held by
/// their saturation while the others still move) keeps a flat spread for a
/// while, and is undecided. `None`: not known, not checked.
pub fn judge_moving(
    history: &[(f64, f64)],
    tol: f64,
    acc: Accuracy,
    steady: bool,
    moving: Option<f64>,
) -> Judgement {
    judge_with(
        history,
        &Context {
            tol,
            acc,
            steady,
            moving,
            ..Context::default()
        },
    )
}

/// What a judgement reads besides the spread history.
#[derive(Clone, Copy)]
struct Context<'a> {
    tol: f64,
    acc: Accuracy,
    steady: bool,
    moving: Option<f64>,
    /// The narrowest saturation level (half-width of an agent's linear
    /// region; infinite where none is known). Agents far from agreement
    /// move at speeds the levels set, not the spread, so a state that still
    /// moves by a thousandth of the level is not settled, however large its
    /// spread.
    level: f64,
    /// The tolerance is the default one (and so gives way where `rtol` is
    /// too coarse for it).
    default_tol: bool,
    /// The network's rates: a level is projected only from three tenths
    /// at least as long as its slowest time constant.
    rates: Option<&'a Rates<'a>>,
}

/// The network's rates a verdict may read, computed once, when first read
/// (a spectrum is not free), and shared by every run of a batch.
pub struct Rates<'a> {
    model: &'a Model,
    rate: std::sync::OnceLock<Option<f64>>,
    period: std::sync::OnceLock<Option<f64>>,
}

impl<'a> Rates<'a> {
    /// The rates of `model`, none computed yet.
    pub fn new(model: &'a Model) -> Self {
        Rates {
            model,
            rate: std::sync::OnceLock::new(),
            period: std::sync::OnceLock::new(),
        }
    }

    /// The slowest time constant, `1 / `[`crate::horizon::linear_rate`].
    fn time_constant(&self) -> Option<f64> {
        let r = *self
            .rate
            .get_or_init(|| crate::horizon::linear_rate(self.model).ok());
        r.filter(|r| *r > 0.0 && r.is_finite()).map(|r| 1.0 / r)
    }

    /// The slowest period of a double integrator's undamped oscillation.
    fn period(&self) -> Option<f64> {
        *self.period.get_or_init(|| slowest_period(self.model))
    }
}

impl Default for Context<'_> {
    fn default() -> Self {
        Context {
            tol: f64::NAN,
            acc: Accuracy {
                rtol: f64::NAN,
                atol: f64::NAN,
                scale: f64::NAN,
            },
            steady: false,
            moving: None,
            level: f64::INFINITY,
            default_tol: false,
            rates: None,
        }
    }
}

fn judge_with(history: &[(f64, f64)], cx: &Context) -> Judgement {
    let j = judge_plain(history, cx);
    if cx.default_tol
        && cx.acc.coarse()
        && j.verdict == Verdict::Undecided
        && !j.reason.contains("too loose")
    {
        let why = format!(
            "{}; and at rtol = {:.1e} the run cannot show consensus at all (the default \
             tolerance is too loose from rtol = {COARSE_RTOL:.0e} up): tighten rtol",
            j.reason, cx.acc.rtol
        );
        return j.with_reason(why);
    }
    j
}

fn judge_plain(history: &[(f64, f64)], cx: &Context) -> Judgement {
    let acc = cx.acc;
    let noise = acc.noise();
    // A default tolerance coarser than the spreads it would separate gives
    // way to the noise band: nothing within it is consensus.
    let coarse = cx.default_tol && acc.coarse();
    let tol = if coarse { noise } else { cx.tol };
    let Some(&(t_end, spread)) = history.last() else {
        return undecided(
            f64::NAN,
            tol,
            noise,
            0.0,
            None,
            "the run has no output".into(),
        );
    };
    if !spread.is_finite() {
        return undecided(
            spread,
            tol,
            noise,
            0.0,
            None,
            format!("the final spread is {spread}"),
        );
    }
    let (rate, fell) = tail_fall(history, t_end, spread);
    let end = End {
        spread,
        tol,
        noise,
        rate,
    };
    if coarse && spread <= noise {
        return end.undecided(
            None,
            format!(
                "rtol = {:.1e} is too loose to tell consensus: the default tolerance, 100 \
                 (atol + rtol * scale), is half the spread or more from rtol = {COARSE_RTOL:.0e} \
                 up, and the spread {spread:.3e} lies inside the noise band {noise:.3e}; \
                 tighten rtol or give a tolerance",
                acc.rtol
            ),
        );
    }
    if spread <= tol {
        return end.within_tolerance(acc);
    }
    if spread <= noise {
        return end.undecided(
            None,
            format!(
                "spread {spread:.3e} is above the tolerance {tol:.3e} but inside the \
                 integration noise band {noise:.3e}; tighten rtol/atol"
            ),
        );
    }
    // A steady stop already shows the state at rest.
    let projection = if cx.steady {
        Projection::default()
    } else {
        project(history, t_end, spread, noise)
    };
    let shrinking = history.len() >= 2
        && fell > noise
        && fell.max(projection.to_come) > SETTLED_CHANGE * spread;
    if let Some(m) = cx
        .moving
        .filter(|&m| !cx.steady && !shrinking && m > SETTLED_CHANGE * spread.min(cx.level))
    {
        return end.undecided(
            None,
            format!(
                "spread {spread:.3e} has not changed over the end of the run, but the state \
                 still moves ({m:.3e} per unit of the system's fastest time scale): the run \
                 is too short to tell whether it has settled; run longer"
            ),
        );
    }
    if shrinking {
        if let Some(level) = projection.level(spread, tol, t_end - history[0].0, cx) {
            return end.decided(
                Verdict::NoConsensus,
                format!(
                    "spread {spread:.3e} still falls, but slows at the steady rate {:.3e}: it \
                     is settling to about {level:.3e}, above the tolerance {tol:.3e}",
                    projection.decay
                ),
            );
        }
    }
    end.above_tolerance(history.len(), shrinking, cx.steady, &projection)
}

/// The numbers at the end of a run that a verdict is given on.
struct End {
    spread: f64,
    tol: f64,
    noise: f64,
    rate: f64,
}

impl End {
    fn decided(&self, verdict: Verdict, reason: String) -> Judgement {
        Judgement {
            verdict,
            spread: self.spread,
            tol: self.tol,
            noise: self.noise,
            rate: self.rate,
            time_needed: None,
            reason,
        }
    }

    fn undecided(&self, time_needed: Option<f64>, reason: String) -> Judgement {
        undecided(
            self.spread,
            self.tol,
            self.noise,
            self.rate,
            time_needed,
            reason,
        )
    }

    /// A spread within the tolerance: consensus, unless the tolerance is
    /// itself inside the noise band.
    fn within_tolerance(&self, acc: Accuracy) -> Judgement {
        let (spread, tol, noise) = (self.spread, self.tol, self.noise);
        if tol < noise {
            let why = format!(
                "the tolerance {tol:.3e} lies inside the integration noise band {noise:.3e} \
                 (atol + rtol * scale = {:.3e}); tighten rtol/atol or loosen the tolerance",
                acc.unit()
            );
            return self.undecided(None, why);
        }
        self.decided(
            Verdict::Consensus,
            format!("spread {spread:.3e} <= tolerance {tol:.3e}"),
        )
    }

    /// A spread above the tolerance and the noise band (from a history of
    /// `len` outputs): no consensus once it has stopped falling or the run
    /// stopped steady; undecided while it still shrinks, or from one output.
    fn above_tolerance(
        &self,
        len: usize,
        shrinking: bool,
        steady: bool,
        projection: &Projection,
    ) -> Judgement {
        let (spread, tol) = (self.spread, self.tol);
        if steady && !shrinking {
            return self.decided(
                Verdict::NoConsensus,
                format!(
                    "the run stopped at a steady state with spread {spread:.3e} > tolerance {tol:.3e}"
                ),
            );
        }
        if len < 2 {
            let why = format!(
                "spread {spread:.3e} is above the tolerance {tol:.3e}, and one output time \
                 cannot show whether it has settled; run longer"
            );
            return self.undecided(None, why);
        }
        if shrinking {
            return self.shrinking(projection);
        }
        self.decided(
            Verdict::NoConsensus,
            format!("spread settled at {spread:.3e} > tolerance {tol:.3e}"),
        )
    }

    /// Still shrinking when the run ends: the time still needed, toward the
    /// level the spread settles to where one shows, else toward zero.
    fn shrinking(&self, p: &Projection) -> Judgement {
        let (spread, tol, rate) = (self.spread, self.tol, self.rate);
        let level = spread - p.to_come;
        if p.to_come.is_finite() && p.decay > 0.0 && level > tol {
            // Settling to `level`: until what is still to come is a
            // thousandth of the spread.
            let need = ((p.to_come / (SETTLED_CHANGE * level)).ln() / p.decay).max(0.0);
            return self.undecided(
                Some(need),
                format!(
                    "spread {spread:.3e} is still shrinking when the run ends, slowing toward \
                     about {level:.3e}, above the tolerance {tol:.3e}; about {need:.3e} more \
                     time units would show it settled there"
                ),
            );
        }
        let time_needed = (rate > 0.0).then(|| (spread / tol).ln() / rate);
        let why = format!(
            "spread {spread:.3e} is still shrinking (rate {rate:.3e} per unit time) when the \
             run ends; about {:.3e} more time units needed to reach the tolerance {tol:.3e}",
            time_needed.unwrap_or(f64::INFINITY)
        );
        self.undecided(time_needed, why)
    }
}

fn undecided(
    spread: f64,
    tol: f64,
    noise: f64,
    rate: f64,
    time_needed: Option<f64>,
    reason: String,
) -> Judgement {
    Judgement {
        verdict: Verdict::Undecided,
        spread,
        tol,
        noise,
        rate,
        time_needed,
        reason,
    }
}

/// The spread's fall over the last [`TAIL_FRACTION`] of the history, and its
/// logarithmic rate: `(rate, spread_then - spread_end)`.
fn tail_fall(history: &[(f64, f64)], t_end: f64, spread: f64) -> (f64, f64) {
    let t_start = history[0].0;
    let t_from = t_end - TAIL_FRACTION * (t_end - t_start);
    let k = last_at_or_before(history, t_from);
    let (t_then, then) = history[k];
    if !(t_end > t_then) || !then.is_finite() {
        return (0.0, 0.0);
    }
    let fell = then - spread;
    let rate = if fell > 0.0 && spread > 0.0 {
        (then / spread).ln() / (t_end - t_then)
    } else {
        0.0
    };
    (rate, fell)
}

/// The index of the last entry of `history` at or before `t`, else 0.
fn last_at_or_before(history: &[(f64, f64)], t: f64) -> usize {
    history
        .partition_point(|&(tk, _)| tk <= t)
        .saturating_sub(1)
}

/// What the end of a history says about the fall still to come.
#[derive(Debug, Clone, Copy, Default)]
struct Projection {
    /// The fall still to come: `v / decay`; infinite for a fall that does
    /// not slow; 0 where the history shows none.
    to_come: f64,
    /// The exponential rate at which the fall slows (0: not known).
    decay: f64,
    /// The fall slowed at one steady rate over the last three tenths.
    steady_decay: bool,
}

impl Projection {
    /// The level the spread settles to, where it may be trusted: a steady
    /// slowdown over three tenths that span the slowest time constant, at
    /// most [`LIMIT_SHARE`] of the spread still to fall, and a level above
    /// twice the tolerance.
    fn level(&self, spread: f64, tol: f64, span: f64, cx: &Context) -> Option<f64> {
        let tau = cx.rates?.time_constant()?;
        let level = spread - self.to_come;
        let trusted = self.steady_decay
            && self.to_come.is_finite()
            && 3.0 * TAIL_FRACTION * span >= tau
            && self.to_come <= LIMIT_SHARE * spread
            && level > 2.0 * tol;
        trusted.then_some(level)
    }
}

/// The fall of the spread still to come after `t_end`, projected from how
/// much the fall slowed between the tenths of the run before the last and
/// the last ([`TAIL_FRACTION`]): `v / decay` for a fall that slows at the
/// exponential rate `decay`, with `v` its speed over the last output
/// interval where that is lower (a drift that stopped inside the last tenth
/// has nothing to come); infinite when it does not slow. Nothing to come
/// when the history cannot show a fall: too few outputs, or a spread that
/// rose by more than the `noise` band anywhere over the tenths read (an
/// oscillating one), or that no longer falls at the end. Where three tenths
/// are read and the fall slowed at rates within a factor of two of each
/// other over them, the slower of the two is used and the decay is steady.
fn project(history: &[(f64, f64)], t_end: f64, spread: f64, noise: f64) -> Projection {
    let none = Projection::default();
    let Some(&(t_start, _)) = history.first() else {
        return none;
    };
    let span = t_end - t_start;
    let at = |k: f64| last_at_or_before(history, t_end - k * TAIL_FRACTION * span);
    let (k1, k2, k3) = (at(1.0), at(2.0), at(3.0));
    let ((t1, s1), (t2, s2), (t3, s3)) = (history[k1], history[k2], history[k3]);
    if k2 >= k1 || !(t_end > t1 && t1 > t2) || !(s1.is_finite() && s2.is_finite()) {
        return none;
    }
    let from = if k3 < k2 && t2 > t3 && s3.is_finite() {
        k3
    } else {
        k2
    };
    let tail = &history[from..];
    if tail.windows(2).any(|w| !(w[1].1 <= w[0].1 + noise)) {
        return none;
    }
    let ((t_a, s_a), (t_b, s_b)) = (tail[tail.len() - 2], tail[tail.len() - 1]);
    let v_end = (s_a - s_b) / (t_b - t_a);
    let v_last = (s1 - spread) / (t_end - t1);
    let v_before = (s2 - s1) / (t1 - t2);
    if !(v_end > 0.0 && v_last > 0.0 && v_before > 0.0) {
        return none;
    }
    if v_last >= v_before {
        return Projection {
            to_come: f64::INFINITY,
            ..none
        };
    }
    // The speeds are averages over their windows, whose midpoints lie
    // (t_end - t2) / 2 apart.
    let mut decay = (v_before / v_last).ln() / (0.5 * (t_end - t2));
    let mut steady_decay = false;
    if from == k3 {
        let v_first = (s3 - s2) / (t2 - t3);
        if v_first > v_before {
            let earlier = (v_first / v_before).ln() / (0.5 * (t1 - t3));
            steady_decay = earlier <= 2.0 * decay && decay <= 2.0 * earlier;
            decay = decay.min(earlier);
        }
    }
    Projection {
        to_come: v_last.min(v_end) / decay,
        decay,
        steady_decay,
    }
}

/// The fall still to come of a spread history ([`project`]).
#[cfg(test)]
fn fall_to_come(history: &[(f64, f64)], t_end: f64, spread: f64, noise: f64) -> f64 {
    project(history, t_end, spread, noise).to_come
}

// ---------------------------------------------------------------------------
// Runs of a model: what their output says.

/// Spread of the agents' positions (and velocities, for double integrators;
/// for vector agents the largest spread of one component).
pub fn spread(model: &Model, x: &[f64]) -> f64 {
    let n = model.n();
    match model {
        Model::Single(_) => range(x),
        Model::Double(_) => range(&x[..n]).max(range(&x[n..])),
        Model::Vector(m) => m.spread(x),
    }
}

fn range(v: &[f64]) -> f64 {
    let (mx, mn) = v
        .iter()
        .fold((f64::NEG_INFINITY, f64::INFINITY), |(a, b), &x| {
            (a.max(x), b.min(x))
        });
    mx - mn
}

/// The largest `|x_i|` of a state.
pub fn scale(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |a, &v| a.max(v.abs()))
}

/// The scale at which a run ending in `x` resolves its spread, for
/// [`Accuracy::scale`]: the spread of `x`, and for double integrators also
/// the largest `|v_i|` (never the positions' offset).
pub fn resolution_scale(model: &Model, x: &[f64]) -> f64 {
    let s = spread(model, x);
    match model {
        Model::Double(_) if x.len() == model.dim() => s.max(scale(&x[model.n()..])),
        _ => s,
    }
}

/// What a double integrator's verdict reads per output: `sqrt(E_d)` and
/// whether every velocity lies beyond its saturation on one side.
struct Oscillator {
    energy: Vec<(f64, f64)>,
    beyond: Vec<bool>,
}

/// A run's output reduced to what its verdict reads.
struct Record {
    history: Vec<(f64, f64)>,
    oscillator: Option<Oscillator>,
}

impl Record {
    fn new<'a>(
        model: &Model,
        times: &[f64],
        states: impl Iterator<Item = &'a [f64]>,
    ) -> Result<Self> {
        let mut history: Vec<(f64, f64)> = Vec::new();
        history
            .try_reserve(times.len())
            .map_err(|_| Error::TooLarge {
                what: "a run's spread history",
                n: times.len(),
                limit: times.len(),
            })?;
        let mut oscillator = oscillates(model).then(|| Oscillator {
            energy: Vec::with_capacity(times.len()),
            beyond: Vec::with_capacity(times.len()),
        });
        for (&t, x) in times.iter().zip(states) {
            history.push((t, spread(model, x)));
            if let (Some(o), Model::Double(m)) = (oscillator.as_mut(), model) {
                let (e, beyond) = disagreement(m, x);
                o.energy.push((t, e));
                o.beyond.push(beyond);
            }
        }
        Ok(Record {
            history,
            oscillator,
        })
    }
}

/// The slowest period of a double integrator's undamped oscillation,
/// `2 pi / sqrt(lambda_2)`, on a fixed undirected graph (`lambda_2` or the
/// lower bound [`crate::horizon`] uses above the dense limit); `None`
/// otherwise.
fn slowest_period(model: &Model) -> Option<f64> {
    let Model::Double(m) = model else {
        return None;
    };
    if !oscillates(model) {
        return None;
    }
    let l2 = crate::horizon::connectivity(m.graph()).ok()?;
    (l2 > 0.0 && l2.is_finite()).then(|| 2.0 * std::f64::consts::PI / l2.sqrt())
}

/// A double integrator on a fixed undirected graph of two agents or more,
/// whose verdict reads its disagreement energy.
fn oscillates(model: &Model) -> bool {
    matches!(model, Model::Double(m) if m.schedule().is_none() && !m.graph().directed() && m.n() >= 2)
}

/// `sqrt(E_d)` with `E_d = 1/2 sum_ij a_ij (x_i - x_j)^2 + sum_i (v_i -
/// mean v)^2`, and whether every `v_i` lies at or beyond its upper bound, or
/// every one at or beyond its lower one.
fn disagreement(m: &crate::model::DoubleIntegrator, x: &[f64]) -> (f64, bool) {
    let n = m.n();
    let (pos, vel) = x.split_at(n);
    let mean = vel.iter().sum::<f64>() / n as f64;
    let mut e: f64 = vel.iter().map(|v| (v - mean) * (v - mean)).sum();
    for (i, j, &w) in m.graph().adjacency().triplet_iter() {
        let d = pos[i] - pos[j];
        e += 0.5 * w * d * d;
    }
    let sat = m.saturation();
    let (mut above, mut below) = (true, true);
    for (i, &v) in vel.iter().enumerate() {
        let (lo, hi) = sat.bounds(i).unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        above &= v >= hi;
        below &= v <= lo;
    }
    (e.max(0.0).sqrt(), above || below)
}

/// The verdict on a run from its output: times `t` and states `y`
/// (row-major, one state of `model.dim()` per time), solved with `rtol` and
/// `atol`, held to `tol` (`None`: [`Accuracy::default_tol`] at the
/// [`resolution_scale`] of the last state). `steady`: the run stopped at a
/// steady state. This is what every batch run and `simulate` use.
///
/// # Errors
/// `y` not `t.len()` states, or a tolerance that is not positive and finite.
pub fn judge_run(
    model: &Model,
    t: &[f64],
    y: &[f64],
    rtol: f64,
    atol: f64,
    tol: Option<f64>,
    steady: bool,
) -> Result<Judgement> {
    let dim = model.dim();
    if y.len() != t.len().saturating_mul(dim) {
        return Err(Error::Ode(crate::ode::Error::BadShape(format!(
            "y has {} entries, not {} times of {dim} states",
            y.len(),
            t.len()
        ))));
    }
    check_tol(tol)?;
    let record = Record::new(model, t, y.chunks(dim.max(1)))?;
    let last = if t.is_empty() {
        &[][..]
    } else {
        &y[(t.len() - 1) * dim..]
    };
    Ok(judge_record(
        model,
        Prefix {
            record: &record,
            len: record.history.len(),
            last,
        },
        (rtol, atol),
        tol,
        steady,
        &Rates::new(model),
    ))
}

/// [`judge_run`] on a solution: its output, and its final state where the
/// run went on past the last output time (a run stopped between two
/// `t_eval` points keeps how far it got).
///
/// # Errors
/// As [`judge_run`].
pub fn judge_solution(
    model: &Model,
    sol: &Solution,
    (rtol, atol): (f64, f64),
    tol: Option<f64>,
    steady: bool,
) -> Result<Judgement> {
    judge_solution_at(model, sol, (rtol, atol), tol, steady, &Rates::new(model))
}

/// [`judge_solution`] with the network's rates (shared by a batch).
///
/// # Errors
/// As [`judge_run`].
pub fn judge_solution_at(
    model: &Model,
    sol: &Solution,
    (rtol, atol): (f64, f64),
    tol: Option<f64>,
    steady: bool,
    rates: &Rates<'_>,
) -> Result<Judgement> {
    let past_output = sol.t.last().is_none_or(|&t| sol.t_final > t);
    if !past_output || sol.x_final.len() != model.dim() {
        return judge_run(model, &sol.t, &sol.y, rtol, atol, tol, steady);
    }
    check_tol(tol)?;
    let dim = model.dim().max(1);
    let mut times = Vec::new();
    times
        .try_reserve(sol.t.len() + 1)
        .map_err(|_| Error::TooLarge {
            what: "a run's spread history",
            n: sol.t.len(),
            limit: sol.t.len(),
        })?;
    times.extend_from_slice(&sol.t);
    times.push(sol.t_final);
    let states = sol.y.chunks(dim).chain(std::iter::once(&sol.x_final[..]));
    let record = Record::new(model, &times, states)?;
    Ok(judge_record(
        model,
        Prefix {
            record: &record,
            len: record.history.len(),
            last: &sol.x_final,
        },
        (rtol, atol),
        tol,
        steady,
        rates,
    ))
}

/// The first `len` outputs of a record, whose last state is `last`.
struct Prefix<'r> {
    record: &'r Record,
    len: usize,
    last: &'r [f64],
}

/// The verdict on a prefix of a record.
fn judge_record(
    model: &Model,
    Prefix { record, len, last }: Prefix<'_>,
    (rtol, atol): (f64, f64),
    tol: Option<f64>,
    steady: bool,
    rates: &Rates<'_>,
) -> Judgement {
    let history = &record.history[..len];
    let acc = Accuracy {
        rtol,
        atol,
        scale: resolution_scale(model, last),
    };
    let t_last = history.last().map_or(0.0, |h| h.0);
    let cx = Context {
        tol: tol.unwrap_or_else(|| acc.default_tol()),
        acc,
        steady,
        moving: motion(model, t_last, last),
        level: narrowest_level(model),
        default_tol: tol.is_none(),
        rates: Some(rates),
    };
    match (&record.oscillator, rates.period()) {
        (Some(o), Some(period)) if !history.is_empty() => {
            judge_oscillator(history, o, period, len, &cx)
        }
        _ => judge_with(history, &cx),
    }
}

/// A double integrator's verdict (see the module docs): consensus from the
/// spread over the last tenth, no consensus from the disagreement energy
/// over [`OSC_PERIODS`] periods of the slowest mode.
fn judge_oscillator(
    history: &[(f64, f64)],
    o: &Oscillator,
    period: f64,
    len: usize,
    cx: &Context<'_>,
) -> Judgement {
    let (t_start, t_end) = (history[0].0, history[len - 1].0);
    // The last tenth, or the last OSC_PERIODS periods where longer.
    let window = (TAIL_FRACTION * (t_end - t_start)).max(OSC_PERIODS * period);
    let from = last_at_or_before(history, t_end - window);
    // The spread at its largest over the last tenth, or the last period
    // where longer, is what consensus is held to: an oscillation that does
    // not decay shows its amplitude within one period.
    let consensus_window = (TAIL_FRACTION * (t_end - t_start)).max(period);
    let peak_from = last_at_or_before(history, t_end - consensus_window);
    let peak = history[peak_from..]
        .iter()
        .fold(0.0f64, |a, &(_, s)| if s.is_nan() { s } else { a.max(s) });
    let mut tail_peak = history.to_vec();
    if let Some(last) = tail_peak.last_mut() {
        last.1 = peak;
    }
    let plain = judge_with(
        &tail_peak,
        &Context {
            moving: None,
            ..*cx
        },
    );
    if plain.verdict == Verdict::Consensus || peak <= plain.noise || !peak.is_finite() {
        let spread = history[len - 1].1;
        return Judgement {
            spread,
            reason: if plain.verdict == Verdict::Consensus {
                format!(
                    "spread at most {peak:.3e} <= tolerance {:.3e} over the last tenth of the run, or its last period of the slowest mode",
                    plain.tol
                )
            } else {
                plain.reason.clone()
            },
            ..plain
        };
    }
    let spread = history[len - 1].1;
    let energy = &o.energy[..len];
    let needed = OSC_PERIODS * period;
    let settled = {
        // The energy, judged as a spread would be: settled, or settling to
        // a level. It is non-increasing, so no rise is ever noise.
        let e_end = energy[len - 1].1;
        let cx_e = Context {
            moving: None,
            tol: SETTLED_CHANGE * e_end,
            default_tol: false,
            ..*cx
        };
        judge_with(energy, &cx_e)
    };
    let base = Judgement {
        spread,
        ..plain.clone()
    };
    if !cx.steady && 2.0 * window > t_end - t_start {
        return Judgement {
            verdict: Verdict::Undecided,
            time_needed: Some((2.0 * needed - (t_end - t_start)).max(0.0)),
            reason: format!(
                "spread {spread:.3e} is above the tolerance {:.3e}, and the run is shorter \
                 than twice {OSC_PERIODS} periods of the slowest mode ({:.3e}): too short to \
                 tell a decaying oscillation from one that does not decay; run to at least \
                 t = {:.3e}",
                plain.tol,
                period,
                t_start + 2.0 * needed
            ),
            ..base
        };
    }
    // Every velocity beyond its level, on one side, over the whole tail:
    // there the outputs agree, nothing is dissipated and the energy is
    // conserved (what little it loses is the integration's own damping),
    // and `mean v` lies beyond the level too, where Theorem 5.1 proves that
    // no consensus comes.
    // A disagreement energy no larger than the tolerance is not one an
    // oscillation that fails to decay is judged on: it may be the floor the
    // integration's noise sets under a consensus still arriving.
    let resolved = energy[len - 1].1 > plain.tol;
    let beyond = o.beyond[from..len].iter().all(|&b| b);
    // Decaying far slower than the network's slowest linear mode: where
    // consensus comes, most velocities lie inside the level and the energy
    // decays at a sizeable share of that rate.
    let slow = cx
        .rates
        .and_then(Rates::time_constant)
        .is_some_and(|tau| settled.rate * tau <= SLOW_SHARE);
    match settled.verdict {
        _ if beyond && resolved && !cx.steady => Judgement {
            verdict: Verdict::NoConsensus,
            time_needed: None,
            reason: format!(
                "the spread (now {spread:.3e}, up to {peak:.3e} over the end of the run) stays \
                 above the tolerance {:.3e} over {:.1} periods of the slowest mode, with every \
                 velocity beyond its saturation level throughout: in that region the \
                 dynamics dissipate nothing, and mean v lies beyond the level, where no \
                 consensus comes (Theorem 5.1)",
                plain.tol,
                window / period,
            ),
            ..base
        },
        _ if !cx.steady && resolved && levels_off(&settled, window, slow) => {
            let how = if settled.verdict == Verdict::Undecided
                && !settled.reason.contains("slowing toward")
            {
                "the disagreement energy decays at less than a hundredth of the network's \
                 slowest linear rate, as only brief dips of some velocities inside the \
                 saturation level dissipate it"
            } else {
                "the disagreement energy has stopped falling"
            };
            Judgement {
                verdict: Verdict::NoConsensus,
                time_needed: None,
                reason: format!(
                    "the spread (now {spread:.3e}, up to {peak:.3e} over the end of the run) \
                     oscillates above the tolerance {:.3e} without decaying over {:.1} \
                     periods of the slowest mode: {how} (sqrt of it {:.3e})",
                    plain.tol,
                    window / period,
                    energy[len - 1].1
                ),
                ..base
            }
        }
        // At rest within the tolerance: the peak was the way down.
        _ if cx.steady && spread <= plain.tol && plain.tol >= plain.noise => Judgement {
            verdict: Verdict::Consensus,
            time_needed: None,
            reason: format!(
                "the run stopped at a steady state with spread {spread:.3e} <= tolerance {:.3e}",
                plain.tol
            ),
            ..base
        },
        _ if cx.steady => Judgement {
            verdict: Verdict::NoConsensus,
            time_needed: None,
            reason: format!(
                "the run stopped at a steady state with spread {spread:.3e} > tolerance {:.3e}",
                plain.tol
            ),
            ..base
        },
        _ => Judgement {
            verdict: Verdict::Undecided,
            time_needed: settled.time_needed,
            rate: settled.rate,
            reason: format!(
                "spread {spread:.3e} is above the tolerance {:.3e} and the oscillation still \
                 decays (its disagreement energy: {}); run longer",
                plain.tol, settled.reason
            ),
            ..base
        },
    }
}

/// Whether the disagreement energy's judgement shows it settled, or
/// settling to a level within about `window` more time (the energy never
/// rises, so a fall that slows toward a level is that level).
fn levels_off(energy: &Judgement, window: f64, slow: bool) -> bool {
    match energy.verdict {
        Verdict::NoConsensus | Verdict::Consensus => true,
        Verdict::Undecided => {
            slow || (energy.reason.contains("slowing toward")
                && energy.time_needed.is_some_and(|t| t <= window))
        }
    }
}

/// How far `x` still moves at `t` on the model's fastest time scale:
/// `motion_bound / L` (see [`judge_moving`]); `None` without a Lipschitz
/// bound or a state of the model's size.
fn motion(model: &Model, t: f64, x: &[f64]) -> Option<f64> {
    let lipschitz = model
        .lipschitz_bound()
        .filter(|&l| l > 0.0 && l.is_finite())?;
    if x.len() != model.dim() {
        return None;
    }
    let mut dx = vec![0.0; x.len()];
    model.rhs(t, x, &mut dx);
    Some(model.motion_bound(t, x, &dx) / lipschitz)
}

/// The narrowest half-width of the agents' linear regions (infinite where
/// the saturation has none).
fn narrowest_level(model: &Model) -> f64 {
    let sat = model.saturation();
    (0..model.n())
        .filter_map(|i| sat.bounds(i).ok())
        .map(|(a, b)| 0.5 * (b - a))
        .filter(|w| w.is_finite() && *w > 0.0)
        .fold(f64::INFINITY, f64::min)
}

/// Refuses a consensus tolerance that is not positive and finite.
///
/// # Errors
/// [`crate::ode::Error::BadOption`] naming `consensus_tol`.
pub fn check_tol(tol: Option<f64>) -> Result<()> {
    match tol {
        Some(v) if !(v.is_finite() && v > 0.0) => Err(Error::Ode(crate::ode::Error::BadOption {
            name: "consensus_tol",
            value: v.to_string(),
            why: "must be positive and finite".into(),
        })),
        _ => Ok(()),
    }
}

// ---------------------------------------------------------------------------
// When a run has settled.

/// A run's verdict held from `decided_at` to `end` at every time looked at.
#[derive(Debug, Clone, PartialEq)]
pub struct Settling {
    /// The first output time from which the verdict on the run cut there
    /// stays decided, and the same.
    pub decided_at: f64,
    /// `decided_at` plus the hold: where a run needs to end to show it.
    pub end: f64,
    /// The verdict held.
    pub verdict: Verdict,
}

/// When the verdict on `sol` was first decided for good: the earliest time
/// `t_d` such that the run cut at `t_d`, and at every point of a grid of
/// `hold / 4` up to `t_d + hold`, gets the same decided verdict (the
/// default tolerance; `rate` as for [`judge_solution`]). `None` where that
/// never happens within the run.
///
/// # Errors
/// As [`judge_solution`].
pub fn settling(
    model: &Model,
    sol: &Solution,
    (rtol, atol): (f64, f64),
    hold: f64,
    rates: &Rates<'_>,
) -> Result<Option<Settling>> {
    let dim = model.dim().max(1);
    if sol.t.len() < 2 || sol.y.len() != sol.t.len() * dim || !(hold > 0.0) {
        return Ok(None);
    }
    // Agents in R^d are judged per component, and the verdict on the whole
    // state is decided by the first component that fails: the others may
    // still be converging, so such a run goes on to its horizon.
    if matches!(model, Model::Vector(_)) {
        return Ok(None);
    }
    let record = Record::new(model, &sol.t, sol.y.chunks(dim))?;
    let (t0, t_last) = (sol.t[0], sol.t[sol.t.len() - 1]);
    let step = 0.25 * hold;
    let mut grid = Vec::new();
    let mut t = t0 + step;
    while t <= t_last {
        grid.push(last_at_or_before(&record.history, t));
        t += step;
    }
    grid.dedup();
    let verdict_at = |k: usize| {
        judge_record(
            model,
            Prefix {
                record: &record,
                len: k + 1,
                last: &sol.y[k * dim..(k + 1) * dim],
            },
            (rtol, atol),
            None,
            false,
            rates,
        )
        .verdict
    };
    let mut start: Option<(usize, Verdict)> = None;
    for &k in &grid {
        let v = verdict_at(k);
        match start {
            Some((k0, v0)) if v == v0 => {
                if sol.t[k] >= sol.t[k0] + hold {
                    return Ok(Some(Settling {
                        decided_at: sol.t[k0],
                        end: sol.t[k],
                        verdict: v0,
                    }));
                }
            }
            _ if v == Verdict::Undecided => start = None,
            _ => start = Some((k, v)),
        }
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ACC: Accuracy = Accuracy {
        rtol: 1e-6,
        atol: 1e-9,
        scale: 1.0,
    };

    #[test]
    fn default_tolerance_is_above_the_noise_band() {
        assert!(ACC.default_tol() > ACC.noise());
        assert!((ACC.default_tol() - 1.001e-4).abs() < 1e-12);
    }

    #[test]
    fn spreads_inside_the_noise_band_are_never_no_consensus() {
        // Spreads that wobble around 1e-6 at rtol 1e-6: consensus with the
        // default tolerance, undecided with a tolerance inside the band.
        for s in [3.5e-7, 1e-6, 1.9e-6] {
            let h = [(0.0, 1.0), (100.0, s)];
            assert_eq!(
                judge(&h, ACC.default_tol(), ACC).verdict,
                Verdict::Consensus
            );
            assert_eq!(judge(&h, 1e-6, ACC).verdict, Verdict::Undecided);
        }
        let h = [(0.0, 1.0), (100.0, 5e-6)];
        assert_eq!(judge(&h, 1e-6, ACC).verdict, Verdict::Undecided);
    }

    #[test]
    fn exponential_decay_is_undecided_with_the_time_it_still_needs() {
        // spread = e^{-0.1 t}, ended at t = 50: to reach 1e-4 it needs
        // ln(e^{-5} / 1e-4) / 0.1 = (9.21 - 5) / 0.1 = 42.1 more.
        let h: Vec<_> = (0..=50)
            .map(|t| (t as f64, (-0.1 * t as f64).exp()))
            .collect();
        let j = judge(&h, 1e-4, ACC);
        assert_eq!(j.verdict, Verdict::Undecided);
        assert!((j.rate - 0.1).abs() < 1e-9, "{}", j.rate);
        let need = ((-5.0f64).exp() / 1e-4).ln() / 0.1;
        assert!((j.time_needed.unwrap() - need).abs() < 1e-6);
    }

    #[test]
    fn a_settled_spread_above_the_tolerance_is_no_consensus() {
        // Approaching 0.3 from above, the remaining fall below 1e-3 relative.
        let h: Vec<_> = (0..=100)
            .map(|t| (t as f64, 0.3 + (-0.2 * t as f64).exp()))
            .collect();
        assert_eq!(judge(&h, 1e-4, ACC).verdict, Verdict::NoConsensus);
    }

    #[test]
    fn a_slow_fall_that_does_not_slow_down_is_still_shrinking() {
        // Saturated agents drift at constant speed: a spread of 2000 losing
        // 2 per unit time loses a ten-thousandth over the last tenth of a
        // run of length 1, and still reaches consensus much later.
        let drift: Vec<_> = (0..=10)
            .map(|k| (0.1 * k as f64, 2000.0 - 0.2 * k as f64))
            .collect();
        let j = judge(&drift, 1e-4, ACC);
        assert_eq!(j.verdict, Verdict::Undecided, "{}", j.reason);
        assert!(j.time_needed.is_some_and(|t| t > 1.0));
        // A slow exponential approach with half its fall still to come.
        let slow: Vec<_> = (0..=10)
            .map(|k| {
                let t = 0.1 * k as f64;
                (t, 1.0 + 0.5 * (-1e-3 * t).exp())
            })
            .collect();
        assert_eq!(judge(&slow, 1e-4, ACC).verdict, Verdict::Undecided);
        // A fall above the noise band but slowing fast, with a hundredth of
        // a thousandth of the spread to come: settled.
        let fast: Vec<_> = (0..=100)
            .map(|k| {
                let t = 0.1 * k as f64;
                (t, 10.0 + 1e-2 * (-0.5 * t).exp())
            })
            .collect();
        let j = judge(&fast, 1e-4, ACC);
        assert_eq!(j.verdict, Verdict::NoConsensus, "{}", j.reason);
        assert!(fall_to_come(&fast, 10.0, fast[100].1, 1e-5) < 1e-4);
        // An oscillating spread shows no fall to come, at any phase.
        // (A period longer than the two tenths shows a fall, and is judged as one.)
        for (w, t_end) in [(3.0, 10.0), (8.0, 3.5), (5.0, 7.3)] {
            let wave: Vec<_> = (0..=200)
                .map(|k| {
                    let t = t_end * k as f64 / 200.0;
                    (t, 5.0 + 1e-3 * (w * t).sin())
                })
                .collect();
            assert_eq!(fall_to_come(&wave, t_end, wave[200].1, 1e-5), 0.0);
            assert_ne!(judge(&wave, 1e-4, ACC).verdict, Verdict::Undecided);
        }
    }

    #[test]
    fn a_drift_that_stops_inside_the_last_tenth_has_settled() {
        // Constant speed 1 until t = 98, then at rest; more than a noise band
        // fell over the last tenth, but nothing is still to come.
        let h: Vec<_> = (0..=100)
            .map(|t| (t as f64, 10_000.0 + (98.0 - t as f64).max(0.0)))
            .collect();
        let j = judge(&h, 1e-4, ACC);
        assert_eq!(j.verdict, Verdict::NoConsensus, "{}", j.reason);
        let steady = judge_stopped(&h, 1e-4, ACC, true);
        assert_eq!(steady.verdict, Verdict::NoConsensus, "{}", steady.reason);
    }

    #[test]
    fn a_flat_spread_of_a_state_that_still_moves_is_undecided() {
        let h = [(0.0, 7.0), (1e-6, 7.0)];
        let moving = judge_moving(&h, 1e-4, ACC, false, Some(0.4));
        assert_eq!(moving.verdict, Verdict::Undecided);
        assert!(moving.reason.contains("still moves"), "{}", moving.reason);
        // At rest on the system's time scale, or stopped steady: no consensus.
        let rest = judge_moving(&h, 1e-4, ACC, false, Some(1e-5));
        assert_eq!(rest.verdict, Verdict::NoConsensus);
        let steady = judge_moving(&h, 1e-4, ACC, true, Some(0.4));
        assert_eq!(steady.verdict, Verdict::NoConsensus);
    }

    #[test]
    fn nothing_to_judge_is_undecided() {
        assert_eq!(judge(&[], 1e-4, ACC).verdict, Verdict::Undecided);
        assert_eq!(
            judge(&[(0.0, f64::NAN)], 1e-4, ACC).verdict,
            Verdict::Undecided
        );
        // A single point above the band cannot show that the spread settled.
        assert_eq!(judge(&[(0.0, 1.0)], 1e-4, ACC).verdict, Verdict::Undecided);
    }
}
