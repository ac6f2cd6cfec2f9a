//! The change of a consensus model's Jacobian column where an agent's
//! output crosses a kink of its saturation ([`OdeSystem::add_kink_column`]):
//! on a fixed graph, undirected or directed, and on a schedule; for single
//! integrators in the agents' own rows and columns, for double integrators
//! in the velocities' (at an offset of `n`).
//!
//! Where agent `a` crosses and its slope changes by `delta`, column `a` of
//! `-L diag(sigma')` changes by `delta` times column `a` of `-L`: `-d_a`
//! on the diagonal, and each agent's weight on `a` off it. An undirected
//! graph's rows are its columns; a directed graph's columns are the rows
//! of its transposed adjacency, made once on first use within the memory
//! budget; a schedule's, each segment's edges indexed by agent, likewise.
//!
//! [`OdeSystem::add_kink_column`]: crate::ode::OdeSystem::add_kink_column

use std::sync::OnceLock;

use nalgebra_sparse::CsrMatrix;

use super::on_schedule;
use crate::graph::Graph;
use crate::saturation::Saturation;
use crate::schedule::Schedule;

/// What a model's agents are coupled by.
#[derive(Clone, Copy)]
pub(super) enum On<'a> {
    Graph(&'a Graph),
    Schedule(&'a Schedule),
}

/// A crossing: state component `c` crosses the kink at `value` upwards
/// (`rising`) or downwards, at time `t`.
#[derive(Clone, Copy)]
pub(super) struct Crossing {
    pub(super) t: f64,
    pub(super) c: usize,
    pub(super) value: f64,
    pub(super) rising: bool,
}

/// The indexes the columns are read from, made on first use. A cache: two
/// models that differ only in what it holds are equal.
#[derive(Debug, Clone, Default)]
pub(super) struct KinkColumns {
    /// The transposed adjacency of a fixed directed graph; `None` inside
    /// where it would not fit the memory budget.
    followers: OnceLock<Option<CsrMatrix<f64>>>,
    /// A schedule's columns, segment by segment ([`on_schedule::Columns`]).
    schedule: OnceLock<Option<Vec<on_schedule::Columns>>>,
}

impl PartialEq for KinkColumns {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl KinkColumns {
    /// Adds `scale (J_after - J_before) e_c` for the crossing `k` to `out`,
    /// the agents at `offset..` of the state (rows and columns alike);
    /// `false`, adding nothing, where `k.c` is not an agent's there or the
    /// index does not fit the memory budget.
    pub(super) fn add(
        &self,
        on: On<'_>,
        sat: &Saturation,
        offset: usize,
        k: Crossing,
        scale: f64,
        out: &mut [f64],
    ) -> bool {
        let n = match on {
            On::Graph(g) => g.n(),
            On::Schedule(s) => s.n(),
        };
        let Some(a) = k.c.checked_sub(offset).filter(|&a| a < n) else {
            return false;
        };
        if out.len() < offset.saturating_add(n) {
            return false;
        }
        let delta = slope_change(sat, a, k.value, k.rising);
        match on {
            On::Graph(g) => {
                let columns = if g.directed() {
                    match self.followers.get_or_init(|| transposed(g)) {
                        Some(t) => t,
                        None => return false,
                    }
                } else {
                    g.adjacency()
                };
                let column = columns.row(a);
                out[offset + a] -= scale * delta * g.degrees()[a];
                for (&j, &w) in column.col_indices().iter().zip(column.values()) {
                    out[offset + j] += scale * delta * w;
                }
                true
            }
            On::Schedule(s) => {
                let Some(columns) = self.schedule.get_or_init(|| on_schedule::columns(s)) else {
                    return false;
                };
                on_schedule::add_column(s, columns, k.t, (a, delta), scale, offset, out)
            }
        }
    }
}

/// The transposed adjacency of the directed graph `g`, or `None` where it
/// would not fit the memory budget.
fn transposed(g: &Graph) -> Option<CsrMatrix<f64>> {
    let nnz = g.adjacency().nnz();
    let bytes = [
        crate::limits::bytes::<usize>(nnz),
        crate::limits::bytes::<f64>(nnz),
        crate::limits::bytes::<usize>(g.n().saturating_add(1)),
    ]
    .into_iter()
    .fold(0, usize::saturating_add);
    crate::limits::check("the transposed adjacency", bytes)
        .ok()
        .map(|_| g.adjacency().transpose())
}

/// The change of agent `a`'s slope where its state crosses `value`
/// upwards (`rising`) or downwards.
fn slope_change(sat: &Saturation, a: usize, value: f64, rising: bool) -> f64 {
    let (before, after) = if rising {
        (value.next_down(), value.next_up())
    } else {
        (value.next_up(), value.next_down())
    };
    sat.slope(a, after) - sat.slope(a, before)
}
