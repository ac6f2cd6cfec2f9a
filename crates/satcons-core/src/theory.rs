//! The paper's theorems as predictions (the mathematics: `docs/theory.md`).
//!
//! | Case | Theorem | Consensus iff | Decision value |
//! |---|---|---|---|
//! | fixed undirected connected, single, any levels | 3.1 | `\|mean x0\| <= min s_i` | `mean x0` |
//! | time-varying undirected integrally connected, homogeneous | 4.1 | `\|mean x0\| <= s` | `mean x0` |
//! | same, heterogeneous, weights in `{0} U [a_min, a_max]` | 4.2 | `\|mean x0\| <= min s_i` | `mean x0` |
//! | fixed undirected connected, double, homogeneous | 5.1 | `\|mean v0\| <= s` | `v -> mean v0` |
//! | fixed directed strongly connected, single | 5.2 | `\|p . x0\| <= min s_i` | `p . x0` |
//! | asymmetric `clamp(lo_i, hi_i)`, fixed undirected connected | 3.1-asym | `max lo_i <= mean x0 <= min hi_i` | `mean x0` |
//! | asymmetric `clamp(lo_i, hi_i)`, fixed directed strongly connected | 5.2-asym | `max lo_i <= p . x0 <= min hi_i` | `p . x0` |
//!
//! Anything else gets `theorem = None` and the reason (directed schedules and
//! double integrators on schedules among them, with the conserved average as
//! the decision value where one exists). Where consensus fails,
//! §4.3 gives some limits in closed form; [`Prediction::limit`] holds them,
//! with NaN for agents the theory leaves open.
//!
//! ```
//! use satcons_core::{graph::Graph, model::SingleIntegrator, saturation::Saturation, theory::*};
//! let g = Graph::path(3).unwrap();
//! let m = SingleIntegrator::fixed(g, Saturation::heterogeneous(vec![1.0, 2.0, 3.0]).unwrap()).unwrap();
//! let p = predict(&m.into(), &[3.0, 2.0, 1.0]).unwrap();   // mean 2 > min s = 1
//! assert_eq!(p.theorem, Some(Theorem::T3_1));
//! assert_eq!(p.consensus, Some(false));
//! // Unique smallest level at agent 0: the others tend to 1, agent 0 to 3*2 - 2*1 = 4.
//! assert_eq!(p.limit.unwrap(), vec![4.0, 1.0, 1.0]);
//! ```

use std::cmp::Ordering;

use serde::{Deserialize, Serialize};

use crate::error::{check_finite, check_len, Result};
use crate::interrupt::Poll;
use crate::model::{Model, Topology};
use crate::saturation::Saturation;
use crate::sums::ExactSum;

mod schedules;
pub mod vector;

/// Which result of the paper applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Theorem {
    /// Fixed undirected graph (Theorem 3.1).
    T3_1,
    /// Time-varying graph, homogeneous (Theorem 4.1).
    T4_1,
    /// Time-varying graph, heterogeneous (Theorem 4.2).
    T4_2,
    /// Double integrators (Theorem 5.1).
    T5_1,
    /// Directed fixed graph (Theorem 5.2).
    T5_2,
    /// Asymmetric saturation on a fixed undirected graph (Remark 2.3 applied to 3.1).
    T3_1Asym,
    /// Asymmetric saturation on a fixed strongly connected digraph (Remark
    /// 2.3 applied to 5.2).
    T5_2Asym,
}

impl Theorem {
    /// The label used in reports: `"3.1"`, ..., `"3.1-asym"`, `"5.2-asym"`.
    pub fn label(&self) -> &'static str {
        match self {
            Theorem::T3_1 => "3.1",
            Theorem::T4_1 => "4.1",
            Theorem::T4_2 => "4.2",
            Theorem::T5_1 => "5.1",
            Theorem::T5_2 => "5.2",
            Theorem::T3_1Asym => "3.1-asym",
            Theorem::T5_2Asym => "5.2-asym",
        }
    }

    /// Whether the theorem is about a directed graph, whose conserved
    /// average is `p . x0`.
    fn directed(&self) -> bool {
        matches!(self, Theorem::T5_2 | Theorem::T5_2Asym)
    }
}

