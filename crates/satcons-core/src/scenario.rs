//! Scenario files: one TOML file describes a whole simulation (model,
//! topology, nonlinearity, initial state, span, solver settings, outputs).
//!
//! Parsing collects **every** problem in a file, each with its line and key,
//! instead of stopping at the first. Unknown keys are errors.
//!
//! ```
//! use satcons_core::scenario::Scenario;
//! let s = Scenario::parse(r#"
//!     name = "ring"
//!     model = "single"
//!     t_span = [0.0, 30.0]
//!     [graph]
//!     kind = "generator"
//!     generator = "ring"
//!     n = 8
//!     [saturation]
//!     kind = "symmetric"
//!     levels = 1.0
//!     [initial]
//!     kind = "uniform"
//!     lo = -5.0
//!     hi = 5.0
//!     seed = 1
//!     mean = 0.5
//! "#, None).unwrap();
//! assert_eq!(s.x0.len(), 8);
//! assert!((s.x0.iter().sum::<f64>() / 8.0 - 0.5).abs() < 1e-12);
//! let bad = Scenario::parse("model = \"triple\"\nt_span = [0, 1]\ncolour = 3\n", None).unwrap_err();
//! assert!(bad.to_string().contains("line 1"));
//! assert!(bad.to_string().contains("colour"));
//! ```

use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use toml::de::{DeTable, DeValue, ValueDeserializer};
use toml::Spanned;

use crate::error::{Error, Result};
use crate::graph::Graph;
use crate::model::{DoubleIntegrator, Model, SingleIntegrator, Topology};
use crate::ode::{OdeSystem, Options};
use crate::rng::Draw;
use crate::saturation::Saturation;
use crate::schedule::{Schedule, ScheduleData};

/// Largest number of agents a scenario may ask for.
pub const MAX_AGENTS: usize = 10_000_000;
/// Largest number of output points a scenario may ask for.
pub const MAX_POINTS: usize = 1_000_000;

/// Which model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// Single integrators (eq. 3).
    Single,
    /// Double integrators (§5.1).
    Double,
}

/// An edge `[i, j]` (weight 1) or `[i, j, w]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum EdgeSpec {
    /// Weighted.
    Weighted(usize, usize, f64),
    /// Unit weight.
    Unit(usize, usize),
}

impl EdgeSpec {
    fn triple(self) -> (usize, usize, f64) {
        match self {
            EdgeSpec::Weighted(i, j, w) => (i, j, w),
            EdgeSpec::Unit(i, j) => (i, j, 1.0),
        }
    }
}

/// The `[graph]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum GraphSpec {
    /// An explicit edge list.
    Edges {
        /// Number of agents.
        n: usize,
        /// One-way edges?
        #[serde(default)]
        directed: bool,
        /// `[i, j]` or `[i, j, w]`: agent `i` listens to `j`.
        edges: Vec<EdgeSpec>,
    },
    /// A seeded generator.
    Generator {
        /// `complete`, `path`, `ring`, `star`, `erdos_renyi`,
        /// `random_regular` or `watts_strogatz`.
        generator: String,
        /// Number of agents.
        n: usize,
        /// Edge probability (`erdos_renyi`).
        p: Option<f64>,
        /// Neighbours on each side (`ring`, `watts_strogatz`).
        k: Option<usize>,
        /// Degree (`random_regular`).
        d: Option<usize>,
        /// Rewiring probability (`watts_strogatz`).
        beta: Option<f64>,
        /// Seed of the random generators.
        #[serde(default)]
        seed: u64,
    },
    /// An edge-list CSV file (`i,j` or `i,j,w` per line, `#` comments, an
    /// optional header), relative to the scenario file.
    File {
        /// Path to the CSV.
        path: PathBuf,
        /// Number of agents (default: largest index + 1).
        n: Option<usize>,
        /// One-way edges?
        #[serde(default)]
        directed: bool,
    },
}

/// The `[initial]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum InitialSpec {
    /// Given values (`2n` for double integrators: positions then velocities).
    Explicit {
        /// The state.
        values: Vec<f64>,
    },
    /// Uniform draws on `[lo, hi)`, optionally shifted.
    Uniform {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
        /// Seed.
        #[serde(default)]
        seed: u64,
        /// Shift positions to this average.
        mean: Option<f64>,
        /// Shift positions so that `p . x0` is this (directed graphs).
        weighted_mean: Option<f64>,
        /// Shift velocities to this average (double integrators).
        velocity_mean: Option<f64>,
    },
}

