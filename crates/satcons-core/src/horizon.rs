//! How long a run needs: a horizon that follows from the network.
//!
//! Once every agent is in its linear region, the disagreement decays like
//! `exp(-rate t)`, with `rate` the network's slowest mode ([`linear_rate`]),
//! so reaching a spread `tol` from `spread0` takes about
//! `ln(spread0 / tol) / rate`. Before that, saturated agents move at a
//! bounded speed; at the same rate, the excess `max_i (|x_i| - s_i)` of the
//! initial state over the linear region takes about `excess / (s * rate)`
//! more, in units of the smallest half-width `s` of the linear regions.
//! [`horizon_cap`] adds the two and multiplies by [`CAP_FACTOR`]: it is a
//! safety net for runs that stop once they settle, not a prediction.
//!
//! The rate:
//! - fixed undirected graphs: `lambda_2` of the Laplacian (dense up to
//!   [`crate::graph::DENSE_LIMIT`] agents; above, the lower bound
//!   `4 w_min / (n D)` of Mohar, with `D <= 2 ecc(0)` from one breadth-first
//!   search);
//! - fixed directed graphs with left null vector `p`: the decay rate of the
//!   `p`-weighted disagreement, `lambda_2(P L + L^T P) / (2 max p)` (an
//!   undirected Laplacian with weights `p_i a_ij + p_j a_ji`);
//! - schedules: `lambda_2` of the period-averaged graph (weights
//!   `int a_ij dt / period`), and one period more; for a directed schedule
//!   the directed rate above of the period-averaged digraph (a heuristic:
//!   no theorem ties the switching flow to its average);
//! - double integrators: the slowest root of `mu^2 + lambda mu + lambda = 0`
//!   over the Laplacian's spectrum, `lambda_2 / 2` for `lambda_2 < 4`.

use crate::error::{Error, Result};
use crate::graph::{Graph, DENSE_LIMIT};
use crate::model::{Model, Topology};
use crate::schedule::Schedule;

/// The cap is this many times the estimate.
pub const CAP_FACTOR: f64 = 10.0;

/// The decay rate of the disagreement once every agent is linear.
///
/// # Errors
/// A graph that is not connected (undirected, or integrally for a schedule)
/// or not strongly connected (directed) has no such rate:
/// [`crate::ode::Error::NotApplicable`].
pub fn linear_rate(model: &Model) -> Result<f64> {
    match model {
        Model::Single(m) => match m.topology() {
            Topology::Fixed(g) if g.directed() => directed_rate(g),
            Topology::Fixed(g) => undirected_rate(g),
            Topology::Switching(s) if s.directed() => directed_rate(&averaged_graph(s)?),
            Topology::Switching(s) => undirected_rate(&averaged_graph(s)?),
        },
        Model::Double(m) => {
            let l2 = match m.schedule() {
                Some(s) if s.directed() => {
                    return Err(Error::Ode(crate::ode::Error::NotApplicable(
                        "double integrators on a directed schedule have no decay rate here: give a t_span"
                            .into(),
                    )))
                }
                Some(s) => undirected_rate(&averaged_graph(s)?)?,
                None => undirected_rate(m.graph())?,
            };
            Ok(if l2 < 4.0 { l2 / 2.0 } else { 1.0 })
        }
        Model::Vector(m) if m.graph().directed() => directed_rate(m.graph()),
        Model::Vector(m) => undirected_rate(m.graph()),
    }
}

/// The largest time a run from `x0` is given to settle to a spread `tol`.
///
/// # Errors
/// As [`linear_rate`].
pub fn horizon_cap(model: &Model, x0: &[f64], tol: f64) -> Result<f64> {
    if let Model::Vector(m) = model {
        return vector_cap(m, x0, tol);
    }
    let rate = linear_rate(model)?;
    let n = model.n();
    let sat = model.saturation();
    let positions = match model {
        Model::Single(_) | Model::Vector(_) => x0,
        Model::Double(_) => &x0[n.min(x0.len())..],
    };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut half_width, mut excess) = (f64::INFINITY, 0.0f64);
    for (i, &x) in positions.iter().enumerate() {
        lo = lo.min(x);
        hi = hi.max(x);
        let (a, b) = sat.bounds(i)?;
        half_width = half_width.min(0.5 * (b - a));
        excess = excess.max(a - x).max(x - b);
    }
    let spread0 = (hi - lo).max(tol);
    let saturated = if half_width.is_finite() && half_width > 0.0 {
        excess / half_width
    } else {
        0.0
    };
    let extra_period = match model {
        Model::Single(m) => match m.topology() {
            Topology::Switching(s) => s.length(),
            Topology::Fixed(_) => 0.0,
        },
        Model::Double(m) => m.schedule().map_or(0.0, Schedule::length),
        Model::Vector(_) => 0.0,
    };
    let estimate = ((spread0 / tol).ln() + 1.0 + saturated) / rate + extra_period;
    let cap = CAP_FACTOR * estimate;
    if n == 1 && cap == 0.0 {
        // A lone agent on a fixed graph: no rate, no schedule period.
        return Err(Error::Ode(crate::ode::Error::NotApplicable(
            "a single agent has no neighbour to agree with, so no horizon follows from the graph"
                .into(),
        )));
    }
    if !(cap.is_finite() && cap > 0.0) {
        return Err(Error::Ode(crate::ode::Error::NotApplicable(format!(
            "from an initial spread of {spread0:.3e} at the rate {rate:.3e}, the horizon \
             estimate is {cap:.3e}"
        ))));
    }
    Ok(cap)
}