/// What the theory says about one initial state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Prediction {
    /// The theorem used, if one applies.
    pub theorem: Option<Theorem>,
    /// Whether consensus is reached (`None`: the theory does not say).
    pub consensus: Option<bool>,
    /// The group decision value (or the conserved weighted average when
    /// consensus fails; for double integrators the velocity average),
    /// rounded once from exact sums; `None` when the theory does not say or
    /// it is beyond the range of doubles (the reason then says so).
    pub decision_value: Option<f64>,
    /// Closed-form limit of each agent's position (single integrators),
    /// NaN where the theory leaves an agent open.
    pub limit: Option<Vec<f64>>,
    /// Why, in a sentence.
    pub reason: String,
}

impl Prediction {
    /// Consensus on `c` for reasons outside the paper's theorems.
    fn settled(c: Option<f64>, n: usize, reason: String) -> Self {
        Prediction {
            theorem: None,
            consensus: Some(true),
            decision_value: c,
            limit: c.map(|c| vec![c; n]),
            reason,
        }
    }

    fn none(reason: impl Into<String>) -> Self {
        Prediction {
            theorem: None,
            consensus: None,
            decision_value: None,
            limit: None,
            reason: reason.into(),
        }
    }
}

/// A conserved average `sum_i w_i x_i / sum_i w_i` (`w_i = 1` for a plain
/// mean), held as exact sums.
///
/// Rounded sums would make the verdict depend on the order of the agents
/// (and overflow: `1.7e308 + 1.7e308` is `inf`); the exact sums do neither.
/// [`Average::cmp`] compares the exact average with a level, and
/// [`Average::value`] rounds it once, so both depend on the multiset of
/// terms alone: every permutation of `x0` gives the same bits.
struct Average<'a> {
    /// `sum_i w_i x_i`.
    num: ExactSum,
    /// `None` for the plain mean, else the weights `w`.
    weights: Option<&'a [f64]>,
    /// The number of terms (for the plain mean).
    n: usize,
}

/// Terms summed between two polls for an interrupt (a few hundred
/// microseconds of work).
const CHUNK: usize = 1 << 15;

/// Sums `add(chunk)` over `0..len` in chunks, polling between them, so that
/// a very large `x0` still stops promptly on Ctrl-C.
fn chunked(poll: &mut Poll, len: usize, mut add: impl FnMut(std::ops::Range<usize>)) -> Result<()> {
    let mut start = 0;
    while start < len {
        let end = start.saturating_add(CHUNK).min(len);
        add(start..end);
        poll.check("predict")?;
        start = end;
    }
    Ok(())
}

impl<'a> Average<'a> {
    fn mean(x: &[f64], poll: &mut Poll) -> Result<Self> {
        let mut num = ExactSum::new();
        chunked(poll, x.len(), |r| x[r].iter().for_each(|&v| num.add(v)))?;
        Ok(Average {
            num,
            weights: None,
            n: x.len(),
        })
    }

    /// `p . x / sum p`, or `None` unless `sum p > 0` (and `p` fits `x`).
    fn weighted(p: &'a [f64], x: &[f64], poll: &mut Poll) -> Result<Option<Self>> {
        if p.len() != x.len() {
            return Ok(None);
        }
        let (mut num, mut den) = (ExactSum::new(), ExactSum::new());
        chunked(poll, x.len(), |r| {
            for (&w, &v) in p[r.clone()].iter().zip(&x[r]) {
                num.add_product(w, v);
                den.add(w);
            }
        })?;
        Ok((den.signum() == Ordering::Greater).then_some(Average {
            num,
            weights: Some(p),
            n: x.len(),
        }))
    }

    /// The average rounded to a double (`None` if it is out of range, which
    /// a convex combination of finite numbers never is for the plain mean).
    fn value(&self) -> Option<f64> {
        match self.weights {
            None => self.num.div_count(self.n as u64),
            Some(p) => self.num.ratio(&ExactSum::of(p)),
        }
    }

    /// `num - t * sum_i w_i`, exactly.
    fn minus(&self, t: f64, poll: &mut Poll) -> Result<ExactSum> {
        let mut d = self.num.clone();
        match self.weights {
            // n is below 2^53 (each agent takes memory), so `n as f64` is exact.
            None => d.add_product(-t, self.n as f64),
            Some(p) => chunked(poll, p.len(), |r| {
                p[r].iter().for_each(|&w| d.add_product(-t, w))
            })?,
        }
        Ok(d)
    }