/// The `[solver]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSpec {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Step limit.
    pub max_steps: usize,
    /// Locate kinks.
    pub locate_kinks: bool,
    /// Stop at steady state.
    pub steady_tol: Option<f64>,
    /// Largest step.
    pub max_step: Option<f64>,
}

impl Default for SolverSpec {
    fn default() -> Self {
        let o = Options::default();
        SolverSpec {
            rtol: o.rtol,
            atol: o.atol,
            max_steps: o.max_steps,
            locate_kinks: o.locate_kinks,
            steady_tol: None,
            max_step: None,
        }
    }
}

/// The `[output]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSpec {
    /// Evenly spaced output times over the span (0: every step).
    pub n_points: usize,
    /// `csv`, `npz` or `json`.
    pub format: String,
    /// Draw the trajectories.
    pub plot: bool,
    /// Plot title.
    pub title: Option<String>,
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            n_points: 501,
            format: "csv".into(),
            plot: true,
            title: None,
        }
    }
}

/// A checked, ready-to-run scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name for reports.
    pub name: String,
    /// Free text.
    pub description: String,
    /// The model.
    pub model: Model,
    /// The initial state.
    pub x0: Vec<f64>,
    /// Time span.
    pub t_span: (f64, f64),
    /// Integrator options (with `t_eval` from `output.n_points`).
    pub options: Options,
    /// Output settings.
    pub output: OutputSpec,
}

/// A problem found in a file, with where it is.
struct Problems<'s> {
    src: &'s str,
    /// `(line, text)`; problems without a line sort last.
    list: Vec<(usize, String)>,
}

impl<'s> Problems<'s> {
    fn line(&self, span: &Range<usize>) -> usize {
        self.src[..span.start.min(self.src.len())]
            .matches('\n')
            .count()
            + 1
    }
    fn add(&mut self, span: Option<Range<usize>>, key: &str, msg: impl std::fmt::Display) {
        let (line, at) = match span {
            Some(s) => {
                let line = self.line(&s);
                (line, format!("line {line}, key '{key}'"))
            }
            None => (usize::MAX, format!("key '{key}'")),
        };
        self.list.push((line, format!("{at}: {msg}")));
    }

    /// The problems in file order.
    fn into_error(mut self) -> Error {
        self.list.sort_by_key(|p| p.0);
        Error::Scenario(self.list.into_iter().map(|p| p.1).collect())
    }
}

const TOP_KEYS: [&str; 10] = [
    "name",
    "description",
    "model",
    "t_span",
    "graph",
    "schedule",
    "saturation",
    "initial",
    "solver",
    "output",
];

/// Deserialises the top-level `key`, reporting every problem serde finds in
/// it: after each error the offending entry is taken out of a copy of the
/// section and the section is read again, so that one wrong type does not
/// hide the next (a "missing field" for an entry taken out is not repeated).
fn field<T: DeserializeOwned>(
    table: &DeTable<'_>,
    key: &str,
    probs: &mut Problems<'_>,
) -> Option<(T, Range<usize>)> {
    let (_, v) = table.iter().find(|(k, _)| k.get_ref().as_ref() == key)?;
    let span = v.span();
    let mut value = v.get_ref().clone();
    let mut removed: Vec<String> = Vec::new();
    for _ in 0..64 {
        let e = match T::deserialize(ValueDeserializer::from(Spanned::new(
            span.clone(),
            value.clone(),
        ))) {
            Ok(t) => return removed.is_empty().then_some((t, span)),
            Err(e) => e,
        };
        let msg = e.message().trim().to_string();
        let inner = value.as_table().and_then(|t| {
            let by_span = e
                .span()
                .filter(|s| *s != span)
                .and_then(|s| t.iter().find(|(_, v)| v.span().contains(&s.start)))
                .map(|(k, v)| (k.get_ref().to_string(), v.span()));
            by_span.or_else(|| culprit(t, &msg))
        });
        let missing_removed = msg
            .strip_prefix("missing field `")
            .and_then(|m| m.split('`').next())
            .is_some_and(|f| removed.iter().any(|r| r == f));
        let Some((inner_key, inner_span)) = inner else {
            if !missing_removed {
                probs.add(Some(e.span().unwrap_or(span.clone())), key, msg);
            }
            return None;
        };
        probs.add(Some(inner_span), &format!("{key}.{inner_key}"), msg);
        if let DeValue::Table(t) = &mut value {
            let k = t
                .keys()
                .find(|k| k.get_ref().as_ref() == inner_key)
                .cloned();
            if let Some(k) = k {
                t.remove(&k);
            }
        }
        removed.push(inner_key);
    }
    None
}

