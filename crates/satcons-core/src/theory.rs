//! The paper's theorems as predictions (DESIGN.md §1 table).
//!
//! | Case | Theorem | Consensus iff | Decision value |
//! |---|---|---|---|
//! | fixed undirected connected, single, any levels | 3.1 | `\|mean x0\| <= min s_i` | `mean x0` |
//! | time-varying undirected integrally connected, homogeneous | 4.1 | `\|mean x0\| <= s` | `mean x0` |
//! | same, heterogeneous, weights in `{0} U [a_min, a_max]` | 4.2 | `\|mean x0\| <= min s_i` | `mean x0` |
//! | fixed undirected connected, double, homogeneous | 5.1 | `\|mean v0\| <= s` | `v -> mean v0` |
//! | fixed directed strongly connected, single | 5.2 | `\|p . x0\| <= min s_i` | `p . x0` |
//! | asymmetric `clamp(lo_i, hi_i)`, fixed undirected connected | 3.1-asym | `max lo_i <= mean x0 <= min hi_i` | `mean x0` |
//!
//! Anything else gets `theorem = None` and the reason. Where consensus fails,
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

use serde::{Deserialize, Serialize};

use crate::error::{check_finite, check_len, Result};
use crate::model::{Model, Topology};
use crate::saturation::Saturation;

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
    /// Asymmetric saturation on a fixed undirected graph (Remark 2.2 applied to 3.1).
    T3_1Asym,
}

impl Theorem {
    /// The label used in reports: `"3.1"`, ..., `"3.1-asym"`.
    pub fn label(&self) -> &'static str {
        match self {
            Theorem::T3_1 => "3.1",
            Theorem::T4_1 => "4.1",
            Theorem::T4_2 => "4.2",
            Theorem::T5_1 => "5.1",
            Theorem::T5_2 => "5.2",
            Theorem::T3_1Asym => "3.1-asym",
        }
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
    /// consensus fails; for double integrators the velocity average).
    pub decision_value: Option<f64>,
    /// Closed-form limit of each agent's position (single integrators),
    /// NaN where the theory leaves an agent open.
    pub limit: Option<Vec<f64>>,
    /// Why, in a sentence.
    pub reason: String,
}