    /// The exact average against `t` (the weights sum to a positive number).
    fn cmp(&self, t: f64, poll: &mut Poll) -> Result<Ordering> {
        Ok(self.minus(t, poll)?.signum())
    }

    /// `average - t`, rounded once from the exact difference.
    fn excess(&self, t: f64, poll: &mut Poll) -> Result<Option<f64>> {
        let d = self.minus(t, poll)?;
        Ok(match self.weights {
            None => d.div_count(self.n as u64),
            Some(p) => d.ratio(&ExactSum::of(p)),
        })
    }

    /// Where the average rounds to the bound `t` it lies outside of, the
    /// sentence saying by how much it exceeds it: the printed comparison
    /// would otherwise read `1 > 1`, and a run, which cannot resolve the
    /// difference, reaches consensus at the bound to within any tolerance.
    fn beyond_note(&self, t: f64, poll: &mut Poll) -> Result<String> {
        if self.value() != Some(t) {
            return Ok(String::new());
        }
        let by = self.excess(t, poll)?.unwrap_or(0.0);
        Ok(format!(
            " (the exact average differs from {t} by {by:e}, which the double shown rounds \
             away; no run can tell the limit this predicts from a consensus at the level)"
        ))
    }

    /// `lo <= average <= hi`, exactly.
    fn within(&self, lo: f64, hi: f64, poll: &mut Poll) -> Result<bool> {
        Ok(self.cmp(lo, poll)? != Ordering::Less && self.cmp(hi, poll)? != Ordering::Greater)
    }
}

/// An average for a reason string, saying so when it is not a double.
fn show(c: Option<f64>) -> String {
    c.map_or_else(|| "(beyond the range of doubles)".into(), |c| c.to_string())
}

fn all_equal(x: &[f64]) -> bool {
    x.windows(2).all(|w| w[0] == w[1])
}

/// Whether every agent's output is the same at `x` (so nothing moves): an
/// equal state above the smallest of unequal levels is not at rest, since
/// the agents saturated lower pull the others apart.
fn at_rest(sat: &Saturation, x: &[f64]) -> bool {
    let mut outputs = x.iter().enumerate().map(|(i, &v)| sat.value(i, v));
    match outputs.next() {
        Some(first) => outputs.all(|y| y == first),
        None => true,
    }
}

/// Smallest level and the agents that have it.
fn min_levels(sat: &Saturation, n: usize) -> Option<(f64, Vec<usize>)> {
    if !matches!(sat, Saturation::Symmetric { .. }) {
        return None;
    }
    let s: Vec<f64> = (0..n).map(|i| sat.bounds_of(i).1).collect();
    let m = s.iter().copied().fold(f64::INFINITY, f64::min);
    Some((m, (0..n).filter(|&i| s[i] == m).collect()))
}

/// Section 4.3's closed-form limits for an undirected symmetric-saturation
/// network whose average `c` lies outside `[-s_min, s_min]`.
/// The limits that follow from the conserved sum come from the exact sum too
/// (`N * mean` can overflow where `N * mean - (N-1) s_min` does not), and are
/// NaN, with a word in the reason, when they are beyond the doubles' range.
fn non_consensus_limit(
    sat: &Saturation,
    x0: &[f64],
    avg: &Average,
    poll: &mut Poll,
) -> Result<(Option<Vec<f64>>, String)> {
    let n = x0.len();
    let Some((s_min, at_min)) = min_levels(sat, n) else {
        return Ok((None, String::new()));
    };
    let sign = if avg.cmp(0.0, poll)? == Ordering::Less {
        -1.0
    } else {
        1.0
    };
    // sum x0 - k * sign * s_min, exactly, then rounded once.
    let rest = |k: usize| {
        let mut r = avg.num.clone();
        r.add_product(-sign * s_min, k as f64);
        r.value()
    };
    if sat.is_homogeneous() {
        let limit: Vec<f64> = x0
            .iter()
            .map(|&x| {
                if sign * x <= s_min {
                    sign * s_min
                } else {
                    f64::NAN
                }
            })
            .collect();
        return Ok((
            Some(limit),
            format!(
                "; agents starting at or {} {} tend to it, the others end between it and the {} initial state (Section 4.3)",
                if sign > 0.0 { "below" } else { "above" },
                sign * s_min,
                if sign > 0.0 { "largest" } else { "smallest" }
            ),
        ));
    }
    let mut limit = vec![sign * s_min; n];
    if let [m] = at_min[..] {
        let own = rest(n - 1);
        limit[m] = own.unwrap_or(f64::NAN);
        let why = format!(
            "; agent {m} has the unique smallest level, so every other agent tends to {} and agent {m} to N*mean - (N-1)*s_min = {} (Section 4.3)",
            sign * s_min,
            show(own)
        );
        Ok((Some(limit), why))
    } else {
        for &m in &at_min {
            limit[m] = f64::NAN;
        }
        Ok((
            Some(limit),
            format!(
                "; agents {at_min:?} tie at the smallest level: the others tend to {}, the theory leaves the tied agents' individual limits open (together they keep N*mean - (N-k)*s_min = {} by the conserved sum)",
                sign * s_min,
                show(rest(n - at_min.len()))
            ),
        ))
    }
}