/// The key of `table` a serde message is about. Internally tagged sections
/// lose spans inside serde, so the key is recovered from the message: the
/// field it names, or the key whose value it quotes.
fn culprit(table: &DeTable<'_>, msg: &str) -> Option<(String, Range<usize>)> {
    let named = msg.split('`').nth(1);
    table.iter().find_map(|(k, v)| {
        let key = k.get_ref().as_ref();
        let quoted = match v.get_ref() {
            DeValue::String(s) => msg.contains(&format!("\"{s}\"")),
            DeValue::Integer(i) => msg.contains(&format!("integer `{}`", i.as_str())),
            DeValue::Float(f) => msg.contains(&format!("floating point `{}`", f.as_str())),
            DeValue::Boolean(b) => msg.contains(&format!("boolean `{b}`")),
            _ => false,
        };
        (named == Some(key) || quoted).then(|| (key.to_string(), k.span()))
    })
}

fn read_csv_edges(
    path: &Path,
    directed: bool,
    n: Option<usize>,
) -> std::result::Result<Graph, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut edges = Vec::new();
    for (lineno, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let parsed: std::result::Result<Vec<f64>, _> =
            cells.iter().map(|c| c.parse::<f64>()).collect();
        let Ok(v) = parsed else {
            if lineno == 0 {
                continue; // header
            }
            return Err(format!(
                "{}:{}: expected numbers 'i,j[,w]', got '{line}'",
                path.display(),
                lineno + 1
            ));
        };
        let ok_index = |x: f64| x >= 0.0 && x.fract() == 0.0 && x < MAX_AGENTS as f64;
        if !(v.len() == 2 || v.len() == 3) || !ok_index(v[0]) || !ok_index(v[1]) {
            return Err(format!(
                "{}:{}: expected 'i,j[,w]' with non-negative integer i, j",
                path.display(),
                lineno + 1
            ));
        }
        edges.push((
            v[0] as usize,
            v[1] as usize,
            v.get(2).copied().unwrap_or(1.0),
        ));
    }
    let n = n.unwrap_or_else(|| edges.iter().map(|e| e.0.max(e.1) + 1).max().unwrap_or(0));
    Graph::from_edges(n, &edges, directed).map_err(|e| e.to_string())
}

fn build_graph(spec: GraphSpec, base: Option<&Path>) -> std::result::Result<Graph, String> {
    let need = |v: Option<f64>, name: &str| v.ok_or_else(|| format!("generator needs '{name}'"));
    let needu = |v: Option<usize>, name: &str| v.ok_or_else(|| format!("generator needs '{name}'"));
    match spec {
        GraphSpec::Edges { n, directed, edges } => {
            if n > MAX_AGENTS {
                return Err(format!("n = {n} is above the limit of {MAX_AGENTS} agents"));
            }
            let e: Vec<_> = edges.into_iter().map(EdgeSpec::triple).collect();
            Graph::from_edges(n, &e, directed).map_err(|e| e.to_string())
        }
        GraphSpec::Generator {
            generator,
            n,
            p,
            k,
            d,
            beta,
            seed,
        } => {
            if n > MAX_AGENTS {
                return Err(format!("n = {n} is above the limit of {MAX_AGENTS} agents"));
            }
            let g = match generator.as_str() {
                "complete" => {
                    if n > 20_000 {
                        return Err(format!("a complete graph on {n} agents is too large"));
                    }
                    Graph::complete(n)
                }
                "path" => Graph::path(n),
                "ring" => Graph::ring(n, k.unwrap_or(1)),
                "star" => Graph::star(n),
                "erdos_renyi" => {
                    if n > 50_000 {
                        return Err(format!("erdos_renyi draws all n^2/2 pairs; n = {n} is too large"));
                    }
                    Graph::erdos_renyi(n, need(p, "p")?, seed)
                }
                "random_regular" => Graph::random_regular(n, needu(d, "d")?, seed),
                "watts_strogatz" => Graph::watts_strogatz(n, needu(k, "k")?, need(beta, "beta")?, seed),
                other => {
                    return Err(format!(
                        "unknown generator '{other}' (complete, path, ring, star, erdos_renyi, random_regular, watts_strogatz)"
                    ))
                }
            };
            g.map_err(|e| e.to_string())
        }
        GraphSpec::File { path, n, directed } => {
            let full = match base {
                Some(b) if path.is_relative() => b.join(&path),
                _ => path,
            };
            read_csv_edges(&full, directed, n)
        }
    }
}

