//! Time-varying topologies: a sequence of segments, each with its own edges
//! and weight laws, optionally repeated with a period. Edges are undirected
//! by default; a directed schedule ([`Schedule::new_directed`]) reads an
//! edge `(i, j, law)` as the fixed [`Graph`]'s directed edge does: agent `i`
//! listens to agent `j`.
//!
//! Segment boundaries are discontinuities in `t`; the integrator asks for
//! them one at a time ([`Schedule::next_breakpoint`], computed by arithmetic
//! in O(log segments)), so that a schedule switching every nanosecond over a
//! long span costs no memory up front. [`Schedule::breakpoints`] lists those
//! of a span, within the memory budget.
//!
//! ```
//! use satcons_core::schedule::{Schedule, Segment, WeightLaw};
//! // The paper's Section 6.2 example (agents 1..4 of the paper are 0..3 here).
//! let s = Schedule::paper_section_6_2();
//! assert!(s.is_integrally_connected());
//! assert_eq!(s.breakpoints(0.0, 20.0).unwrap(), vec![3.0, 6.0, 10.0, 13.0, 16.0]);
//! assert_eq!(s.next_breakpoint(16.0), Some(20.0));
//! ```

use std::f64::consts::FRAC_PI_2;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::graph::Graph;
use crate::interrupt::Poll;
use crate::limits;

mod balance;
mod rooted;

/// Names a budget refusal for segment `k`'s edge list.
fn edges_of_segment(e: Error, k: usize) -> Error {
    match e {
        Error::Ode(crate::ode::Error::MemoryBudget { bytes, budget, .. }) => {
            Error::Ode(crate::ode::Error::MemoryBudget {
                what: format!("segments[{k}].edges"),
                bytes,
                budget,
            })
        }
        e => e,
    }
}

/// A weight as a function of time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "snake_case", deny_unknown_fields)]
pub enum WeightLaw {
    /// `a`.
    Const {
        /// The weight.
        a: f64,
    },
    /// `offset + amplitude * sin(omega * t + phase)`.
    Sine {
        /// Mean weight.
        offset: f64,
        /// Amplitude.
        amplitude: f64,
        /// Angular frequency (rad per time unit).
        #[serde(default = "one")]
        omega: f64,
        /// Phase (rad).
        #[serde(default)]
        phase: f64,
    },
}

fn one() -> f64 {
    1.0
}

impl WeightLaw {
    /// The weight at time `t`.
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        match *self {
            WeightLaw::Const { a } => a,
            WeightLaw::Sine {
                offset,
                amplitude,
                omega,
                phase,
            } => offset + amplitude * (omega * t + phase).sin(),
        }
    }

    /// Lower and upper bounds over all time.
    pub fn bounds(&self) -> (f64, f64) {
        match *self {
            WeightLaw::Const { a } => (a, a),
            WeightLaw::Sine {
                offset,
                amplitude,
                omega,
                ..
            } => {
                if omega == 0.0 {
                    let w = self.at(0.0);
                    (w, w)
                } else {
                    (offset - amplitude.abs(), offset + amplitude.abs())
                }
            }
        }
    }

    /// `int_a^b w(t) dt`, in closed form.
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        match *self {
            WeightLaw::Const { a: w } => w * (b - a),
            WeightLaw::Sine {
                offset,
                amplitude,
                omega,
                phase,
            } => {
                if omega == 0.0 {
                    self.at(0.0) * (b - a)
                } else {
                    offset * (b - a)
                        - amplitude / omega
                            * ((omega * b + phase).cos() - (omega * a + phase).cos())
                }
            }
        }
    }

    fn check(&self) -> std::result::Result<(), String> {
        let finite = match *self {
            WeightLaw::Const { a } => a.is_finite(),
            WeightLaw::Sine {
                offset,
                amplitude,
                omega,
                phase,
            } => [offset, amplitude, omega, phase]
                .iter()
                .all(|v| v.is_finite()),
        };
        if !finite {
            return Err("has a non-finite parameter".into());
        }
        let (lo, hi) = self.bounds();
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(format!(
                "has weights up to {hi:e}: offset + |amplitude| is not a finite number"
            ));
        }
        if lo < 0.0 {
            return Err(format!("goes negative (its minimum is {lo})"));
        }
        if hi <= 0.0 {
            return Err("is never positive".into());
        }
        Ok(())
    }
}