/// What the theory predicts for `model` started at `x0`.
///
/// # Errors
/// `x0` of the wrong length or with non-finite entries;
/// [`crate::ode::Error::Interrupted`] when the caller's interrupt check fires
/// while the averages are summed.
pub fn predict(model: &Model, x0: &[f64]) -> Result<Prediction> {
    check_len("x0", x0.len(), model.system().dim())?;
    check_finite("x0", x0)?;
    match model {
        Model::Single(m) => predict_single(m, x0),
        Model::Double(m) => predict_double(m, x0),
        Model::Vector(m) => vector::predict(m, x0),
    }
}

fn predict_single(m: &crate::model::SingleIntegrator, x0: &[f64]) -> Result<Prediction> {
    if let Topology::Switching(s) = m.topology() {
        if s.directed() {
            return schedules::directed_single(s, x0);
        }
    }
    let mut poll = Poll::new();
    let n = m.n();
    let sat = m.saturation();
    let theorem = match single_theorem(m) {
        Ok(t) => t,
        Err(none) => return Ok(none),
    };
    let avg = match conserved_average(m, theorem, x0, &mut poll)? {
        Ok(avg) => avg,
        Err(none) => return Ok(none),
    };
    let c = avg.value();
    let what = if theorem.directed() {
        "p . x0"
    } else {
        "mean x0"
    };
    if all_equal(x0) && at_rest(sat, x0) {
        return Ok(Prediction {
            theorem: None,
            consensus: Some(true),
            decision_value: x0.first().copied(),
            limit: Some(x0.to_vec()),
            reason: "x0 is already a consensus (the trivial case Assumption 3.1 sets aside)".into(),
        });
    }
    let (consensus, mut reason) = match region_test(sat, n, &avg, what, &mut poll)? {
        Ok(verdict) => verdict,
        Err(settled) => return Ok(settled),
    };
    let mut limit = consensus.then(|| c.map(|c| vec![c; n])).flatten();
    if !consensus && !theorem.directed() && theorem != Theorem::T3_1Asym {
        let (l, why) = non_consensus_limit(sat, x0, &avg, &mut poll)?;
        limit = l;
        reason.push_str(&why);
    }
    Ok(Prediction {
        theorem: Some(theorem),
        consensus: Some(consensus),
        decision_value: c,
        limit,
        reason: format!("Theorem {}: {reason}", theorem.label()),
    })
}