fn initial_state(spec: InitialSpec, model: &Model) -> std::result::Result<Vec<f64>, String> {
    let dim = model.dim();
    let n = model.n();
    match spec {
        InitialSpec::Explicit { values } => {
            if values.len() != dim {
                return Err(format!(
                    "has {} values, the model has {dim} states",
                    values.len()
                ));
            }
            if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                return Err(format!("values[{k}] is not finite"));
            }
            Ok(values)
        }
        InitialSpec::Uniform {
            lo,
            hi,
            seed,
            mean,
            weighted_mean,
            velocity_mean,
        } => {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(format!("needs finite lo < hi, got lo = {lo}, hi = {hi}"));
            }
            let mut d = Draw::new(seed);
            let mut x: Vec<f64> = (0..dim).map(|_| d.uniform_in(lo, hi)).collect();
            let shift = |v: &mut [f64], w: &[f64], target: f64| {
                let c: f64 =
                    v.iter().zip(w).map(|(a, b)| a * b).sum::<f64>() / w.iter().sum::<f64>();
                for a in v.iter_mut() {
                    *a += target - c;
                }
            };
            if mean.is_some() && weighted_mean.is_some() {
                return Err("give mean or weighted_mean, not both".into());
            }
            if let Some(m) = mean {
                shift(&mut x[..n], &vec![1.0; n], m);
            }
            if let Some(m) = weighted_mean {
                let Model::Single(s) = model else {
                    return Err("weighted_mean applies to single integrators".into());
                };
                let p = s
                    .invariant_weights()
                    .ok_or("weighted_mean needs a strongly connected graph")?
                    .to_vec();
                shift(&mut x, &p, m);
            }
            if let Some(m) = velocity_mean {
                if !matches!(model, Model::Double(_)) {
                    return Err("velocity_mean applies to double integrators".into());
                }
                shift(&mut x[n..], &vec![1.0; n], m);
            }
            Ok(x)
        }
    }
}

impl Scenario {
    /// Reads and checks a scenario file.
    ///
    /// # Errors
    /// An unreadable file, or [`Error::Scenario`] listing every problem.
    pub fn load(path: &Path) -> Result<Self> {
        let src = std::fs::read_to_string(path)
            .map_err(|e| Error::Scenario(vec![format!("cannot read {}: {e}", path.display())]))?;
        Self::parse(&src, path.parent())
    }