/// One stretch of time with a fixed edge set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    /// How long the segment lasts (> 0).
    pub duration: f64,
    /// Edges `(i, j, law)`: undirected, or (in a directed schedule) agent
    /// `i` listening to agent `j`.
    pub edges: Vec<(usize, usize, WeightLaw)>,
}

/// A time-varying topology over `n` agents, undirected or directed.
///
/// Time starts at 0 with the first segment. A periodic schedule repeats with
/// period `sum durations`, before 0 as after; a finite one keeps its first
/// segment before 0 and its last segment forever.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ScheduleData", into = "ScheduleData")]
pub struct Schedule {
    n: usize,
    segments: Vec<Segment>,
    periodic: bool,
    /// Segment start times within one pass, plus the end: `starts[k]..starts[k+1]`.
    starts: Vec<f64>,
    /// Upper bound on each agent's weighted degree over all time.
    max_degree: Vec<f64>,
    /// Upper bound on each agent's column of the Laplacian over all time:
    /// its degree, or on a directed schedule the largest weight on it where
    /// that is larger.
    max_column: Vec<f64>,
    /// Whether edges are one-way.
    directed: bool,
    /// Whether every segment is weight-balanced at all times (always for
    /// undirected schedules; see [`Schedule::is_balanced`]).
    balanced: bool,
}

/// Serialised form of a [`Schedule`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduleData {
    /// Number of agents.
    pub n: usize,
    /// The segments, in order.
    pub segments: Vec<Segment>,
    /// Whether the sequence repeats.
    #[serde(default)]
    pub periodic: bool,
    /// Whether edges are one-way (left out when false, so that undirected
    /// schedules keep their serialised form).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub directed: bool,
}

impl TryFrom<ScheduleData> for Schedule {
    type Error = Error;
    fn try_from(d: ScheduleData) -> Result<Self> {
        Schedule::build(d.n, d.segments, d.periodic, d.directed)
    }
}

impl From<Schedule> for ScheduleData {
    fn from(s: Schedule) -> Self {
        ScheduleData {
            n: s.n,
            segments: s.segments,
            periodic: s.periodic,
            directed: s.directed,
        }
    }
}

impl Schedule {
    /// Builds and checks an undirected schedule.
    ///
    /// # Errors
    /// No agents or segments, a duration not positive and finite, an edge out
    /// of range, a self-loop, a duplicate edge within a segment, or a weight
    /// law that is not finite or goes negative.
    pub fn new(n: usize, segments: Vec<Segment>, periodic: bool) -> Result<Self> {
        Self::build(n, segments, periodic, false)
    }

    /// Builds and checks a directed schedule: an edge `(i, j, law)` means
    /// agent `i` listens to agent `j` (`a_ij(t) = law(t)`), as for a fixed
    /// directed [`Graph`]. Each segment's edges are kept sorted by `(i, j)`,
    /// the order of the fixed graph's rows, so that a one-segment schedule
    /// of constant weights computes its right-hand side with the same
    /// additions as that graph. Also finds whether every segment is
    /// weight-balanced ([`Schedule::is_balanced`]).
    ///
    /// ```
    /// use satcons_core::schedule::{Schedule, Segment, WeightLaw};
    /// let ring = Segment {
    ///     duration: 1.0,
    ///     edges: vec![(1, 0, WeightLaw::Const { a: 2.0 }), (2, 1, WeightLaw::Const { a: 2.0 }),
    ///                 (0, 2, WeightLaw::Const { a: 2.0 })],
    /// };
    /// let s = Schedule::new_directed(3, vec![ring], false).unwrap();
    /// assert!(s.directed() && s.is_balanced());
    /// assert_eq!(s.segments()[0].edges[0].0, 0); // sorted by (i, j)
    /// ```
    ///
    /// # Errors
    /// As [`Schedule::new`]; `(i, j)` and `(j, i)` are two edges here.
    pub fn new_directed(n: usize, segments: Vec<Segment>, periodic: bool) -> Result<Self> {
        Self::build(n, segments, periodic, true)
    }