impl Prediction {
    /// Consensus on `c` for reasons outside the paper's theorems.
    fn settled(c: f64, n: usize, reason: String) -> Self {
        Prediction {
            theorem: None,
            consensus: Some(true),
            decision_value: Some(c),
            limit: Some(vec![c; n]),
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

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

fn all_equal(x: &[f64]) -> bool {
    x.windows(2).all(|w| w[0] == w[1])
}

/// Smallest level and the agents that have it.
fn min_levels(sat: &Saturation, n: usize) -> Option<(f64, Vec<usize>)> {
    if !matches!(sat, Saturation::Symmetric { .. }) {
        return None;
    }
    let s: Vec<f64> = (0..n).map(|i| sat.bounds(i).1).collect();
    let m = s.iter().copied().fold(f64::INFINITY, f64::min);
    Some((m, (0..n).filter(|&i| s[i] == m).collect()))
}

/// Section 4.3's closed-form limits for an undirected symmetric-saturation
/// network whose average `c` lies outside `[-s_min, s_min]`.
fn non_consensus_limit(sat: &Saturation, x0: &[f64], c: f64) -> (Option<Vec<f64>>, String) {
    let n = x0.len();
    let Some((s_min, at_min)) = min_levels(sat, n) else {
        return (None, String::new());
    };
    let sign = c.signum();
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
        return (
            Some(limit),
            format!(
                "; agents starting at or {} {} tend to it, the others end between it and the {} initial state (Section 4.3)",
                if sign > 0.0 { "below" } else { "above" },
                sign * s_min,
                if sign > 0.0 { "largest" } else { "smallest" }
            ),
        );
    }
    let mut limit = vec![sign * s_min; n];
    if let [m] = at_min[..] {
        limit[m] = n as f64 * c - (n as f64 - 1.0) * sign * s_min;
        let why = format!(
            "; agent {m} has the unique smallest level, so every other agent tends to {} and agent {m} to N*mean - (N-1)*s_min = {} (Section 4.3)",
            sign * s_min,
            limit[m]
        );
        (Some(limit), why)
    } else {
        for &m in &at_min {
            limit[m] = f64::NAN;
        }
        (
            Some(limit),
            format!(
                "; agents {at_min:?} tie at the smallest level: the others tend to {}, the theory leaves the tied agents' individual limits open (together they keep N*mean - (N-k)*s_min = {} by the conserved sum)",
                sign * s_min,
                n as f64 * c - (n - at_min.len()) as f64 * sign * s_min
            ),
        )
    }
}

/// What the theory predicts for `model` started at `x0`.
///
/// # Errors
/// `x0` of the wrong length or with non-finite entries.
pub fn predict(model: &Model, x0: &[f64]) -> Result<Prediction> {
    check_len("x0", x0.len(), model.system().dim())?;
    check_finite("x0", x0)?;
    match model {
        Model::Single(m) => predict_single(m, x0),
        Model::Double(m) => Ok(predict_double(m, x0)),
    }
}

fn predict_single(m: &crate::model::SingleIntegrator, x0: &[f64]) -> Result<Prediction> {
    let n = m.n();
    let sat = m.saturation();
    let theorem = match m.topology() {
        Topology::Fixed(g) if !g.directed() => {
            if !g.is_connected() {
                return Ok(Prediction::none(
                    "no theorem applies: the graph is not connected",
                ));
            }
            match sat {
                Saturation::Asymmetric { .. } => Theorem::T3_1Asym,
                _ => Theorem::T3_1,
            }
        }
        Topology::Fixed(g) => {
            if !g.is_strongly_connected() {
                return Ok(Prediction::none(
                    "no theorem applies: the directed graph is not strongly connected",
                ));
            }
            Theorem::T5_2
        }
        Topology::Switching(s) => {
            if !s.is_integrally_connected() {
                return Ok(Prediction::none(
                    "no theorem applies: the schedule is not integrally connected (Def. 2.3)",
                ));
            }
            if !matches!(sat, Saturation::Symmetric { .. }) {
                return Ok(Prediction::none(
                    "no theorem applies: time-varying graphs are covered for symmetric saturations only",
                ));
            }
            if sat.is_homogeneous() {
                Theorem::T4_1
            } else {
                let (lo, _) = s.weight_bounds();
                if lo <= 0.0 {
                    return Ok(Prediction::none(format!(
                        "no theorem applies: heterogeneous levels need weights in {{0}} U [a_min, a_max] with a_min > 0 (Assumption 4.2), but a weight law reaches {lo}"
                    )));
                }
                Theorem::T4_2
            }
        }
    };
    // p . x0 (directed) or mean x0 (undirected): the conserved average.
    let Some(c) = Model::Single(m.clone()).decision_quantity(x0) else {
        return Ok(Prediction::none(format!(
            "no theorem applies: the left null vector p of this directed graph is not available (computed densely up to {} agents)",
            crate::graph::DENSE_LIMIT
        )));
    };
    let what = if theorem == Theorem::T5_2 {
        "p . x0"
    } else {
        "mean x0"
    };
    if all_equal(x0) {
        return Ok(Prediction {
            theorem: None,
            consensus: Some(true),
            decision_value: Some(x0[0]),
            limit: Some(x0.to_vec()),
            reason: "x0 is already a consensus (the trivial case Assumption 3.1 sets aside)".into(),
        });
    }
    let (consensus, mut reason) = match sat {
        Saturation::Identity => {
            return Ok(Prediction::settled(c, n, format!(
                "no saturation: classical linear consensus (Olfati-Saber & Murray 2004) reaches {what} = {c} on this graph; the paper's theorems are not needed"
            )))
        }
        Saturation::Smooth { .. } => {
            return Ok(Prediction::settled(c, n, format!(
                "s*tanh(x/s) is strictly increasing on the whole line, so every equilibrium is a consensus and the storage function (LaSalle) gives convergence to {what} = {c}; no theorem of the paper is needed (convergence can be very slow when |{what}| exceeds s)"
            )))
        }
        Saturation::Asymmetric { .. } => {
            let lo = (0..n).map(|i| sat.bounds(i).0).fold(f64::NEG_INFINITY, f64::max);
            let hi = (0..n).map(|i| sat.bounds(i).1).fold(f64::INFINITY, f64::min);
            let ok = lo <= c && c <= hi;
            (
                ok,
                format!(
                    "{what} = {c} {} [max lo_i, min hi_i] = [{lo}, {hi}]",
                    if ok { "lies in" } else { "lies outside" }
                ),
            )
        }
        Saturation::Symmetric { .. } => {
            let (s_min, _) = min_levels(sat, n).expect("symmetric");
            let ok = c.abs() <= s_min;
            (
                ok,
                format!(
                    "|{what}| = {} {} min s_i = {s_min}",
                    c.abs(),
                    if ok { "<=" } else { ">" }
                ),
            )
        }
    };
    let mut limit = consensus.then(|| vec![c; n]);
    if !consensus && theorem != Theorem::T5_2 && theorem != Theorem::T3_1Asym {
        let (l, why) = non_consensus_limit(sat, x0, c);
        limit = l;
        reason.push_str(&why);
    }
    Ok(Prediction {
        theorem: Some(theorem),
        consensus: Some(consensus),
        decision_value: Some(c),
        limit,
        reason: format!("Theorem {}: {reason}", theorem.label()),
    })
}

fn predict_double(m: &crate::model::DoubleIntegrator, x0: &[f64]) -> Prediction {
    let n = m.n();
    let g = m.graph();
    let sat = m.saturation();
    if g.directed() {
        return Prediction::none(
            "no theorem applies: double integrators are covered on undirected graphs only",
        );
    }
    if !g.is_connected() {
        return Prediction::none("no theorem applies: the graph is not connected");
    }
    let Some((s, _)) = min_levels(sat, n).filter(|_| sat.is_homogeneous()) else {
        return Prediction::none(
            "no theorem applies: Theorem 5.1 covers homogeneous symmetric velocity saturations only",
        );
    };
    let (pos, vel) = x0.split_at(n);
    let c = mean(vel);
    if all_equal(pos) && all_equal(vel) {
        return Prediction {
            theorem: None,
            consensus: Some(true),
            decision_value: Some(c),
            limit: None,
            reason: "x0 is already a consensus (the trivial case Assumption 3.1 sets aside)".into(),
        };
    }
    let ok = c.abs() <= s;
    Prediction {
        theorem: Some(Theorem::T5_1),
        consensus: Some(ok),
        decision_value: Some(c),
        limit: None,
        reason: format!(
            "Theorem 5.1: |mean v0| = {} {} s = {s}{}",
            c.abs(),
            if ok { "<=" } else { ">" },
            if ok {
                "; velocities agree on mean v0 and positions on each other"
            } else {
                ""
            }
        ),
    }
}