/// The theorem whose hypotheses the single-integrator model meets, or the
/// prediction that none applies, with the hypothesis that fails.
fn single_theorem(m: &crate::model::SingleIntegrator) -> std::result::Result<Theorem, Prediction> {
    let sat = m.saturation();
    let none = |why: String| Err(Prediction::none(format!("no theorem applies: {why}")));
    match m.topology() {
        Topology::Fixed(g) if !g.directed() => {
            if !g.is_connected() {
                return none("the graph is not connected".into());
            }
            Ok(match sat {
                Saturation::Asymmetric { .. } => Theorem::T3_1Asym,
                _ => Theorem::T3_1,
            })
        }
        Topology::Fixed(g) => {
            if !g.is_strongly_connected() {
                return none("the directed graph is not strongly connected".into());
            }
            Ok(match sat {
                Saturation::Asymmetric { .. } => Theorem::T5_2Asym,
                _ => Theorem::T5_2,
            })
        }
        Topology::Switching(s) => {
            if !s.is_integrally_connected() {
                return none("the schedule is not integrally connected (Def. 2.3)".into());
            }
            if !matches!(sat, Saturation::Symmetric { .. }) {
                return none(
                    "time-varying graphs are covered for symmetric saturations only".into(),
                );
            }
            if sat.is_homogeneous() {
                return Ok(Theorem::T4_1);
            }
            let (lo, _) = s.weight_bounds();
            if lo <= 0.0 {
                return none(format!(
                    "heterogeneous levels need weights in {{0}} U [a_min, a_max] with a_min > 0 (Assumption 4.2), but a weight law reaches {lo}"
                ));
            }
            Ok(Theorem::T4_2)
        }
    }
}

/// The average the flow conserves: `p . x0` for Theorem 5.2 (directed
/// graphs), `mean x0` otherwise; the prediction that no theorem applies
/// where `p` is not available.
fn conserved_average<'m>(
    m: &'m crate::model::SingleIntegrator,
    theorem: Theorem,
    x0: &[f64],
    poll: &mut Poll,
) -> Result<std::result::Result<Average<'m>, Prediction>> {
    if !theorem.directed() {
        return Ok(Ok(Average::mean(x0, poll)?));
    }
    let weighted = match m.invariant_weights() {
        Some(p) => Average::weighted(p, x0, poll)?,
        None => None,
    };
    Ok(weighted.ok_or_else(|| {
        Prediction::none(format!(
            "no theorem applies: the left null vector p of this directed graph is not available (computed densely up to {} agents)",
            crate::graph::DENSE_LIMIT
        ))
    }))
}

/// Whether the conserved average `avg` (named `what`) lies in the region
/// where the theorem predicts consensus, with the comparison as text; or,
/// for saturations under which every run reaches consensus (none, or a
/// smooth one), the settled prediction.
fn region_test(
    sat: &Saturation,
    n: usize,
    avg: &Average<'_>,
    what: &str,
    poll: &mut Poll,
) -> Result<std::result::Result<(bool, String), Prediction>> {
    let c = avg.value();
    let shown = show(c);
    Ok(Ok(match sat {
        Saturation::Identity => {
            return Ok(Err(Prediction::settled(c, n, format!(
                "no saturation: classical linear consensus (Olfati-Saber & Murray 2004) reaches {what} = {shown} on this graph; the paper's theorems are not needed"
            ))))
        }
        Saturation::Smooth { .. } => {
            return Ok(Err(Prediction::settled(c, n, format!(
                "s*tanh(x/s) is strictly increasing on the whole line, so every equilibrium is a consensus and the storage function (LaSalle) gives convergence to {what} = {shown}; no theorem of the paper is needed (convergence can be very slow when |{what}| exceeds s)"
            ))))
        }
        Saturation::Asymmetric { .. } => {
            let lo = (0..n).map(|i| sat.bounds_of(i).0).fold(f64::NEG_INFINITY, f64::max);
            let hi = (0..n).map(|i| sat.bounds_of(i).1).fold(f64::INFINITY, f64::min);
            let ok = avg.within(lo, hi, poll)?;
            let rel = if ok { "lies in" } else { "lies outside" };
            let note = match c {
                Some(v) if !ok => avg.beyond_note(if v >= hi { hi } else { lo }, poll)?,
                _ => String::new(),
            };
            (ok, format!("{what} = {shown} {rel} [max lo_i, min hi_i] = [{lo}, {hi}]{note}"))
        }
        Saturation::Symmetric { .. } => {
            let s_min = (0..n).map(|i| sat.bounds_of(i).1).fold(f64::INFINITY, f64::min);
            let ok = avg.within(-s_min, s_min, poll)?;
            let rel = if ok { "<=" } else { ">" };
            let note = match c {
                Some(v) if !ok => avg.beyond_note(s_min.copysign(v), poll)?,
                _ => String::new(),
            };
            (ok, format!("|{what}| = {} {rel} min s_i = {s_min}{note}", show(c.map(f64::abs))))
        }
    }))
}