    /// [`Schedule::new`] or [`Schedule::new_directed`].
    fn build(n: usize, mut segments: Vec<Segment>, periodic: bool, directed: bool) -> Result<Self> {
        if n == 0 {
            return Err(Error::EmptyGraph);
        }
        if segments.is_empty() {
            return Err(Error::Ode(crate::ode::Error::BadParameter {
                name: "segments",
                value: "[]".into(),
                why: "a schedule needs at least one segment".into(),
            }));
        }
        let mut starts = limits::with_capacity("segments", segments.len() + 1)?;
        starts.push(0.0);
        let mut max_degree = limits::vec_of("n", n, 0.0)?;
        let mut max_column = limits::vec_of("n", n, 0.0)?;
        // One degree vector for all segments, reset only where a segment
        // touched it: the cost is O(n + edges), not O(n * segments).
        let mut deg = limits::vec_of("n", n, 0.0)?;
        let mut touched: Vec<usize> = Vec::new();
        let mut seen = std::collections::HashSet::new();
        let mut poll = Poll::new();
        for (k, seg) in segments.iter().enumerate() {
            if !(seg.duration.is_finite() && seg.duration > 0.0) {
                return Err(Error::Ode(crate::ode::Error::BadParameter {
                    name: "duration",
                    value: seg.duration.to_string(),
                    why: format!("segment {k} needs a positive finite duration"),
                }));
            }
            let end = starts[k] + seg.duration;
            if !end.is_finite() {
                return Err(Error::Ode(crate::ode::Error::BadParameter {
                    name: "duration",
                    value: seg.duration.to_string(),
                    why: format!("segment {k} ends at {end}: the schedule's length must be finite"),
                }));
            }
            starts.push(end);
            seen.clear();
            // The set's and the touched list's sizes follow from the edge
            // list: estimated (as 2 * 16 bytes and 2 * 8 bytes an edge) first.
            limits::check("edges", limits::bytes::<[u64; 6]>(seg.edges.len()))
                .map_err(|e| edges_of_segment(e, k))?;
            seen.reserve(seg.edges.len());
            touched.clear();
            for &(i, j, law) in &seg.edges {
                poll.check("building a schedule")?;
                if i >= n || j >= n {
                    return Err(Error::EdgeOutOfRange { i, j, n });
                }
                if i == j {
                    return Err(Error::SelfLoop { i });
                }
                let key = if directed {
                    (i, j)
                } else {
                    (i.min(j), i.max(j))
                };
                if !seen.insert(key) {
                    return Err(Error::DuplicateEdge { i, j });
                }
                law.check().map_err(|why| Error::BadWeightLaw {
                    segment: k,
                    i,
                    j,
                    why,
                })?;
                let hi = law.bounds().1;
                // The degree is the row sum, `d_i = sum_j a_ij`, as for a graph.
                deg[i] += hi;
                touched.push(i);
                if directed {
                    max_column[j] = f64::max(max_column[j], hi);
                } else {
                    deg[j] += hi;
                    touched.push(j);
                }
            }
            for &i in &touched {
                max_degree[i] = f64::max(max_degree[i], deg[i]);
                if !(crate::graph::DEGREE_HEADROOM * max_degree[i]).is_finite() {
                    return Err(Error::DegreeOverflow {
                        i,
                        degree: max_degree[i],
                    });
                }
            }
            for &i in &touched {
                deg[i] = 0.0;
            }
        }
        let balanced = if directed {
            for seg in &mut segments {
                poll.check("building a schedule")?;
                seg.edges.sort_unstable_by_key(|&(i, j, _)| (i, j));
            }
            balance::all_balanced(&segments, &mut poll)?
        } else {
            true
        };
        Ok(Schedule {
            n,
            segments,
            periodic,
            starts,
            max_column: max_column
                .iter()
                .zip(&max_degree)
                .map(|(&c, &d)| f64::max(c, d))
                .collect(),
            max_degree,
            directed,
            balanced,
        })
    }

    /// The paper's Section 6.2 example: period 10, `[0,3)` edge (0,1) with
    /// weight `3 + sin t`, `[3,6)` edge (0,2) with `2 - cos t`, `[6,10)` edge
    /// (1,3) with `1.5 - sin t`.
    pub fn paper_section_6_2() -> Self {
        let sine = |offset, amplitude, phase| WeightLaw::Sine {
            offset,
            amplitude,
            omega: 1.0,
            phase,
        };
        let segs = vec![
            Segment {
                duration: 3.0,
                edges: vec![(0, 1, sine(3.0, 1.0, 0.0))],
            },
            Segment {
                duration: 3.0,
                edges: vec![(0, 2, sine(2.0, -1.0, FRAC_PI_2))],
            },
            Segment {
                duration: 4.0,
                edges: vec![(1, 3, sine(1.5, -1.0, 0.0))],
            },
        ];
        Schedule::new(4, segs, true).expect("the paper's schedule is valid")
    }

