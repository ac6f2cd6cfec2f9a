//! Consensus verdicts tied to the solver's accuracy.
//!
//! A numerical solution that has reached consensus does not have a spread of
//! zero: its spread hovers at the level of the error the step control
//! allows, about `atol + rtol * scale` per component, where `scale` is the
//! size of the state. A fixed consensus test such as `spread <= 1e-6` at
//! `rtol = 1e-6` therefore compares noise with noise, and its verdict flips
//! from one initial state to the next. So a verdict here is one of three:
//!
//! - **consensus**: the spread is at most the consensus tolerance, and that
//!   tolerance lies above the noise band;
//! - **no consensus**: the spread is above the tolerance and above the noise
//!   band, and the run's output shows that it has stopped shrinking;
//! - **undecided**: anything else: the spread (or the tolerance) lies inside
//!   the noise band, or the spread is still shrinking when the run ends.
//!
//! The noise band is [`NOISE_FACTOR`] times `atol + rtol * scale`; the
//! default consensus tolerance is [`DEFAULT_FACTOR`] times the same, ten
//! times above the band (at the default `rtol = 1e-6`, `atol = 1e-9` and a
//! state of size 1: a band of 1e-5 and a tolerance of 1e-4).
//!
//! "Still shrinking" is read from the spread's history over the last tenth of
//! the run: if it fell by more than the noise band and by more than
//! [`SETTLED_CHANGE`] of its value, the run ended too soon to say. A fall
//! below that fraction is not yet settled either when it is not slowing
//! down: saturated agents drift at a constant speed, so a large spread can
//! lose a thousandth of itself over a short run's last tenth and still reach
//! consensus. The fall over the tenth before the last gives its deceleration,
//! and with it the fall still to come (an exponential slowdown's `v / decay`,
//! unbounded when it does not slow); more than [`SETTLED_CHANGE`] of the
//! spread to come is still shrinking. The rate of the last tenth's fall
//! gives the time still needed, `ln(spread / tol) / rate`.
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

/// The noise band, in multiples of `atol + rtol * scale`.
pub const NOISE_FACTOR: f64 = 10.0;

/// The default consensus tolerance, in multiples of `atol + rtol * scale`.
pub const DEFAULT_FACTOR: f64 = 100.0;

/// A spread whose relative fall over the last tenth of a run is at most this
/// has settled.
pub const SETTLED_CHANGE: f64 = 1e-3;

/// The fraction of a run, at its end, over which "still shrinking" is read.
pub const TAIL_FRACTION: f64 = 0.1;

/// What the solver's accuracy says about a spread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accuracy {
    /// Relative tolerance of the run.
    pub rtol: f64,
    /// Absolute tolerance of the run.
    pub atol: f64,
    /// Size of the state: the largest `|x_i|` at the end of the run.
    pub scale: f64,
}

impl Accuracy {
    /// `atol + rtol * scale`: the error the step control allows per
    /// component.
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
    /// Time still needed to reach `tol` at that rate, when the run ended
    /// while still shrinking.
    pub time_needed: Option<f64>,
    /// Why, in a sentence.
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
    let noise = acc.noise();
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
    // A steady stop already shows the state at rest.
    let to_come = if steady {
        0.0
    } else {
        fall_to_come(history, t_end, spread, noise)
    };
    let end = End {
        spread,
        tol,
        noise,
        rate,
    };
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
    let shrinking =
        history.len() >= 2 && fell > noise && fell.max(to_come) > SETTLED_CHANGE * spread;
    if let Some(m) = moving.filter(|&m| !steady && !shrinking && m > SETTLED_CHANGE * spread) {
        return end.undecided(
            None,
            format!(
                "spread {spread:.3e} has not changed over the end of the run, but the state \
                 still moves ({m:.3e} per unit of the system's fastest time scale): the run \
                 is too short to tell whether it has settled"
            ),
        );
    }
    end.above_tolerance(history.len(), shrinking, steady)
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
    fn above_tolerance(&self, len: usize, shrinking: bool, steady: bool) -> Judgement {
        let (spread, tol, rate) = (self.spread, self.tol, self.rate);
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
                 cannot show whether it has settled"
            );
            return self.undecided(None, why);
        }
        if shrinking {
            let time_needed = (rate > 0.0).then(|| (spread / tol).ln() / rate);
            let why = format!(
                "spread {spread:.3e} is still shrinking (rate {rate:.3e} per unit time) when the \
                 run ends; about {:.3e} more time units needed",
                time_needed.unwrap_or(f64::INFINITY)
            );
            return self.undecided(time_needed, why);
        }
        self.decided(
            Verdict::NoConsensus,
            format!("spread settled at {spread:.3e} > tolerance {tol:.3e}"),
        )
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

/// The fall of the spread still to come after `t_end`, projected from how
/// much the fall slowed between the tenth of the run before the last and
/// the last ([`TAIL_FRACTION`]): `v / decay` for a fall that slows at the
/// exponential rate `decay`, with `v` its speed over the last output
/// interval where that is lower (a drift that stopped inside the last tenth
/// has nothing to come); infinite when it does not slow. 0 when the history
/// cannot show a fall: too few outputs, or a spread that rose by more than
/// the `noise` band anywhere over the two tenths (an oscillating one), or
/// that no longer falls at the end.
fn fall_to_come(history: &[(f64, f64)], t_end: f64, spread: f64, noise: f64) -> f64 {
    let Some(&(t_start, _)) = history.first() else {
        return 0.0;
    };
    let span = t_end - t_start;
    let (k1, k2) = (
        last_at_or_before(history, t_end - TAIL_FRACTION * span),
        last_at_or_before(history, t_end - 2.0 * TAIL_FRACTION * span),
    );
    let ((t1, s1), (t2, s2)) = (history[k1], history[k2]);
    if k2 >= k1 || !(t_end > t1 && t1 > t2) || !(s1.is_finite() && s2.is_finite()) {
        return 0.0;
    }
    let tail = &history[k2..];
    if tail.windows(2).any(|w| !(w[1].1 <= w[0].1 + noise)) {
        return 0.0;
    }
    let ((t_a, s_a), (t_b, s_b)) = (tail[tail.len() - 2], tail[tail.len() - 1]);
    let v_end = (s_a - s_b) / (t_b - t_a);
    let v_last = (s1 - spread) / (t_end - t1);
    let v_before = (s2 - s1) / (t1 - t2);
    if !(v_end > 0.0 && v_last > 0.0 && v_before > 0.0) {
        return 0.0;
    }
    if v_last >= v_before {
        return f64::INFINITY;
    }
    // The two speeds are averages over their windows, whose midpoints lie
    // (t_end - t2) / 2 apart.
    let decay = (v_before / v_last).ln() / (0.5 * (t_end - t2));
    v_last.min(v_end) / decay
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