fn predict_double(m: &crate::model::DoubleIntegrator, x0: &[f64]) -> Result<Prediction> {
    if let Some(s) = m.schedule() {
        return schedules::double(m, s, x0);
    }
    let mut poll = Poll::new();
    let n = m.n();
    let g = m.graph();
    let sat = m.saturation();
    if g.directed() {
        return Ok(Prediction::none(
            "no theorem applies: double integrators are covered on undirected graphs only",
        ));
    }
    if !g.is_connected() {
        return Ok(Prediction::none(
            "no theorem applies: the graph is not connected",
        ));
    }
    let Some((s, _)) = min_levels(sat, n).filter(|_| sat.is_homogeneous()) else {
        return Ok(Prediction::none(
            "no theorem applies: Theorem 5.1 covers homogeneous symmetric velocity saturations only",
        ));
    };
    let Some((pos, vel)) = x0.split_at_checked(n) else {
        return Ok(Prediction::none(
            "x0 does not hold n positions and n velocities",
        ));
    };
    let avg = Average::mean(vel, &mut poll)?;
    let c = avg.value();
    if all_equal(pos) && all_equal(vel) {
        return Ok(Prediction {
            theorem: None,
            consensus: Some(true),
            decision_value: c,
            limit: None,
            reason: "x0 is already a consensus (the trivial case Assumption 3.1 sets aside)".into(),
        });
    }
    let ok = avg.within(-s, s, &mut poll)?;
    Ok(Prediction {
        theorem: Some(Theorem::T5_1),
        consensus: Some(ok),
        decision_value: c,
        limit: None,
        reason: format!(
            "Theorem 5.1: |mean v0| = {} {} s = {s}{}",
            show(c.map(f64::abs)),
            if ok { "<=" } else { ">" },
            if ok {
                "; velocities agree on mean v0 and positions on each other"
            } else {
                ""
            }
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Graph;
    use crate::model::{DoubleIntegrator, SingleIntegrator};
    use crate::rng::Draw;
    use crate::saturation::Levels;
    use proptest::prelude::*;

    fn single(g: Graph, sat: Saturation) -> Model {
        SingleIntegrator::fixed(g, sat).expect("valid model").into()
    }

    /// Verdict and decision value, as bits.
    fn key(p: &Prediction) -> (Option<bool>, Option<u64>) {
        (p.consensus, p.decision_value.map(f64::to_bits))
    }

    #[test]
    fn an_equal_state_above_a_lower_level_is_not_a_consensus() {
        // Agent 0 outputs 1.5, the others are held at 1: it is pulled
        // up and they stay, as Theorem 3.1 says for mean 1.5 > s_min = 1.
        let m = single(
            Graph::ring(4, 1).unwrap(),
            Saturation::heterogeneous(vec![4.0, 1.0, 2.0, 3.0]).unwrap(),
        );
        let p = predict(&m, &[1.5; 4]).unwrap();
        assert_eq!(p.consensus, Some(false), "{}", p.reason);
        assert_eq!(p.theorem, Some(Theorem::T3_1));
        let mut dx = [0.0f64; 4];
        crate::ode::OdeSystem::rhs(&m, 0.0, &[1.5; 4], &mut dx);
        assert!(dx.iter().any(|v| *v != 0.0), "not at rest: {dx:?}");
        // Within every level, an equal state is at rest: the trivial case.
        let p = predict(&m, &[0.5; 4]).unwrap();
        assert_eq!((p.theorem, p.consensus), (None, Some(true)));
    }

    #[test]
    fn huge_opposite_states_reach_zero_in_every_order() {
        let m = single(Graph::path(4).unwrap(), Saturation::symmetric(1.0).unwrap());
        let (a, b) = (1.7e308, -1.7e308);
        for x0 in [[a, a, b, b], [a, b, a, b], [b, b, a, a], [a, b, b, a]] {
            let p = predict(&m, &x0).unwrap();
            assert_eq!(p.consensus, Some(true), "{x0:?}: {}", p.reason);
            assert_eq!(p.decision_value, Some(0.0), "{x0:?}");
        }
        // Double integrators: the velocities' mean.
        let d: Model =
            DoubleIntegrator::new(Graph::path(4).unwrap(), Saturation::symmetric(1.0).unwrap())
                .unwrap()
                .into();
        for v in [[a, a, b, b], [a, b, b, a]] {
            let x0 = [0.0, 1.0, 2.0, 3.0, v[0], v[1], v[2], v[3]];
            let p = predict(&d, &x0).unwrap();
            assert_eq!(
                key(&p),
                (Some(true), Some(0.0f64.to_bits())),
                "{}",
                p.reason
            );
        }
    }

    #[test]
    fn a_limit_beyond_the_doubles_is_nan_and_said() {
        // The sum 4.8e308 is not a double, the mean 1.6e308 is; agent 0's
        // limit sum - 2 s_min is not.
        let sat = Saturation::heterogeneous(vec![1.0, 2.0, 3.0]).unwrap();
        let m = single(Graph::path(3).unwrap(), sat);
        let p = predict(&m, &[1.7e308, 1.6e308, 1.5e308]).unwrap();
        assert_eq!(p.consensus, Some(false));
        assert_eq!(p.decision_value, Some(1.6e308));
        let limit = p.limit.unwrap();
        assert!(
            limit[0].is_nan() && limit[1] == 1.0 && limit[2] == 1.0,
            "{limit:?}"
        );
        assert!(
            p.reason.contains("beyond the range of doubles"),
            "{}",
            p.reason
        );
        // Within range, the exact sum gives the limit with one rounding.
        let p = predict(&m, &[3.0, 2.0, 1.0]).unwrap();
        assert_eq!(p.limit.unwrap(), vec![4.0, 1.0, 1.0]);
    }

    #[test]
    fn the_verdict_is_exact_at_the_level() {
        // mean = 1 + 2^-52 / 3 rounds to 1.0 = s, but exceeds it.
        let e = f64::EPSILON;
        let m = single(Graph::path(3).unwrap(), Saturation::symmetric(1.0).unwrap());
        let p = predict(&m, &[1.0, 1.0, 1.0 + e]).unwrap();
        assert_eq!(p.decision_value, Some(1.0));
        assert_eq!(p.consensus, Some(false), "{}", p.reason);
        let p = predict(&m, &[1.0, 1.0 - e / 2.0, 1.0]).unwrap();
        assert_eq!(p.consensus, Some(true), "{}", p.reason);
        // Asymmetric bounds likewise.
        let asym = Saturation::asymmetric(Levels::Uniform(-1.0), Levels::Uniform(1.0)).unwrap();
        let m = single(Graph::path(3).unwrap(), asym);
        let p = predict(&m, &[-1.0, -1.0, -1.0 - 2.0 * e]).unwrap();
        assert_eq!(p.consensus, Some(false), "{}", p.reason);
    }

    #[test]
    fn an_asymmetric_clamp_on_a_digraph_is_named_like_the_undirected_case() {
        // A directed 3-cycle is balanced: p uniform, p . x0 = mean x0.
        let g = Graph::from_edges(3, &[(0, 1, 1.0), (1, 2, 1.0), (2, 0, 1.0)], true).unwrap();
        let asym = Saturation::asymmetric(Levels::Uniform(-0.5), Levels::Uniform(2.0)).unwrap();
        let m = single(g.clone(), asym);
        let inside = predict(&m, &[1.5, 1.5, 2.4]).unwrap(); // 1.8 in [-0.5, 2]
        assert_eq!(inside.theorem, Some(Theorem::T5_2Asym));
        assert_eq!(Theorem::T5_2Asym.label(), "5.2-asym");
        assert_eq!(inside.consensus, Some(true), "{}", inside.reason);
        assert!(
            inside.reason.starts_with("Theorem 5.2-asym"),
            "{}",
            inside.reason
        );
        let below = predict(&m, &[-0.6, -0.6, -0.6 + 0.01]).unwrap(); // -0.597 < -0.5
        assert_eq!(below.consensus, Some(false), "{}", below.reason);
        let sym = predict(&single(g, Saturation::symmetric(1.0).unwrap()), &[0.1; 3]).unwrap();
        assert_eq!(sym.theorem, None, "{}", sym.reason); // already a consensus
    }

    #[test]
    fn an_average_that_rounds_to_the_level_says_by_how_much_it_exceeds_it() {
        // 1.1 + 1.1 + 0.8 is 3 + 2^-52 exactly in the doubles given, so the
        // mean is 1 + 2^-52 / 3, shown as 1.
        let m = single(Graph::path(3).unwrap(), Saturation::symmetric(1.0).unwrap());
        let p = predict(&m, &[1.1, 1.1, 0.8]).unwrap();
        assert_eq!(p.consensus, Some(false));
        let by = 2f64.powi(-52) / 3.0;
        assert!(
            p.reason.contains(&format!("differs from 1 by {by:e}")),
            "{}",
            p.reason
        );
        // Away from the level there is nothing to add.
        let p = predict(&m, &[1.5, 1.1, 0.8]).unwrap();
        assert!(!p.reason.contains("differs"), "{}", p.reason);
    }

    #[test]
    fn the_averages_stop_when_interrupted() {
        let x = vec![1.0; 3 * CHUNK];
        let got = crate::interrupt::with_check(
            || true,
            || {
                let mut poll = Poll::new();
                std::thread::sleep(Poll::PERIOD + std::time::Duration::from_millis(5));
                Average::mean(&x, &mut poll).map(|a| a.n)
            },
        );
        assert!(
            matches!(
                got,
                Err(crate::Error::Ode(crate::ode::Error::Interrupted {
                    what: "predict"
                }))
            ),
            "{got:?}"
        );
        let mut poll = Poll::new();
        assert_eq!(Average::mean(&x, &mut poll).unwrap().value(), Some(1.0));
    }

    fn directed_cycle(n: usize) -> Graph {
        let edges: Vec<_> = (0..n).map(|i| (i, (i + 1) % n, 1.0 + i as f64)).collect();
        Graph::from_edges(n, &edges, true).unwrap()
    }

    proptest! {
        /// Permuting `x0` (and the levels with it, so the model is the same
        /// up to relabelling) gives the same verdict and decision value, to
        /// the bit; the entries mix huge values of both signs with small ones.
        #[test]
        fn predictions_do_not_depend_on_the_order_of_x0(
            x0 in prop::collection::vec(
                prop_oneof![
                    (-1.0f64..1.0).prop_map(|u| u * 1.7e308),
                    (-2.0f64..2.0),
                    Just(1.7e308),
                    Just(-1.7e308),
                ],
                2..12,
            ),
            seed in 0u64..1000,
            s in 0.5f64..3.0,
        ) {
            let n = x0.len();
            let mut y0 = x0.clone();
            Draw::new(seed).shuffle(&mut y0);
            let complete = single(Graph::complete(n).unwrap(), Saturation::symmetric(s).unwrap());
            let (a, b) = (predict(&complete, &x0).unwrap(), predict(&complete, &y0).unwrap());
            prop_assert_eq!(key(&a), key(&b), "{} / {}", a.reason, b.reason);
            prop_assert!(a.decision_value.is_some_and(f64::is_finite));
            // Directed: p . x0 with p and x0 permuted together is the same sum.
            let g = directed_cycle(n);
            let m: Model = SingleIntegrator::fixed(g, Saturation::symmetric(s).unwrap()).unwrap().into();
            let Model::Single(ref sm) = m else { unreachable!() };
            let p = sm.invariant_weights().unwrap().to_vec();
            let base = predict(&m, &x0).unwrap();
            let mut order: Vec<usize> = (0..n).collect();
            Draw::new(seed).shuffle(&mut order);
            let q: Vec<f64> = order.iter().map(|&i| p[i]).collect();
            let z: Vec<f64> = order.iter().map(|&i| x0[i]).collect();
            let (num, den) = (ExactSum::dot(&p, &x0), ExactSum::of(&p));
            let (num2, den2) = (ExactSum::dot(&q, &z), ExactSum::of(&q));
            prop_assert_eq!(num.ratio(&den).map(f64::to_bits), num2.ratio(&den2).map(f64::to_bits));
            prop_assert_eq!(base.decision_value.map(f64::to_bits), num.ratio(&den).map(f64::to_bits));
        }
    }
}