    /// Number of agents.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The segments of one pass.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Whether the sequence repeats.
    pub fn periodic(&self) -> bool {
        self.periodic
    }

    /// Whether edges are one-way.
    pub fn directed(&self) -> bool {
        self.directed
    }

    /// Whether every segment is weight-balanced at all times: each agent's
    /// in-weight `sum_j a_ij(t)` equals its out-weight `sum_j a_ji(t)` for
    /// every `t`, so that `1^T L(t) = 0` and the plain average is invariant.
    /// Always true for an undirected schedule. For a directed one it is
    /// decided exactly and conservatively (a `false` may be a balance this
    /// test cannot see): per agent and segment, the constant parts (a
    /// `Const` weight, a `Sine`'s offset, a `Sine` with `omega = 0` as its
    /// value) must cancel in exact arithmetic, and so must the amplitudes of
    /// the `Sine` laws within each group of bitwise equal `(omega, phase)`.
    /// Sinusoids that cancel only across groups (a phase of `2 pi` against
    /// one of 0, or `-omega` against `omega`) count as unbalanced.
    pub fn is_balanced(&self) -> bool {
        self.balanced
    }

    /// Length of one pass through the segments.
    pub fn length(&self) -> f64 {
        self.starts[self.segments.len()]
    }

    /// Upper bound on each agent's weighted degree over all time (for
    /// stiffness estimates).
    pub fn max_degree(&self) -> &[f64] {
        &self.max_degree
    }

    /// Upper bound on each agent's column of the Laplacian over all time:
    /// [`Schedule::max_degree`], or on a directed schedule the largest
    /// weight on the agent where that is larger (for the error of a step
    /// across a kink in the agent's output).
    pub fn max_column(&self) -> &[f64] {
        &self.max_column
    }

    /// The edges `(i, j, weight)` active at time `t`, with their weights
    /// there.
    ///
    /// # Errors
    /// [`crate::ode::Error::BadParameter`] naming `t` where it is not finite, or (on a
    /// periodic schedule) so large that the segments are shorter than the
    /// time resolution there, where which one is active is not known.
    ///
    /// ```
    /// use satcons_core::schedule::Schedule;
    /// let s = Schedule::paper_section_6_2();
    /// assert_eq!(s.active_edges(0.5).unwrap().len(), 1);
    /// assert!(s.active_edges(f64::NAN).is_err());
    /// assert!(s.active_edges(1e300).is_err());
    /// ```
    pub fn active_edges(&self, t: f64) -> Result<Vec<(usize, usize, f64)>> {
        let shortest = self
            .segments
            .iter()
            .map(|s| s.duration)
            .fold(f64::INFINITY, f64::min);
        let resolution = 10.0 * t.abs() * f64::EPSILON;
        let why = if !t.is_finite() {
            Some("a time must be finite".to_string())
        } else if self.periodic && shortest <= resolution {
            Some(format!(
                "the segments (the shortest lasts {shortest:e}) are shorter than the time resolution there ({resolution:e})"
            ))
        } else {
            None
        };
        if let Some(why) = why {
            return Err(Error::Ode(crate::ode::Error::BadParameter {
                name: "t",
                value: crate::error::short_float(t),
                why,
            }));
        }
        let edges = &self.segment_at(t).edges;
        Ok(edges.iter().map(|&(i, j, l)| (i, j, l.at(t))).collect())
    }

    /// The segment active at time `t` (right-continuous: at a boundary the
    /// new segment is active). Times before 0 use the first segment.
    pub fn segment_at(&self, t: f64) -> &Segment {
        &self.segments[self.segment_index(t)]
    }

    pub(crate) fn segment_index(&self, t: f64) -> usize {
        let p = self.length();
        let last = self.segments.len() - 1;
        let tau = if self.periodic {
            t - p * (t / p).floor()
        } else if t >= p {
            return last;
        } else {
            t
        };
        // starts is sorted; find the last start <= tau.
        self.starts[1..=last].partition_point(|&s| s <= tau)
    }

