//! The right-hand sides of directed schedules and of double integrators on
//! schedules.
//!
//! A directed segment's edges are sorted by `(i, j)` (see
//! [`Schedule::new_directed`]), so that its rows are runs of the edge list.
//! Each row is summed as the fixed graph's kernel sums it,
//! `sum_j a_ij z_j - d_i z_i` with `d_i` the running sum of the row's
//! weights in the same order: a segment of constant weights gives the bits
//! of the fixed directed graph with those edges.

use nalgebra_sparse::{CooMatrix, CscMatrix};

use crate::saturation::Saturation;
use crate::schedule::{Schedule, WeightLaw};

/// `out_i = sum_j a_ij(t) z(j) - d_i(t) z(i)` over the rows of a directed
/// segment's sorted `edges`; rows without edges get 0.
pub(super) fn rows(
    edges: &[(usize, usize, WeightLaw)],
    t: f64,
    z: impl Fn(usize) -> f64,
    out: &mut [f64],
) {
    out.fill(0.0);
    for_rows(edges, |i, row| {
        let (mut acc, mut degree) = (0.0, 0.0);
        for &(_, j, law) in row {
            let w = law.at(t);
            acc += w * z(j);
            degree += w;
        }
        if let Some(o) = out.get_mut(i) {
            *o = acc - degree * z(i);
        }
    });
}

/// `out_i = sum_j a_ij(t) (z_j - z_i)`, the difference form of [`rows`].
pub(super) fn row_differences(
    edges: &[(usize, usize, WeightLaw)],
    t: f64,
    z: &[f64],
    out: &mut [f64],
) {
    out.fill(0.0);
    for &(i, j, law) in edges {
        if let (Some(&zi), Some(&zj)) = (z.get(i), z.get(j)) {
            out[i] += law.at(t) * (zj - zi);
        }
    }
}

/// Calls `f(i, row)` for each run of equal listeners `i` in `edges`.
fn for_rows(
    edges: &[(usize, usize, WeightLaw)],
    mut f: impl FnMut(usize, &[(usize, usize, WeightLaw)]),
) {
    let mut rest = edges;
    while let Some(&(i, _, _)) = rest.first() {
        let len = rest.iter().take_while(|e| e.0 == i).count();
        let (row, tail) = rest.split_at(len);
        f(i, row);
        rest = tail;
    }
}

/// `out_i = sum_j a_ij(t) (z_j - z_i)` over undirected `edges`, each edge
/// once in both directions.
fn pairs(edges: &[(usize, usize, WeightLaw)], t: f64, z: impl Fn(usize) -> f64, out: &mut [f64]) {
    out.fill(0.0);
    for &(i, j, law) in edges {
        let d = law.at(t) * (z(j) - z(i));
        out[i] += d;
        out[j] -= d;
    }
}

/// The double integrator on `s`: `x' = v`, `v' = -L(t) (x + sigma(v))`.
/// A state of the wrong length gets NaN, not a panic.
pub(super) fn double_rhs(s: &Schedule, sat: &Saturation, t: f64, x: &[f64], dx: &mut [f64]) {
    let n = s.n();
    if x.len() != 2 * n || dx.len() != 2 * n {
        dx.fill(f64::NAN);
        return;
    }
    let (pos, vel) = x.split_at(n);
    let (dpos, dvel) = dx.split_at_mut(n);
    dpos.copy_from_slice(vel);
    // The fixed graph's kernel adds the position to the output; the sum
    // is the same either way round.
    let z = |j: usize| sat.value(j, vel[j]) + pos[j];
    let edges = &s.segment_at(t).edges;
    if s.directed() {
        rows(edges, t, z, dvel);
    } else {
        pairs(edges, t, z, dvel);
    }
}

/// `max(max_i |v_i|, max_i r_i)`, `r_i` the sum over every edge of every
/// segment into `i` (both ends, undirected) of its largest weight times
/// `|z_j - z_i|`, `z = x + sigma(v)`: no segment to come moves any
/// component faster at this state.
pub(super) fn double_motion(s: &Schedule, sat: &Saturation, x: &[f64]) -> f64 {
    let n = s.n();
    if x.len() != 2 * n {
        return f64::NAN;
    }
    let (pos, vel) = x.split_at(n);
    let z = |j: usize| pos[j] + sat.value(j, vel[j]);
    let mut rate = vec![0.0; n];
    for seg in s.segments() {
        for &(i, j, law) in &seg.edges {
            let push = law.bounds().1 * (z(j) - z(i)).abs();
            rate[i] += push;
            if !s.directed() {
                rate[j] += push;
            }
        }
    }
    let speed = vel.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    rate.into_iter().fold(speed, f64::max)
}

