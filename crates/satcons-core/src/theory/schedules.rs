//! What the theory says on the schedules the paper does not cover: directed
//! ones (its open problem), and double integrators on any schedule. No
//! verdict is given; the reason says what is known, and the decision value
//! is the conserved average where one exists (the only value a consensus
//! could take), else none.

use super::{show, Average, Prediction};
use crate::error::Result;
use crate::interrupt::Poll;
use crate::model::DoubleIntegrator;
use crate::schedule::Schedule;

/// Why a schedule that is not balanced has no conserved average.
const NOT_INVARIANT: &str = "the weighted average is not invariant on a time-varying directed graph \
     (a segment is not weight-balanced, so 1^T L(t) != 0, and no fixed p has p^T L(t) = 0 for every \
     t); the paper leaves this case open";

/// The prediction with no verdict and the conserved average `avg`, if any.
fn open(avg: Option<Average<'_>>, reason: String) -> Prediction {
    Prediction {
        decision_value: avg.and_then(|a| a.value()),
        ..Prediction::none(reason)
    }
}

/// Single integrators on a directed schedule.
pub(super) fn directed_single(s: &Schedule, x0: &[f64]) -> Result<Prediction> {
    if !s.is_balanced() {
        return Ok(Prediction::none(format!(
            "no theorem applies: {NOT_INVARIANT}"
        )));
    }
    let avg = Average::mean(x0, &mut Poll::new())?;
    let c = show(avg.value());
    Ok(open(
        Some(avg),
        format!(
            "no theorem applies: every segment of this directed schedule is weight-balanced, so the \
             plain average is invariant (mean x0 = {c}, the only value a consensus can take) and the \
             storage function never rises; but the paper's argument for time-varying graphs \
             (Theorem 4.1) also uses symmetric weights (the sum of the k largest states never \
             increases only then), so no theorem is proven for balanced digraphs"
        ),
    ))
}

/// Double integrators on a schedule.
pub(super) fn double(m: &DoubleIntegrator, s: &Schedule, x0: &[f64]) -> Result<Prediction> {
    let theorem = "no theorem applies: Theorem 5.1 covers double integrators on a fixed graph; on a \
                   schedule its energy 1/2 sum a_ij(t) (x_i - x_j)^2 + sum v^2 moves with the weights \
                   and jumps at the switches, so its argument does not carry over";
    if s.directed() && !s.is_balanced() {
        return Ok(Prediction::none(format!(
            "{theorem}; and mean v is not conserved: {NOT_INVARIANT}"
        )));
    }
    let Some(vel) = x0.get(m.n()..) else {
        return Ok(Prediction::none(
            "x0 does not hold n positions and n velocities",
        ));
    };
    let avg = Average::mean(vel, &mut Poll::new())?;
    let c = show(avg.value());
    let why = if s.directed() {
        "every segment is weight-balanced, so "
    } else {
        ""
    };
    Ok(open(
        Some(avg),
        format!("{theorem}; {why}mean v is conserved (mean v0 = {c}, the only common velocity a consensus can have)"),
    ))
}