    /// The first segment boundary strictly after `after`, if any: a finite
    /// schedule switches at the ends of all its segments but the last; a
    /// periodic one at `k * period + start_j` for every integer `k`.
    ///
    /// Computed by arithmetic: `k = floor(after / period)`, then a binary
    /// search of the segment starts, over at most four periods (`k - 1` to
    /// `k + 2`: rounding of `k * period` is less than a period); the answers
    /// form one fixed grid of floats, so consecutive calls never produce two
    /// spellings of one switch. Never
    /// returns a time `<= after`. Where the next boundary is not
    /// representable above `after` (the segments are shorter than the spacing
    /// of floats there), it is the next float, `after.next_up()`: the first
    /// time at which the switch has happened. `None` for a non-finite `after`.
    pub fn next_breakpoint(&self, after: f64) -> Option<f64> {
        if !after.is_finite() {
            return None;
        }
        let m = self.segments.len();
        if !self.periodic {
            // Boundaries starts[1..m] (the end of the last segment is no switch).
            let inner = &self.starts[1..m];
            let j = inner.partition_point(|&s| s <= after);
            return inner.get(j).copied();
        }
        let p = self.length();
        let k = (after / p).floor();
        // Each switch has one spelling, `k * p + starts[j]` with `j < m`, so
        // that the value landed on and the next one asked for come from the
        // same grid (`(k - 1) * p + p` may round apart from `k * p`).
        let starts = &self.starts[..m];
        for dk in [-1.0, 0.0, 1.0, 2.0] {
            let base = (k + dk) * p;
            // Rounding keeps `base + s` non-decreasing in `s`.
            let j = starts.partition_point(|&s| base + s <= after);
            if let Some(&s) = starts.get(j) {
                return Some(base + s);
            }
        }
        Some(after.next_up())
    }

    /// The shortest gap between two consecutive boundaries in `[t0, t1]`,
    /// when the span holds at least one (for the integrator's check that it
    /// can step between them). O(segments) for a finite schedule, O(log
    /// segments) plus one pass over the durations for a periodic one.
    pub fn shortest_gap(&self, t0: f64, t1: f64) -> Option<f64> {
        let first = self.next_breakpoint(t0)?;
        if !(first < t1) {
            return None;
        }
        let m = self.segments.len();
        if self.periodic {
            return self.segments.iter().map(|s| s.duration).reduce(f64::min);
        }
        // Finite: the segments between the boundaries that lie in the span
        // (the last one lasts forever).
        (0..m - 1)
            .filter(|&k| self.starts[k + 1] >= t0 && self.starts[k] <= t1)
            .map(|k| self.segments[k].duration)
            .reduce(f64::min)
    }

    /// Segment boundaries strictly inside `(t0, t1)`, ascending.
    ///
    /// # Errors
    /// [`crate::ode::Error::MemoryBudget`] naming `t_span` when the list would not fit
    /// the memory budget (estimated up front: a periodic schedule has about
    /// `segments * (t1 - t0) / period` of them), [`crate::ode::Error::Interrupted`].
    pub fn breakpoints(&self, t0: f64, t1: f64) -> Result<Vec<f64>> {
        let mut out = Vec::new();
        if !(t1 > t0) || !t0.is_finite() {
            return Ok(out);
        }
        let m = self.segments.len();
        let estimate = if self.periodic {
            ((t1 - t0) / self.length() + 2.0) * m as f64
        } else {
            m as f64
        };
        let count = if estimate < usize::MAX as f64 {
            estimate as usize
        } else {
            usize::MAX
        };
        limits::check("t_span", limits::bytes::<f64>(count))?;
        let mut poll = Poll::new();
        let mut t = t0;
        // Strictly increasing, so at most as many iterations as floats in
        // the span, and fewer than the budgeted count but for rounding.
        while let Some(b) = self.next_breakpoint(t).filter(|&b| b < t1) {
            poll.check("listing breakpoints")?;
            if out.len() == out.capacity() {
                let more = out.len().max(16).min(count.max(16));
                limits::try_reserve("t_span", &mut out, more)?;
            }
            out.push(b);
            t = b;
        }
        Ok(out)
    }

    /// `(min, max)` over all active edges of their weight bounds: Assumption
    /// 4.2 holds when `min > 0`.
    pub fn weight_bounds(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi: f64 = 0.0;
        for seg in &self.segments {
            for &(_, _, law) in &seg.edges {
                let (a, b) = law.bounds();
                lo = lo.min(a);
                hi = hi.max(b);
            }
        }
        (lo, hi)
    }