/// Vector agents: the largest cap of one component, each taken as the
/// scalar model on the same graph with the bounds of one output component
/// (for the radial map, `±s_i`). For the radial map this is only an
/// estimate: its rate is not known in closed form.
fn vector_cap(m: &crate::model::vector::VectorIntegrator, x0: &[f64], tol: f64) -> Result<f64> {
    let scalar = Model::Single(crate::model::SingleIntegrator::fixed(
        m.graph().clone(),
        m.saturation(),
    )?);
    let mut cap = 0.0f64;
    for k in 0..m.components() {
        cap = cap.max(horizon_cap(&scalar, &m.component(x0, k)?, tol)?);
    }
    Ok(cap)
}

/// `lambda_2` of a connected undirected graph: exact up to
/// [`crate::graph::DENSE_LIMIT`] agents, above it the lower bound of Mohar
/// (see the module docs); infinite for a lone agent.
///
/// # Errors
/// A graph that is not connected: [`crate::ode::Error::NotApplicable`].
pub fn connectivity(g: &Graph) -> Result<f64> {
    undirected_rate(g)
}

fn undirected_rate(g: &Graph) -> Result<f64> {
    if !g.is_connected() {
        return Err(Error::Ode(crate::ode::Error::NotApplicable(
            "the graph is not connected: its parts never agree".into(),
        )));
    }
    if g.n() == 1 {
        return Ok(f64::INFINITY);
    }
    if g.n() <= DENSE_LIMIT {
        return g.algebraic_connectivity();
    }
    Ok(mohar_bound(g))
}

/// `lambda_2 >= 4 w_min / (n D)` (Mohar 1991, scaled by the smallest
/// weight), with the diameter bounded by twice one eccentricity.
fn mohar_bound(g: &Graph) -> f64 {
    let n = g.n();
    let a = g.adjacency();
    let w_min = a.values().iter().copied().fold(f64::INFINITY, f64::min);
    let mut depth = vec![usize::MAX; n];
    let mut queue = std::collections::VecDeque::from([0usize]);
    depth[0] = 0;
    let mut ecc = 0;
    while let Some(i) = queue.pop_front() {
        for &j in a.row(i).col_indices() {
            if depth[j] == usize::MAX {
                depth[j] = depth[i] + 1;
                ecc = ecc.max(depth[j]);
                queue.push_back(j);
            }
        }
    }
    4.0 * w_min / (n as f64 * (2 * ecc.max(1)) as f64)
}

fn directed_rate(g: &Graph) -> Result<f64> {
    if !g.is_strongly_connected() {
        return Err(Error::Ode(crate::ode::Error::NotApplicable(
            "the digraph is not strongly connected: no weighted average is invariant".into(),
        )));
    }
    let p = g.left_null_vector()?;
    let p_max = p.iter().copied().fold(0.0, f64::max);
    // P L + L^T P: the Laplacian of the undirected graph with weights
    // p_i a_ij + p_j a_ji.
    let mut mirror = std::collections::BTreeMap::new();
    for (i, j, w) in g.edges() {
        *mirror.entry((i.min(j), i.max(j))).or_insert(0.0) += p[i] * w;
    }
    let edges: Vec<_> = mirror.into_iter().map(|((i, j), w)| (i, j, w)).collect();
    let m = Graph::from_edges(g.n(), &edges, false)?;
    Ok(undirected_rate(&m)? / (2.0 * p_max))
}