/// `[[0, I], [-L(t), -L(t) diag(sigma'(v))]]` with the weights of the
/// segment active at `t`; none where its assembly would not fit the memory
/// budget.
pub(super) fn double_jacobian(
    s: &Schedule,
    sat: &Saturation,
    t: f64,
    x: &[f64],
) -> Option<CscMatrix<f64>> {
    let n = s.n();
    let edges = &s.segment_at(t).edges;
    let entries = 4usize
        .saturating_mul(edges.len())
        .saturating_add(3usize.saturating_mul(n));
    if x.len() != 2 * n || !super::jacobian_fits(entries) {
        return None;
    }
    let vel = &x[n..];
    let mut coo = CooMatrix::new(2 * n, 2 * n);
    let mut degree = vec![0.0; n];
    for i in 0..n {
        coo.push(i, n + i, 1.0);
    }
    let mut listen = |i: usize, j: usize, w: f64| {
        coo.push(n + i, j, w);
        coo.push(n + i, n + j, w * sat.slope(j, vel[j]));
        degree[i] += w;
    };
    for &(i, j, law) in edges {
        let w = law.at(t);
        listen(i, j, w);
        if !s.directed() {
            listen(j, i, w);
        }
    }
    for (i, d) in degree.into_iter().enumerate() {
        coo.push(n + i, i, -d);
        coo.push(n + i, n + i, -d * sat.slope(i, vel[i]));
    }
    Some(CscMatrix::from(&coo))
}

/// Where each agent's column of one segment's Laplacian has its entries:
/// for agent `a`, `edges[offsets[a]..offsets[a + 1]]` are the indices of
/// the segment's edges with an entry off the diagonal of column `a` (an
/// undirected edge in both its agents' columns, a directed edge `(i, j)`
/// in agent `j`'s).
#[derive(Debug, Clone)]
pub(super) struct Columns {
    offsets: Vec<usize>,
    edges: Vec<usize>,
}

/// The bytes [`columns`] takes for `s`.
fn columns_bytes(s: &Schedule) -> usize {
    let per_agent = crate::limits::bytes::<usize>(s.n().saturating_add(1));
    s.segments()
        .iter()
        .map(|seg| {
            per_agent.saturating_add(crate::limits::bytes::<usize>(
                2usize.saturating_mul(seg.edges.len()),
            ))
        })
        .fold(0, usize::saturating_add)
}

/// [`Columns`] of every segment of `s`, or `None` where they would not fit
/// the memory budget.
pub(super) fn columns(s: &Schedule) -> Option<Vec<Columns>> {
    crate::limits::check("the schedule's Laplacian columns", columns_bytes(s)).ok()?;
    let n = s.n();
    let one = |edges: &[(usize, usize, WeightLaw)]| {
        let ends = |&(i, j, _): &(usize, usize, WeightLaw)| {
            let both = (!s.directed()).then_some(i);
            std::iter::once(j).chain(both)
        };
        let mut offsets = vec![0usize; n + 1];
        for e in edges {
            for a in ends(e) {
                offsets[a + 1] += 1;
            }
        }
        for a in 0..n {
            offsets[a + 1] += offsets[a];
        }
        let mut next = offsets.clone();
        let mut index = vec![0usize; offsets[n]];
        for (k, e) in edges.iter().enumerate() {
            for a in ends(e) {
                index[next[a]] = k;
                next[a] += 1;
            }
        }
        Columns {
            offsets,
            edges: index,
        }
    };
    Some(s.segments().iter().map(|seg| one(&seg.edges)).collect())
}

/// Adds `scale` times column `a` of `-L(t)` times `delta` (the change of
/// agent `a`'s slope) to `out`, rows at `offset..`: off the diagonal each
/// entry's weight, on it minus agent `a`'s degree (on a directed schedule
/// the weights of the edges it listens on, a run of the sorted edges).
pub(super) fn add_column(
    s: &Schedule,
    columns: &[Columns],
    t: f64,
    (a, delta): (usize, f64),
    scale: f64,
    offset: usize,
    out: &mut [f64],
) -> bool {
    let k = s.segment_index(t);
    let (Some(cols), Some(seg)) = (columns.get(k), s.segments().get(k)) else {
        return false;
    };
    if a >= s.n() || out.len() < offset + s.n() {
        return false;
    }
    let edges = &seg.edges;
    let mut degree = 0.0;
    for &e in &cols.edges[cols.offsets[a]..cols.offsets[a + 1]] {
        let (i, j, law) = edges[e];
        let w = law.at(t);
        let other = if i == a { j } else { i };
        out[offset + other] += scale * delta * w;
        degree += w;
    }
    if s.directed() {
        let start = edges.partition_point(|e| e.0 < a);
        degree = edges[start..]
            .iter()
            .take_while(|e| e.0 == a)
            .map(|e| e.2.at(t))
            .sum();
    }
    out[offset + a] -= scale * delta * degree;
    true
}