    /// The integral graph (Def. 2.2): unit edges whose weight integral over
    /// `[0, inf)` diverges (directed edges for a directed schedule). Periodic: positive integral over one period;
    /// finite: edges of the last segment with positive mean.
    pub fn integral_graph(&self) -> Graph {
        let key = |i: usize, j: usize| {
            if self.directed {
                (i, j)
            } else {
                (i.min(j), i.max(j))
            }
        };
        let mut pairs = std::collections::BTreeSet::new();
        for (k, seg) in self.segments.iter().enumerate() {
            if !self.periodic && k + 1 != self.segments.len() {
                continue;
            }
            for &(i, j, law) in &seg.edges {
                let positive = if self.periodic {
                    law.integral(self.starts[k], self.starts[k + 1]) > 0.0
                } else {
                    law.bounds().1 > 0.0 && law.integral(0.0, 1e3 * self.length().max(1.0)) > 0.0
                };
                if positive {
                    pairs.insert(key(i, j));
                }
            }
        }
        let edges: Vec<_> = pairs.into_iter().map(|(i, j)| (i, j, 1.0)).collect();
        Graph::from_edges(self.n, &edges, self.directed).expect("checked edges")
    }

    /// Integral connectivity (Def. 2.3): the integral graph is connected.
    /// For a directed schedule, the integral graph has a directed spanning
    /// tree (some agent that every agent hears, directly or through
    /// others: [`Schedule::integral_root`]), the condition consensus under
    /// switching digraphs needs; weak connectivity (ignoring directions)
    /// is not enough.
    pub fn is_integrally_connected(&self) -> bool {
        if self.directed {
            self.integral_root().is_some()
        } else {
            self.integral_graph().is_connected()
        }
    }