/// The period-averaged graph of a schedule (the last segment for a finite
/// one, which it keeps forever).
fn averaged_graph(s: &Schedule) -> Result<Graph> {
    let segments = s.segments();
    let mut weights = std::collections::BTreeMap::new();
    let mut start = 0.0;
    let (first, span) = if s.periodic() {
        (0, s.length())
    } else {
        let last = segments.len() - 1;
        (last, segments[last].duration)
    };
    for (k, seg) in segments.iter().enumerate() {
        let end = start + seg.duration;
        if k >= first {
            for &(i, j, law) in &seg.edges {
                let mean = law.integral(start, end) / span;
                let key = if s.directed() {
                    (i, j)
                } else {
                    (i.min(j), i.max(j))
                };
                *weights.entry(key).or_insert(0.0) += mean;
            }
        }
        start = end;
    }
    let edges: Vec<_> = weights
        .into_iter()
        .filter(|&(_, w)| w > 0.0)
        .map(|((i, j), w)| (i, j, w))
        .collect();
    if edges.is_empty() {
        return Err(Error::Ode(crate::ode::Error::NotApplicable(
            "the schedule has no edge with positive mean weight".into(),
        )));
    }
    Graph::from_edges(s.n(), &edges, s.directed())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{DoubleIntegrator, SingleIntegrator};
    use crate::saturation::Saturation;

    fn single(g: Graph) -> Model {
        SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap())
            .unwrap()
            .into()
    }

    #[test]
    fn ring_rate_is_its_algebraic_connectivity() {
        // lambda_2 of an n-ring: 2 (1 - cos(2 pi / n)).
        let n = 12;
        let r = linear_rate(&single(Graph::ring(n, 1).unwrap())).unwrap();
        let exact = 2.0 * (1.0 - (2.0 * std::f64::consts::PI / n as f64).cos());
        assert!((r - exact).abs() < 1e-10, "{r} vs {exact}");
    }

    #[test]
    fn mohar_bound_is_below_the_exact_value() {
        for g in [
            Graph::ring(40, 1).unwrap(),
            Graph::path(30).unwrap(),
            Graph::complete(9).unwrap(),
        ] {
            let exact = g.algebraic_connectivity().unwrap();
            assert!(
                mohar_bound(&g) <= exact * (1.0 + 1e-12),
                "{} > {exact}",
                mohar_bound(&g)
            );
        }
    }

    #[test]
    fn directed_rate_of_a_balanced_digraph_is_the_undirected_one() {
        // A directed ring is weight-balanced, p uniform: the mirror graph is
        // the undirected ring with weights 1/n each way, so the rate is
        // lambda_2(ring) / 2 (each undirected edge carries half the weight).
        let n = 8;
        let edges: Vec<_> = (0..n).map(|i| (i, (i + 1) % n, 1.0)).collect();
        let g = Graph::from_edges(n, &edges, true).unwrap();
        let r = linear_rate(&single(g)).unwrap();
        let ring = Graph::ring(n, 1).unwrap().algebraic_connectivity().unwrap();
        assert!((r - ring / 2.0).abs() < 1e-10, "{r} vs {}", ring / 2.0);
    }

    #[test]
    fn the_cap_covers_a_run_to_consensus() {
        use crate::ode::{solve, Options};
        let m = single(Graph::path(10).unwrap());
        let x0: Vec<f64> = (0..10).map(|i| 3.0 * (i as f64 - 4.5)).collect(); // mean 0
        let tol = 1e-4;
        let cap = horizon_cap(&m, &x0, tol).unwrap();
        let sol = solve(&m, (0.0, cap), &x0, &Options::default()).unwrap();
        let spread = |x: &[f64]| {
            x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - x.iter().copied().fold(f64::INFINITY, f64::min)
        };
        let reached = (0..sol.t.len()).find(|&k| spread(sol.state(k)) <= tol);
        let t_reach = sol.t[reached.expect("consensus within the cap")];
        assert!(t_reach < cap / 2.0, "reached at {t_reach}, cap {cap}");
    }

    #[test]
    fn no_cap_for_a_lone_agent_or_an_overflowing_spread() {
        let lone = single(Graph::from_edges(1, &[], false).unwrap());
        let e = horizon_cap(&lone, &[0.5], 1e-4).unwrap_err();
        assert!(e.to_string().contains("single agent"), "{e}");
        let m = single(Graph::path(3).unwrap());
        let e = horizon_cap(&m, &[1e308, -1e308, 0.0], 1e-4).unwrap_err();
        assert!(e.to_string().contains("spread of inf"), "{e}");
        assert!(horizon_cap(&m, &[1e300, -1e300, 0.0], 1e-4)
            .unwrap()
            .is_finite());
        // A lone double integrator has a rate of its own: a horizon.
        let d = DoubleIntegrator::new(
            Graph::from_edges(1, &[], false).unwrap(),
            Saturation::symmetric(1.0).unwrap(),
        )
        .unwrap();
        assert!(horizon_cap(&d.into(), &[0.5, 0.1], 1e-4).unwrap() > 0.0);
    }

    #[test]
    fn disconnected_graphs_have_no_rate() {
        let g = Graph::from_edges(4, &[(0, 1, 1.0), (2, 3, 1.0)], false).unwrap();
        assert!(linear_rate(&single(g)).is_err());
        let d = DoubleIntegrator::new(Graph::path(4).unwrap(), Saturation::symmetric(1.0).unwrap())
            .unwrap();
        assert!(linear_rate(&d.into()).unwrap() > 0.0);
    }
}
