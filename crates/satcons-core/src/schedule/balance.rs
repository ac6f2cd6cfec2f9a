//! Whether a directed schedule is weight-balanced at all times, decided in
//! exact arithmetic.
//!
//! Agent `i`'s imbalance in a segment is `sum_j a_ij(t) - sum_j a_ji(t)`
//! (in-weight minus out-weight). Each weight law splits into a constant
//! part and, for a `Sine` with `omega != 0`, a wave `amplitude *
//! sin(omega t + phase)`. The imbalance vanishes for every `t` when the
//! constant parts cancel and, within each group of bitwise equal `(omega,
//! phase)`, the amplitudes cancel: then each group's waves are one sinusoid
//! with amplitude 0. The converse fails only for waves that cancel across
//! groups (phases `0` and `2 pi`), which are reported unbalanced: the test
//! never claims a balance that does not hold.

use std::cmp::Ordering;

use super::{Segment, WeightLaw};
use crate::error::Result;
use crate::interrupt::Poll;
use crate::limits;
use crate::sums::ExactSum;

/// What a term of an agent's imbalance multiplies: `1`, or the wave
/// `sin(omega t + phase)` with the bits of `(omega, phase)`.
type Part = Option<(u64, u64)>;

/// The parts of `law` with their coefficients.
fn parts(law: WeightLaw) -> [(Part, f64); 2] {
    match law {
        WeightLaw::Const { a } => [(None, a), (None, 0.0)],
        WeightLaw::Sine { omega: 0.0, .. } => [(None, law.at(0.0)), (None, 0.0)],
        WeightLaw::Sine {
            offset,
            amplitude,
            omega,
            phase,
        } => {
            // `+ 0.0` maps -0.0 to 0.0: the same wave, one key.
            let key = ((omega + 0.0).to_bits(), (phase + 0.0).to_bits());
            [(None, offset), (Some(key), amplitude)]
        }
    }
}

/// Whether every segment is balanced at all times.
///
/// Memory: a list of four terms of 32 bytes per edge of the largest
/// segment, checked against the budget.
///
/// # Errors
/// [`crate::ode::Error::MemoryBudget`] naming the edges, or an interrupt.
pub(super) fn all_balanced(segments: &[Segment], poll: &mut Poll) -> Result<bool> {
    let mut terms: Vec<(usize, Part, f64)> = Vec::new();
    for seg in segments {
        terms.clear();
        let need = seg.edges.len().saturating_mul(4);
        limits::try_reserve("edges", &mut terms, need)?;
        for &(i, j, law) in &seg.edges {
            poll.check("checking the schedule's balance")?;
            for (part, c) in parts(law) {
                if c != 0.0 {
                    // In-weight of the listener, out-weight of the speaker.
                    terms.push((i, part, c));
                    terms.push((j, part, -c));
                }
            }
        }
        terms.sort_unstable_by_key(|a| (a.0, a.1));
        let mut k = 0;
        while k < terms.len() {
            let (agent, part, _) = terms[k];
            let mut sum = ExactSum::new();
            while k < terms.len() && (terms[k].0, terms[k].1) == (agent, part) {
                poll.check("checking the schedule's balance")?;
                sum.add(terms[k].2);
                k += 1;
            }
            if sum.signum() != Ordering::Equal {
                return Ok(false);
            }
        }
    }
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seg(edges: Vec<(usize, usize, WeightLaw)>) -> Segment {
        Segment {
            duration: 1.0,
            edges,
        }
    }

    fn balanced(_n: usize, edges: Vec<(usize, usize, WeightLaw)>) -> bool {
        all_balanced(&[seg(edges)], &mut Poll::new()).unwrap()
    }

    const fn c(a: f64) -> WeightLaw {
        WeightLaw::Const { a }
    }

    fn sine(offset: f64, amplitude: f64, omega: f64, phase: f64) -> WeightLaw {
        WeightLaw::Sine {
            offset,
            amplitude,
            omega,
            phase,
        }
    }

    #[test]
    fn constant_weights_balance_exactly() {
        // A directed ring: each agent hears one and is heard by one.
        assert!(balanced(
            3,
            vec![(0, 1, c(2.0)), (1, 2, c(2.0)), (2, 0, c(2.0))]
        ));
        assert!(!balanced(
            3,
            vec![(0, 1, c(2.0)), (1, 2, c(2.0)), (2, 0, c(3.0))]
        ));
        // 0.1 + 0.2 != 0.3 in doubles: the exact sums tell them apart,
        // where the rounded sum 0.1 + 0.2 - 0.3 = 5.6e-17 would need a
        // tolerance.
        let (a, b) = (0.1, 0.2);
        let split = |third| vec![(0, 1, c(a)), (0, 2, c(b)), (1, 0, c(a)), (2, 0, c(third))];
        assert!(!balanced(3, split(0.3)));
        assert!(balanced(3, split(b)));
        // A one-way edge alone is not balanced; both ways are.
        assert!(!balanced(2, vec![(0, 1, c(1.0))]));
        assert!(balanced(2, vec![(0, 1, c(1.0)), (1, 0, c(1.0))]));
        assert!(balanced(4, vec![]));
    }

    #[test]
    fn waves_balance_within_their_frequency_and_phase() {
        let ring = |l0, l1, l2| vec![(0, 1, l0), (1, 2, l1), (2, 0, l2)];
        let w = sine(2.0, 1.0, 1.5, 0.3);
        assert!(balanced(3, ring(w, w, w)));
        // A constant and a Sine with the same offset do not balance.
        assert!(!balanced(3, ring(w, w, c(2.0))));
        // Other phases or frequencies are other groups.
        assert!(!balanced(3, ring(w, w, sine(2.0, 1.0, 1.5, 0.4))));
        assert!(!balanced(3, ring(w, w, sine(2.0, 1.0, 1.6, 0.3))));
        // Two waves of the group summing to the third's amplitude.
        let edges = vec![
            (0, 1, sine(1.0, 0.25, 1.5, 0.3)),
            (0, 2, sine(1.0, 0.5, 1.5, 0.3)),
            (1, 0, sine(1.0, 0.25, 1.5, 0.3)),
            (2, 0, sine(1.0, 0.5, 1.5, 0.3)),
        ];
        assert!(balanced(3, edges));
        // omega = 0 is the constant it evaluates to.
        let flat = sine(1.0, 1.0, 0.0, std::f64::consts::FRAC_PI_2);
        assert!(balanced(3, ring(flat, flat, c(flat.at(0.0)))));
        // The -0.0 phase is the 0.0 one.
        assert!(balanced(
            3,
            ring(
                sine(2.0, 1.0, 1.0, 0.0),
                sine(2.0, 1.0, 1.0, -0.0),
                sine(2.0, 1.0, 1.0, 0.0)
            )
        ));
    }

    #[test]
    fn every_segment_is_asked() {
        let good = seg(vec![(0, 1, c(1.0)), (1, 0, c(1.0))]);
        let bad = seg(vec![(0, 1, c(1.0))]);
        let mut poll = Poll::new();
        assert!(all_balanced(&[good.clone(), good.clone()], &mut poll).unwrap());
        assert!(!all_balanced(&[good, bad], &mut poll).unwrap());
    }
}