    /// An agent that every agent hears over the integral graph (along its
    /// edges `(i, j)`, `i` listening to `j`): the root of a directed
    /// spanning tree, if there is one. Any agent of a connected undirected
    /// schedule is one.
    pub fn integral_root(&self) -> Option<usize> {
        rooted::root(&self.integral_graph())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_schedule_weights_and_segments() {
        let s = Schedule::paper_section_6_2();
        assert_eq!(s.length(), 10.0);
        let t = 1.3;
        assert_eq!(s.segment_at(t).edges[0].0, 0);
        assert!((s.segment_at(t).edges[0].2.at(t) - (3.0 + t.sin())).abs() < 1e-15);
        let t = 14.0; // second pass, segment 2
        let (i, j, law) = s.segment_at(t).edges[0];
        assert_eq!((i, j), (0, 2));
        assert!((law.at(t) - (2.0 - t.cos())).abs() < 1e-14);
        let t = 27.0;
        let (i, j, law) = s.segment_at(t).edges[0];
        assert_eq!((i, j), (1, 3));
        assert!((law.at(t) - (1.5 - t.sin())).abs() < 1e-15);
        // Boundaries are right-continuous.
        assert_eq!(s.segment_at(3.0).edges[0].1, 2);
        assert_eq!(s.segment_at(10.0).edges[0].1, 1);
        assert_eq!(s.weight_bounds(), (0.5, 4.0));
        assert!(s.is_integrally_connected());
        // Disconnected at every instant.
        for k in 0..3 {
            assert_eq!(s.segments()[k].edges.len(), 1);
        }
    }

    #[test]
    fn integral_matches_quadrature() {
        let law = WeightLaw::Sine {
            offset: 2.0,
            amplitude: -1.0,
            omega: 1.7,
            phase: 0.4,
        };
        let (a, b) = (0.3, 4.1);
        let m = 20000;
        let h = (b - a) / m as f64;
        let q: f64 = (0..m).map(|k| law.at(a + (k as f64 + 0.5) * h) * h).sum();
        assert!((q - law.integral(a, b)).abs() < 1e-7);
    }

    #[test]
    fn rejects_negative_laws() {
        let seg = Segment {
            duration: 1.0,
            edges: vec![(
                0,
                1,
                WeightLaw::Sine {
                    offset: 1.0,
                    amplitude: 2.0,
                    omega: 1.0,
                    phase: 0.0,
                },
            )],
        };
        assert!(matches!(
            Schedule::new(2, vec![seg], true),
            Err(Error::BadWeightLaw { segment: 0, .. })
        ));
    }

    #[test]
    fn finite_schedule_keeps_last_segment() {
        let seg = |i, j| Segment {
            duration: 2.0,
            edges: vec![(i, j, WeightLaw::Const { a: 1.0 })],
        };
        let s = Schedule::new(3, vec![seg(0, 1), seg(1, 2)], false).unwrap();
        assert_eq!(s.breakpoints(0.0, 10.0).unwrap(), vec![2.0]);
        assert_eq!(s.segment_at(100.0).edges[0].0, 1);
        assert!(!s.is_integrally_connected());
    }

    fn blinking(d: f64) -> Schedule {
        let on = Segment {
            duration: d,
            edges: vec![(0, 1, WeightLaw::Const { a: 1.0 })],
        };
        let off = Segment {
            duration: d,
            edges: vec![],
        };
        Schedule::new(2, vec![on, off], true).unwrap()
    }

    #[test]
    fn next_breakpoint_is_arithmetic_and_always_advances() {
        let s = Schedule::paper_section_6_2();
        assert_eq!(s.next_breakpoint(0.0), Some(3.0));
        assert_eq!(s.next_breakpoint(9.5), Some(10.0));
        assert_eq!(s.next_breakpoint(10.0), Some(13.0));
        assert_eq!(s.next_breakpoint(1e6 + 7.0), Some(1e6 + 10.0));
        // Periodic before 0 as after (as segment_at is).
        assert_eq!(s.next_breakpoint(-5.0), Some(-4.0));
        assert_eq!(s.next_breakpoint(f64::NAN), None);
        // At 1e17 the period is below the spacing of floats (16): the next
        // switch is the next float, never `after` itself.
        for t in [1e17, 1e300, -1e300, 2f64.powi(53) * 10.0] {
            let b = s.next_breakpoint(t).unwrap();
            assert!(b > t, "{b} after {t}");
        }
        // A nanosecond period over a long span: consecutive answers advance
        // by one segment each, whatever the rounding of k * period.
        let s = blinking(5e-10);
        let mut t = 1e3;
        for _ in 0..10_000 {
            let b = s.next_breakpoint(t).unwrap();
            assert!(b > t && b - t < 1e-9, "{b} after {t}");
            t = b;
        }
        // A finite schedule stops switching after its last boundary.
        let seg = |d| Segment {
            duration: d,
            edges: vec![(0, 1, WeightLaw::Const { a: 1.0 })],
        };
        let f = Schedule::new(2, vec![seg(2.0), seg(3.0), seg(1.0)], false).unwrap();
        assert_eq!(f.next_breakpoint(-1e300), Some(2.0));
        assert_eq!(f.next_breakpoint(2.0), Some(5.0));
        assert_eq!(f.next_breakpoint(5.0), None);
    }

    #[test]
    fn breakpoint_lists_are_held_to_the_budget() {
        let s = blinking(5e-10);
        // 2e12 of them: refused up front, naming the span.
        let e = s.breakpoints(0.0, 1e3).unwrap_err();
        assert!(
            matches!(&e, Error::Ode(crate::ode::Error::MemoryBudget { what, .. }) if what == "t_span"),
            "{e}"
        );
        assert_eq!(s.breakpoints(0.0, 1e-8).unwrap().len(), 19);
        assert_eq!(s.shortest_gap(0.0, 1.0), Some(5e-10));
        assert_eq!(Schedule::paper_section_6_2().shortest_gap(0.0, 2.0), None);
    }

    #[test]
    fn sizes_are_checked_before_allocating() {
        let seg = Segment {
            duration: 1.0,
            edges: vec![],
        };
        let e = Schedule::new(usize::MAX / 2, vec![seg], true).unwrap_err();
        assert!(
            matches!(&e, Error::Ode(crate::ode::Error::MemoryBudget { what, .. }) if what == "n"),
            "{e}"
        );
        let long = Segment {
            duration: 1e308,
            edges: vec![],
        };
        let e = Schedule::new(1, vec![long.clone(), long], true).unwrap_err();
        assert!(e.to_string().contains("finite"), "{e}");
    }

    #[test]
    fn degree_bounds_reset_between_segments() {
        let c = |a| WeightLaw::Const { a };
        let segs = vec![
            Segment {
                duration: 1.0,
                edges: vec![(0, 1, c(2.0)), (1, 2, c(1.0))],
            },
            Segment {
                duration: 1.0,
                edges: vec![(0, 2, c(5.0))],
            },
        ];
        let s = Schedule::new(4, segs, true).unwrap();
        assert_eq!(s.max_degree(), &[5.0, 3.0, 5.0, 0.0]);
    }
}