    /// Parses and checks a scenario from text; relative paths inside it are
    /// resolved against `base`.
    ///
    /// # Errors
    /// [`Error::Scenario`] listing every problem with its line and key.
    pub fn parse(src: &str, base: Option<&Path>) -> Result<Self> {
        let mut probs = Problems {
            src,
            list: Vec::new(),
        };
        let root = match DeTable::parse(src) {
            Ok(t) => t,
            Err(e) => {
                probs.add(e.span(), "(syntax)", e.message().trim());
                return Err(probs.into_error());
            }
        };
        let table = root.get_ref();
        for (k, _) in table.iter() {
            if !TOP_KEYS.contains(&k.get_ref().as_ref()) {
                probs.add(
                    Some(k.span()),
                    k.get_ref(),
                    format!("unknown key (expected one of {})", TOP_KEYS.join(", ")),
                );
            }
        }
        let name = field::<String>(table, "name", &mut probs).map(|v| v.0);
        let description = field::<String>(table, "description", &mut probs).map(|v| v.0);
        let kind = field::<ModelKind>(table, "model", &mut probs);
        let t_span = field::<[f64; 2]>(table, "t_span", &mut probs);
        let graph = field::<GraphSpec>(table, "graph", &mut probs);
        let schedule = field::<ScheduleData>(table, "schedule", &mut probs);
        let sat = field::<Saturation>(table, "saturation", &mut probs);
        let initial = field::<InitialSpec>(table, "initial", &mut probs);
        let solver = field::<SolverSpec>(table, "solver", &mut probs);
        let output = field::<OutputSpec>(table, "output", &mut probs);
        let has = |k: &str| table.iter().any(|(key, _)| key.get_ref().as_ref() == k);
        for key in ["model", "t_span", "saturation", "initial"] {
            if !has(key) {
                probs.add(None, key, "missing (required)");
            }
        }
        if has("graph") == has("schedule") {
            probs.add(None, "graph", "give exactly one of [graph] or [schedule]");
        }
        let span_of = |k: &str| -> Option<Range<usize>> {
            table
                .iter()
                .find(|(key, _)| key.get_ref().as_ref() == k)
                .map(|(key, _)| key.span())
        };
        // Semantic checks on what parsed.
        let topology = match (graph, schedule) {
            (Some((g, span)), None) => match build_graph(g, base) {
                Ok(g) => Some(Topology::Fixed(g)),
                Err(e) => {
                    probs.add(Some(span), "graph", e);
                    None
                }
            },
            (None, Some((s, span))) => match Schedule::try_from(s) {
                Ok(s) => Some(Topology::Switching(s)),
                Err(e) => {
                    probs.add(Some(span), "schedule", e);
                    None
                }
            },
            _ => None,
        };
        if let Some((s, span)) = &sat {
            if let Err(e) = s.validate() {
                probs.add(Some(span.clone()), "saturation", e);
            }
        }
        let t_span = t_span.and_then(|([a, b], span)| {
            if a.is_finite() && b.is_finite() && b > a {
                Some((a, b))
            } else {
                probs.add(
                    Some(span),
                    "t_span",
                    format!("needs finite start < end, got [{a}, {b}]"),
                );
                None
            }
        });
        let output = output.map(|o| o.0).unwrap_or_default();
        if !["csv", "npz", "json"].contains(&output.format.as_str()) {
            probs.add(
                span_of("output"),
                "output.format",
                format!("'{}' is not csv, npz or json", output.format),
            );
        }
        if output.n_points > MAX_POINTS || output.n_points == 1 {
            probs.add(
                span_of("output"),
                "output.n_points",
                format!(
                    "{} must be 0 (every step) or between 2 and {MAX_POINTS}",
                    output.n_points
                ),
            );
        }
        let model = match (kind, topology, sat) {
            (Some((k, kspan)), Some(top), Some((sat, sspan))) => {
                let built = match (k, top) {
                    (ModelKind::Single, top) => SingleIntegrator::new(top, sat).map(Model::from),
                    (ModelKind::Double, Topology::Fixed(g)) => {
                        DoubleIntegrator::new(g, sat).map(Model::from)
                    }
                    (ModelKind::Double, Topology::Switching(_)) => {
                        probs.add(
                            Some(kspan),
                            "model",
                            "double integrators need a fixed [graph]",
                        );
                        return Err(probs.into_error());
                    }
                };
                match built {
                    Ok(m) => Some(m),
                    Err(e) => {
                        probs.add(Some(sspan), "saturation", e);
                        None
                    }
                }
            }
            _ => None,
        };
        let x0 = match (&model, initial) {
            (Some(m), Some((spec, span))) => match initial_state(spec, m) {
                Ok(x) => Some(x),
                Err(e) => {
                    probs.add(Some(span), "initial", e);
                    None
                }
            },
            _ => None,
        };
        let solver = solver.map(|s| s.0).unwrap_or_default();
        let (Some(model), Some(x0), Some(t_span)) = (model, x0, t_span) else {
            return Err(probs.into_error());
        };
        let t_eval = (output.n_points >= 2).then(|| {
            let m = output.n_points - 1;
            (0..=m)
                .map(|k| {
                    if k == m {
                        t_span.1
                    } else {
                        t_span.0 + (t_span.1 - t_span.0) * k as f64 / m as f64
                    }
                })
                .collect()
        });
        let options = Options {
            rtol: solver.rtol,
            atol: solver.atol,
            max_steps: solver.max_steps,
            locate_kinks: solver.locate_kinks,
            steady_tol: solver.steady_tol,
            max_step: solver.max_step,
            t_eval,
            ..Options::default()
        };
        if let Err(e) = options.validate(model.dim(), t_span.0, t_span.1) {
            probs.add(span_of("solver"), "solver", e);
        }
        if !probs.list.is_empty() {
            return Err(probs.into_error());
        }
        Ok(Scenario {
            name: name.unwrap_or_else(|| "scenario".into()),
            description: description.unwrap_or_default(),
            model,
            x0,
            t_span,
            options,
            output,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reports_every_problem_with_its_line() {
        let src = "model = \"single\"\nt_span = [1.0, 0.0]\nfoo = 1\n[graph]\nkind = \"generator\"\ngenerator = \"ring\"\nn = 5\ncolour = \"red\"\n[saturation]\nkind = \"symmetric\"\nlevels = -1.0\n[initial]\nkind = \"explicit\"\nvalues = [1.0, 2.0]\n";
        let Err(Error::Scenario(p)) = Scenario::parse(src, None) else {
            panic!("should fail")
        };
        let all = p.join("\n");
        assert!(all.contains("line 3, key 'foo'"), "{all}");
        assert!(all.contains("colour"), "{all}");
        assert!(all.contains("line 2, key 't_span'"), "{all}");
        assert!(p.len() >= 3, "{all}");
    }

    #[test]
    fn every_problem_in_a_section_is_reported_in_file_order() {
        let src = "model = \"single\"\nt_span = [0, 10]\n[graph]\nkind = \"generator\"\ngenerator = \"ring\"\nn = \"six\"\nk = -1\ncolour = \"red\"\n[saturation]\nkind = \"symmetric\"\nlevels = 1.0\n[initial]\nkind = \"explicit\"\nvalues = [1.0]\n[solver]\nrtol = \"tight\"\nshiny = true\n";
        let Err(Error::Scenario(p)) = Scenario::parse(src, None) else {
            panic!("should fail")
        };
        let lines: Vec<&str> = p
            .iter()
            .map(|s| s.split(':').next().unwrap_or(""))
            .collect();
        assert_eq!(
            lines,
            [
                "line 6, key 'graph.n'",
                "line 7, key 'graph.k'",
                "line 8, key 'graph.colour'",
                "line 16, key 'solver.rtol'",
                "line 17, key 'solver.shiny'",
            ],
            "{p:?}"
        );
    }

    #[test]
    fn schedule_and_double_integrator_files() {
        let src = r#"
model = "single"
t_span = [0.0, 20.0]
[schedule]
n = 3
periodic = true
[[schedule.segments]]
duration = 1.0
edges = [[0, 1, { law = "sine", offset = 2.0, amplitude = 1.0 }]]
[[schedule.segments]]
duration = 1.0
edges = [[1, 2, { law = "const", a = 1.0 }]]
[saturation]
kind = "symmetric"
levels = [1.0, 2.0, 3.0]
[initial]
kind = "explicit"
values = [1.0, 2.0, 3.0]
[output]
n_points = 0
"#;
        let s = Scenario::parse(src, None).unwrap();
        assert_eq!(s.model.breakpoints(0.0, 3.0).unwrap(), vec![1.0, 2.0]);
        assert!(s.options.t_eval.is_none());
        let src = r#"
model = "double"
t_span = [0.0, 5.0]
[graph]
kind = "edges"
n = 3
edges = [[0, 1], [1, 2, 0.5]]
[saturation]
kind = "symmetric"
levels = 1.0
[initial]
kind = "uniform"
lo = -1
hi = 1
seed = 3
velocity_mean = 0.25
"#;
        let s = Scenario::parse(src, None).unwrap();
        assert_eq!(s.x0.len(), 6);
        assert!((s.x0[3..].iter().sum::<f64>() / 3.0 - 0.25).abs() < 1e-12);
        assert_eq!(s.options.t_eval.as_ref().unwrap().len(), 501);
    }
}
