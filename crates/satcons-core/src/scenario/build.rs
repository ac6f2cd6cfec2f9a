//! What a scenario's sections build once they parse: the graph (from an
//! edge list, a generator or a file) and the initial state.

use std::path::Path;

use super::files::{confine, read_csv_edges};
use super::{EdgeSpec, GraphSpec, InitialSpec, LoadOptions, MAX_AGENTS};
use crate::error::{Error, Result};
use crate::generator::Generator;
use crate::graph::Graph;
use crate::model::Model;
use crate::ode::OdeSystem;
use crate::rng::Draw;

/// A problem with the graph section: the key it is about and what.
pub(super) struct GraphProblem {
    pub(super) key: String,
    pub(super) error: Error,
}

impl GraphProblem {
    fn new(key: &str, error: Error) -> Self {
        GraphProblem {
            key: format!("graph.{key}"),
            error,
        }
    }
    fn msg(key: &str, msg: impl Into<String>) -> Self {
        Self::new(
            key,
            Error::Ode(crate::ode::Error::NotApplicable(msg.into())),
        )
    }
}

/// Bytes an edge list of `n` agents and `entries` directed edges takes
/// while it is built: the edge list (24 bytes an edge) and the CSR arrays
/// (16 an entry, 16 an agent).
fn graph_bytes(n: usize, entries: usize) -> usize {
    entries
        .saturating_mul(40)
        .saturating_add(n.saturating_mul(16))
}

/// The graph of `kind = "generator"`: its agents within [`MAX_AGENTS`],
/// then the generator's own checks, each problem at the key it is about.
fn generated(g: &Generator) -> std::result::Result<Graph, GraphProblem> {
    let blame = |e: Error| GraphProblem::new(Generator::blame(&e), e);
    let agents = g.agents().map_err(blame)?;
    if let Generator::Grid { n } = g {
        if agents > MAX_AGENTS {
            return Err(GraphProblem::msg(
                "n",
                format!("an n x n grid with n = {n} has {agents} agents, above the limit of {MAX_AGENTS}"),
            ));
        }
    }
    check_agents(agents)?;
    g.build().map_err(blame)
}

/// The graph of a `[graph]` section; edge files are resolved against
/// `base` under the rules of `opts`.
pub(super) fn build_graph(
    spec: GraphSpec,
    base: Option<&Path>,
    opts: &LoadOptions,
) -> std::result::Result<Graph, GraphProblem> {
    match spec {
        GraphSpec::Edges { n, directed, edges } => edge_list(n, directed, edges),
        GraphSpec::Generator(g) => generated(&g),
        GraphSpec::File { path, n, directed } => {
            let full = confine(&path, base, opts).map_err(|e| GraphProblem::new("path", e))?;
            read_csv_edges(&full, &path, directed, n).map_err(|e| GraphProblem::new("path", e))
        }
    }
}

/// Refuses more than [`MAX_AGENTS`] agents.
fn check_agents(n: usize) -> std::result::Result<(), GraphProblem> {
    if n > MAX_AGENTS {
        return Err(GraphProblem::msg(
            "n",
            format!("n = {n} is above the limit of {MAX_AGENTS} agents"),
        ));
    }
    Ok(())
}

/// The graph of `kind = "edges"`, its size checked first.
fn edge_list(
    n: usize,
    directed: bool,
    edges: Vec<EdgeSpec>,
) -> std::result::Result<Graph, GraphProblem> {
    check_agents(n)?;
    let mut e = crate::limits::with_capacity("graph.edges", edges.len())
        .map_err(|e| GraphProblem::new("edges", e))?;
    e.extend(edges.into_iter().map(EdgeSpec::triple));
    crate::limits::check("graph.n", graph_bytes(n, e.len().saturating_mul(2)))
        .map_err(|e| GraphProblem::new("n", e))?;
    Graph::from_edges(n, &e, directed).map_err(|e| GraphProblem::new("edges", e))
}

/// The initial state of an `[initial]` section for `model`.
///
/// # Errors
/// [`crate::ode::Error::NotApplicable`] saying what is wrong with the section.
pub(super) fn initial_state(spec: InitialSpec, model: &Model) -> Result<Vec<f64>> {
    match spec {
        InitialSpec::Explicit { values } => explicit_state(values, model.dim()),
        InitialSpec::Uniform {
            lo,
            hi,
            seed,
            mean,
            weighted_mean,
            velocity_mean,
        } => {
            let shifts = Shifts {
                mean,
                weighted_mean,
                velocity_mean,
            };
            uniform_state(lo, hi, seed, &shifts, model)
        }
    }
}

/// A problem with `[initial]`.
fn bad(msg: impl Into<String>) -> Error {
    Error::Ode(crate::ode::Error::NotApplicable(msg.into()))
}

/// Given values: one per state, all finite.
fn explicit_state(values: Vec<f64>, dim: usize) -> Result<Vec<f64>> {
    if values.len() != dim {
        return Err(bad(format!(
            "has {} values, the model has {dim} states",
            values.len()
        )));
    }
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(bad(format!("values[{k}] is not finite")));
    }
    Ok(values)
}

/// The averages a uniform draw is shifted to.
struct Shifts {
    mean: Option<f64>,
    weighted_mean: Option<f64>,
    velocity_mean: Option<f64>,
}

/// Uniform draws on `[lo, hi)`, then shifted to the averages asked for.
fn uniform_state(lo: f64, hi: f64, seed: u64, s: &Shifts, model: &Model) -> Result<Vec<f64>> {
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(bad(format!(
            "needs finite lo < hi, got lo = {lo}, hi = {hi}"
        )));
    }
    if s.mean.is_some() && s.weighted_mean.is_some() {
        return Err(bad("give mean or weighted_mean, not both"));
    }
    let (dim, n) = (model.dim(), model.n());
    let mut d = Draw::new(seed);
    let mut x: Vec<f64> = crate::limits::with_capacity("initial", dim)?;
    x.extend((0..dim).map(|_| d.uniform_in(lo, hi)));
    if let Model::Vector(m) = model {
        if s.velocity_mean.is_some() {
            return Err(bad("velocity_mean applies to double integrators"));
        }
        super::vector::shift_components(&mut x, m, s.mean, s.weighted_mean)?;
        return Ok(x);
    }
    if let Some(m) = s.mean {
        shift(&mut x[..n], None, m);
    }
    if let Some(m) = s.weighted_mean {
        let Model::Single(single) = model else {
            return Err(bad("weighted_mean applies to single integrators"));
        };
        let p = single
            .invariant_weights()
            .ok_or_else(|| bad("weighted_mean needs a strongly connected graph"))?;
        shift(&mut x, Some(p), m);
    }
    if let Some(m) = s.velocity_mean {
        if !matches!(model, Model::Double(_)) {
            return Err(bad("velocity_mean applies to double integrators"));
        }
        shift(&mut x[n..], None, m);
    }
    Ok(x)
}

/// Shifts `v` so that its (weighted) average is `target`; no weights means
/// equal ones, without allocating them.
fn shift(v: &mut [f64], w: Option<&[f64]>, target: f64) {
    let c = match w {
        Some(w) => v.iter().zip(w).map(|(a, b)| a * b).sum::<f64>() / w.iter().sum::<f64>(),
        None => v.iter().sum::<f64>() / v.len().max(1) as f64,
    };
    for a in v.iter_mut() {
        *a += target - c;
    }
}
