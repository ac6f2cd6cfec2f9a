//! Scenario files: one TOML file describes a whole simulation (model,
//! topology, nonlinearity, initial state, span, solver settings, outputs).
//!
//! Parsing collects **every** problem in a file, each with its line and key,
//! instead of stopping at the first. Unknown keys are errors. Each section
//! is read by its serde type, and what serde refuses is read again key by
//! key, down to each list element (`read.rs`); lines come from the parser's
//! spans.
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

use serde::de::{DeserializeOwned, IgnoredAny};
use serde::{Deserialize, Serialize};
use toml::de::{DeTable, DeValue, ValueDeserializer};
use toml::Spanned;

use crate::error::{Error, Result};
use crate::generator::Generator;
use crate::model::{DoubleIntegrator, Model, SingleIntegrator, Topology};
use crate::ode::{OdeSystem, Options, Setting};
use crate::saturation::{Saturation, SaturationData};
use crate::schedule::{Schedule, ScheduleData};

mod build;
mod files;
mod read;
mod vector;

use build::{build_graph, initial_state, GraphProblem};
use files::{file_error, open_bounded, text_of};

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
#[serde(untagged, expecting = "expected an edge [i, j] or [i, j, w]")]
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
    /// A graph family by name (`generator = "ring"`), its size `n` and
    /// the parameters it takes, as [`Generator`] reads them.
    Generator(Generator),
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

/// The span of the key `key` inside the top-level table `section`.
fn key_span(table: &DeTable<'_>, section: &str, key: &str) -> Option<Range<usize>> {
    let (_, v) = table
        .iter()
        .find(|(k, _)| k.get_ref().as_ref() == section)?;
    let t = v.get_ref().as_table()?;
    t.iter()
        .find(|(k, _)| k.get_ref().as_ref() == key)
        .map(|(k, _)| k.span())
}

/// A core error as a problem's text (a plain message without its wrapper).
fn problem_text(e: &Error) -> String {
    match e {
        Error::Ode(crate::ode::Error::NotApplicable(m)) => m.clone(),
        e => e.to_string(),
    }
}

/// The `[solver]` section: flat option settings read by
/// [`Options::from_settings`], each wrong one reported at its own line
/// (`None` then). No section: the defaults.
fn solver_options(table: &DeTable<'_>, probs: &mut Problems<'_>) -> Option<Options> {
    let Some((_, section)) = table.iter().find(|(k, _)| k.get_ref().as_ref() == "solver") else {
        return Some(Options::default());
    };
    let Some(entries) = section.get_ref().as_table() else {
        probs.add(
            Some(section.span()),
            "solver",
            "must be a table of settings",
        );
        return None;
    };
    let mut settings = Vec::with_capacity(entries.len());
    let mut unreadable = false;
    for (k, v) in entries.iter() {
        let name = k.get_ref().to_string();
        match setting(v) {
            Some(s) => settings.push((name, s)),
            None => {
                probs.add(
                    Some(v.span()),
                    &format!("solver.{name}"),
                    "expected a number, a boolean or a list of numbers",
                );
                unreadable = true;
            }
        }
    }
    match Options::from_settings(settings) {
        Ok(o) => (!unreadable).then_some(o),
        Err(problems) => {
            for p in problems {
                let at = key_span(table, "solver", &p.name).or_else(|| Some(section.span()));
                probs.add(at, &format!("solver.{}", p.name), p);
            }
            None
        }
    }
}

/// A TOML value as a setting; `None` for dates and tables.
fn setting(v: &Spanned<DeValue<'_>>) -> Option<Setting> {
    let value = toml::Value::deserialize(ValueDeserializer::from(v.clone())).ok()?;
    Some(match value {
        toml::Value::Boolean(b) => Setting::Bool(b),
        toml::Value::Integer(i) => Setting::Int(i),
        toml::Value::Float(x) => Setting::Float(x),
        toml::Value::String(s) => Setting::Str(s),
        toml::Value::Array(xs) => Setting::List(
            xs.iter()
                .map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
                .collect::<Option<_>>()?,
        ),
        _ => return None,
    })
}

/// How a scenario may reach files other than itself.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Read files named by absolute paths, or relative paths that leave the
    /// scenario's folder. Off by default: a scenario from elsewhere must not
    /// be able to read (and quote in its errors) any file the user can read.
    pub allow_outside: bool,
}

/// Largest scenario file read, in bytes.
pub const MAX_SCENARIO_BYTES: u64 = 16 << 20;
/// Largest edge file read, in bytes (lowered to the memory budget when that
/// is smaller).
pub const MAX_EDGE_FILE_BYTES: u64 = 256 << 20;
/// Bytes of parsed TOML per byte of scenario text, an upper bound for
/// edge lists (the worst case: many small arrays), with room for one copy.
const PARSE_BYTES_PER_BYTE: usize = 128;

impl Scenario {
    /// Reads and checks a scenario file; the files it names must lie inside
    /// its folder (see [`Scenario::load_with`]).
    ///
    /// # Errors
    /// [`Error::File`] for a file that cannot or may not be read, or
    /// [`Error::Scenario`] listing every problem.
    pub fn load(path: &Path) -> Result<Self> {
        Self::load_with(path, &LoadOptions::default())
    }

    /// Reads and checks a scenario file. Only a regular text file of at most
    /// [`MAX_SCENARIO_BYTES`] is read; an edge file it names must be a
    /// regular text file of at most [`MAX_EDGE_FILE_BYTES`] (or the memory
    /// budget) and, unless `opts.allow_outside`, lie inside the scenario's
    /// folder.
    ///
    /// # Errors
    /// As [`Scenario::load`]; [`crate::ode::Error::Interrupted`] when the caller's
    /// interrupt check fires while an edge file is read.
    pub fn load_with(path: &Path, opts: &LoadOptions) -> Result<Self> {
        use std::io::Read;
        let mut reader = open_bounded(path, path, MAX_SCENARIO_BYTES, "a scenario file")?;
        let mut bytes = Vec::new();
        reader
            .read_to_end(&mut bytes)
            .map_err(|e| file_error(path, format!("cannot read it: {e}")))?;
        if bytes.len() as u64 > MAX_SCENARIO_BYTES {
            return Err(file_error(
                path,
                format!("is larger than the cap of {MAX_SCENARIO_BYTES} bytes for a scenario file"),
            ));
        }
        let src = text_of(bytes, path)?;
        let base = path.parent().unwrap_or(Path::new(""));
        Self::parse_with(&src, Some(base), opts)
    }

    /// Parses and checks a scenario from text; relative paths inside it are
    /// resolved against `base` and must stay inside it. Without a `base`
    /// the scenario may name no files.
    ///
    /// # Errors
    /// [`Error::Scenario`] listing every problem with its line and key.
    pub fn parse(src: &str, base: Option<&Path>) -> Result<Self> {
        Self::parse_with(src, base, &LoadOptions::default())
    }

    /// [`Scenario::parse`] with the file rules of `opts`.
    ///
    /// # Errors
    /// [`Error::Scenario`] listing every problem with its line and key;
    /// [`crate::ode::Error::Interrupted`] when the caller's interrupt check fires.
    pub fn parse_with(src: &str, base: Option<&Path>, opts: &LoadOptions) -> Result<Self> {
        // The parsed tree takes many times the text; refuse before building it.
        crate::limits::check(
            "scenario file (parsed)",
            src.len().saturating_mul(PARSE_BYTES_PER_BYTE),
        )?;
        let mut probs = Problems {
            src,
            list: Vec::new(),
        };
        let root = match DeTable::parse(src) {
            Ok(t) => Spanned::new(t.span(), DeValue::Table(t.into_inner())),
            Err(e) => {
                probs.add(e.span(), "(syntax)", e.message().trim());
                return Err(probs.into_error());
            }
        };
        let DeValue::Table(table) = root.get_ref() else {
            return Err(probs.into_error());
        };
        let s = read_sections(&root, table, &mut probs);
        check_presence(table, &mut probs);
        let topology = topology(s.graph, s.schedule, table, base, opts, &mut probs)?;
        let t_span = checked_span(s.t_span, &mut probs);
        check_output(&s.output, table, &mut probs);
        let model = match s.dim {
            Some(dim) if dim != 1 || s.radial => {
                vector::build(dim, s.radial, s.kind, topology, s.sat, table, &mut probs)
            }
            // A `dim` that is there but wrong is reported already.
            None if top_span(table, "dim").is_some() => None,
            None if s.radial => vector::build(1, true, s.kind, topology, s.sat, table, &mut probs),
            _ => build_model(s.kind, topology, s.sat, &mut probs),
        };
        let x0 = model
            .as_ref()
            .zip(s.initial)
            .and_then(|(m, spec)| initial_values(spec, m, &mut probs));
        if let Some(m) = &model {
            check_trajectory_size(&s.output, m, table, &mut probs);
        }
        let (Some(model), Some(x0), Some(t_span), Some(mut options)) =
            (model, x0, t_span, s.solver)
        else {
            return Err(probs.into_error());
        };
        match t_eval(s.output.n_points, t_span) {
            Ok(t) => options.output.t_eval = t,
            Err(e) => {
                probs.add(top_span(table, "output"), "output.n_points", e);
                return Err(probs.into_error());
            }
        }
        check_run(&options, &model, t_span, table, &mut probs);
        if !probs.list.is_empty() {
            return Err(probs.into_error());
        }
        Ok(Scenario {
            name: s.name.unwrap_or_else(|| "scenario".into()),
            description: s.description.unwrap_or_default(),
            model,
            x0,
            t_span,
            options,
            output: s.output,
        })
    }
}

/// The sections of a file, each deserialised once its keys passed their
/// checks (`None`: absent, or its problems are reported), with the span of
/// its key for the problems found later.
struct Sections {
    name: Option<String>,
    description: Option<String>,
    kind: Option<(ModelKind, Range<usize>)>,
    t_span: Option<([f64; 2], Range<usize>)>,
    graph: Option<(GraphSpec, Range<usize>)>,
    schedule: Option<(ScheduleData, Range<usize>)>,
    sat: Option<(Saturation, Range<usize>)>,
    /// `dim = d`: agents in `R^d` ([`vector`]).
    dim: Option<usize>,
    /// `[saturation] kind = "radial"`.
    radial: bool,
    initial: Option<(InitialSpec, Range<usize>)>,
    solver: Option<Options>,
    /// The defaults when absent or wrong.
    output: OutputSpec,
}

/// The keys a scenario file takes at its top level (their values are read
/// one by one, by their own types).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)] // read for its keys only
struct TopLevel {
    name: Option<IgnoredAny>,
    description: Option<IgnoredAny>,
    model: Option<IgnoredAny>,
    dim: Option<IgnoredAny>,
    t_span: Option<IgnoredAny>,
    graph: Option<IgnoredAny>,
    schedule: Option<IgnoredAny>,
    saturation: Option<IgnoredAny>,
    initial: Option<IgnoredAny>,
    solver: Option<IgnoredAny>,
    output: Option<IgnoredAny>,
}

/// Reads every key of the file by its serde type, each problem reported
/// once, at its own line.
fn read_sections(root: &Node<'_>, table: &DeTable<'_>, probs: &mut Problems<'_>) -> Sections {
    report("", read::read::<TopLevel>(root, "", &root.span()), probs);
    let radial = vector::is_radial(table);
    Sections {
        name: value::<String>(table, "name", probs).map(|v| v.0),
        description: value::<String>(table, "description", probs).map(|v| v.0),
        kind: value(table, "model", probs),
        t_span: value(table, "t_span", probs),
        graph: section(table, "graph", probs),
        schedule: section(table, "schedule", probs),
        sat: if radial {
            vector::read_radial(table, probs)
        } else {
            read_saturation(table, probs)
        },
        dim: dim(table, probs),
        radial,
        initial: section(table, "initial", probs),
        solver: solver_options(table, probs),
        output: section::<OutputSpec>(table, "output", probs)
            .map(|v| v.0)
            .unwrap_or_default(),
    }
}

/// A parsed value with its span.
type Node<'i> = Spanned<DeValue<'i>>;

/// Reports what [`read::read`] found inside the value of `key`.
fn report<T>(
    key: &str,
    read: std::result::Result<T, Vec<read::Found>>,
    probs: &mut Problems<'_>,
) -> Option<T> {
    match read {
        Ok(t) => Some(t),
        Err(found) => {
            for f in found {
                let path = match (key.is_empty(), f.path.is_empty()) {
                    (true, _) => f.path,
                    (false, true) => key.to_string(),
                    (false, false) if f.path.starts_with('[') => format!("{key}{}", f.path),
                    (false, false) => format!("{key}.{}", f.path),
                };
                probs.add(Some(f.span), &path, f.message);
            }
            None
        }
    }
}

/// The top-level `key` read as a `T`, with the span of its key; `None`
/// when absent or wrong (reported).
fn value<T: DeserializeOwned>(
    table: &DeTable<'_>,
    key: &str,
    probs: &mut Problems<'_>,
) -> Option<(T, Range<usize>)> {
    let (k, v) = table.iter().find(|(k, _)| k.get_ref().as_ref() == key)?;
    report(key, read::read::<T>(v, key, &k.span()), probs).map(|t| (t, k.span()))
}

/// The top-level table `key` read as a `T`: [`value`] for a section,
/// which must be a table.
fn section<T: DeserializeOwned>(
    table: &DeTable<'_>,
    key: &str,
    probs: &mut Problems<'_>,
) -> Option<(T, Range<usize>)> {
    let (k, v) = table.iter().find(|(k, _)| k.get_ref().as_ref() == key)?;
    if v.get_ref().as_table().is_none() {
        let msg = format!("must be a table, got {}", read::shape(v));
        probs.add(Some(k.span()), key, msg);
        return None;
    }
    value(table, key, probs)
}

/// The top-level `dim`: a positive integer (0 is refused here too, in the
/// same words, rather than later as a model problem).
fn dim(table: &DeTable<'_>, probs: &mut Problems<'_>) -> Option<usize> {
    let (_, v) = table.iter().find(|(k, _)| k.get_ref().as_ref() == "dim")?;
    let got = match i64::deserialize(ValueDeserializer::from(v.clone())) {
        Ok(d) if d > 0 => return usize::try_from(d).ok(),
        Ok(d) => d.to_string(),
        Err(_) => read::shape(v),
    };
    let msg = format!("dim must be a positive integer (the components of each agent), got {got}");
    probs.add(Some(v.span()), "dim", msg);
    None
}

/// The `[saturation]` section: read unchecked, then checked, so that a bad
/// level or an empty list is reported at the key holding it (bounds out of
/// order at the section: they are about `lo` and `hi` together).
fn read_saturation(
    table: &DeTable<'_>,
    probs: &mut Problems<'_>,
) -> Option<(Saturation, Range<usize>)> {
    let (data, span) = section::<SaturationData>(table, "saturation", probs)?;
    if matches!(data, SaturationData::Identity) && !identity_alone(table, probs) {
        return None;
    }
    let e = match Saturation::try_from(data) {
        Ok(s) => return Some((s, span)),
        Err(e) => e,
    };
    let key = match &e {
        Error::BadLevel { .. } => Some("levels"),
        Error::Ode(crate::ode::Error::BadParameter { name, .. }) => Some(*name),
        _ => None,
    };
    match key.and_then(|k| Some((k, key_span(table, "saturation", k)?))) {
        Some((k, at)) => probs.add(Some(at), &format!("saturation.{k}"), e),
        None => probs.add(Some(span), "saturation", e),
    }
    None
}

/// Reports the keys of `[saturation] kind = "identity"` other than
/// `kind`: serde reads a variant without fields from any table, so these
/// are refused here; `true` when there are none.
fn identity_alone(table: &DeTable<'_>, probs: &mut Problems<'_>) -> bool {
    let Some(DeValue::Table(t)) = table
        .iter()
        .find(|(k, _)| k.get_ref().as_ref() == "saturation")
        .map(|(_, v)| v.get_ref())
    else {
        return true;
    };
    let mut alone = true;
    for (k, _) in t.iter().filter(|(k, _)| k.get_ref().as_ref() != "kind") {
        let key = format!("saturation.{}", k.get_ref());
        probs.add(Some(k.span()), &key, "unknown key (expected kind only)");
        alone = false;
    }
    alone
}

/// The span of the top-level key `key`.
fn top_span(table: &DeTable<'_>, key: &str) -> Option<Range<usize>> {
    table
        .iter()
        .find(|(k, _)| k.get_ref().as_ref() == key)
        .map(|(k, _)| k.span())
}

/// Reports the required top-level keys that are missing, and a file with
/// both or neither of `[graph]` and `[schedule]`.
fn check_presence(table: &DeTable<'_>, probs: &mut Problems<'_>) {
    let has = |k: &str| top_span(table, k).is_some();
    for key in ["model", "t_span", "saturation", "initial"] {
        if !has(key) {
            probs.add(None, key, "missing (required)");
        }
    }
    if has("graph") == has("schedule") {
        probs.add(None, "graph", "give exactly one of [graph] or [schedule]");
    }
}

/// The topology of the `[graph]` or the `[schedule]` that parsed.
///
/// # Errors
/// [`crate::ode::Error::Interrupted`] when the caller's interrupt check fires while an
/// edge file is read; every other problem is reported (`None` then).
fn topology(
    graph: Option<(GraphSpec, Range<usize>)>,
    schedule: Option<(ScheduleData, Range<usize>)>,
    table: &DeTable<'_>,
    base: Option<&Path>,
    opts: &LoadOptions,
    probs: &mut Problems<'_>,
) -> Result<Option<Topology>> {
    match (graph, schedule) {
        (Some((g, span)), None) => match build_graph(g, base, opts) {
            Ok(g) => Ok(Some(Topology::Fixed(g))),
            Err(GraphProblem {
                error: e @ Error::Ode(crate::ode::Error::Interrupted { .. }),
                ..
            }) => Err(e),
            Err(p) => {
                let leaf = p.key.trim_start_matches("graph.");
                let at = key_span(table, "graph", leaf).unwrap_or(span);
                probs.add(Some(at), &p.key, problem_text(&p.error));
                Ok(None)
            }
        },
        (None, Some((s, span))) => Ok(switching(s, span, table, probs)),
        _ => Ok(None),
    }
}

/// The switching topology of a `[schedule]` (`span`: its key).
fn switching(
    s: ScheduleData,
    span: Range<usize>,
    table: &DeTable<'_>,
    probs: &mut Problems<'_>,
) -> Option<Topology> {
    if s.n > MAX_AGENTS {
        probs.add(
            key_span(table, "schedule", "n").or(Some(span)),
            "schedule.n",
            format!("n = {} is above the limit of {MAX_AGENTS} agents", s.n),
        );
        return None;
    }
    match Schedule::try_from(s) {
        Ok(s) => Some(Topology::Switching(s)),
        Err(e) => {
            probs.add(Some(span), "schedule", e);
            None
        }
    }
}

/// The time span, if finite and increasing.
fn checked_span(
    t_span: Option<([f64; 2], Range<usize>)>,
    probs: &mut Problems<'_>,
) -> Option<(f64, f64)> {
    let ([a, b], span) = t_span?;
    if a.is_finite() && b.is_finite() && b > a {
        return Some((a, b));
    }
    probs.add(
        Some(span),
        "t_span",
        format!("needs finite start < end, got [{a}, {b}]"),
    );
    None
}

/// Reports an unknown output format and a number of points out of range.
fn check_output(output: &OutputSpec, table: &DeTable<'_>, probs: &mut Problems<'_>) {
    let at = |key: &str| key_span(table, "output", key).or_else(|| top_span(table, "output"));
    if !["csv", "npz", "json"].contains(&output.format.as_str()) {
        probs.add(
            at("format"),
            "output.format",
            format!("'{}' is not csv, npz or json", output.format),
        );
    }
    if output.n_points > MAX_POINTS || output.n_points == 1 {
        probs.add(
            at("n_points"),
            "output.n_points",
            format!(
                "{} must be 0 (every step) or between 2 and {MAX_POINTS}",
                output.n_points
            ),
        );
    }
}

/// The model of `model = ...` over the topology with the saturation, when
/// all three parsed.
fn build_model(
    kind: Option<(ModelKind, Range<usize>)>,
    topology: Option<Topology>,
    sat: Option<(Saturation, Range<usize>)>,
    probs: &mut Problems<'_>,
) -> Option<Model> {
    let ((kind, _), top, (sat, sspan)) = (kind?, topology?, sat?);
    let built = match (kind, top) {
        (ModelKind::Single, top) => SingleIntegrator::new(top, sat).map(Model::from),
        (ModelKind::Double, Topology::Fixed(g)) => DoubleIntegrator::new(g, sat).map(Model::from),
        (ModelKind::Double, Topology::Switching(s)) => {
            DoubleIntegrator::switching(s, sat).map(Model::from)
        }
    };
    built
        .map_err(|e| probs.add(Some(sspan), "saturation", e))
        .ok()
}

/// The initial state of `[initial]` (`spec`, with the span of its key) for
/// `model`.
fn initial_values(
    (spec, span): (InitialSpec, Range<usize>),
    model: &Model,
    probs: &mut Problems<'_>,
) -> Option<Vec<f64>> {
    initial_state(spec, model)
        .map_err(|e| probs.add(Some(span), "initial", problem_text(&e)))
        .ok()
}

/// Reports a stored trajectory (one state per output time) above the
/// memory budget.
fn check_trajectory_size(
    output: &OutputSpec,
    model: &Model,
    table: &DeTable<'_>,
    probs: &mut Problems<'_>,
) {
    let bytes = crate::limits::bytes::<f64>(output.n_points.saturating_mul(model.dim()));
    if let Err(e) = crate::limits::check("output.n_points", bytes) {
        probs.add(
            key_span(table, "output", "n_points").or_else(|| top_span(table, "output")),
            "output.n_points",
            format!(
                "{} output times of {} states each: {e}",
                output.n_points,
                model.dim()
            ),
        );
    }
}

/// `n_points` evenly spaced output times over `t_span`, ending exactly at
/// its end; `None` (every step) for 0.
///
/// # Errors
/// [`crate::ode::Error::MemoryBudget`] when they do not fit.
fn t_eval(n_points: usize, t_span: (f64, f64)) -> Result<Option<Vec<f64>>> {
    if n_points < 2 {
        return Ok(None);
    }
    let m = n_points - 1;
    let mut t = crate::limits::with_capacity("output.n_points", n_points)?;
    t.extend((0..=m).map(|k| {
        if k == m {
            t_span.1
        } else {
            t_span.0 + (t_span.1 - t_span.0) * k as f64 / m as f64
        }
    }));
    Ok(Some(t))
}

/// Reports options that do not fit the model and span, and a span whose
/// breakpoints are closer than the time resolution there.
fn check_run(
    options: &Options,
    model: &Model,
    t_span: (f64, f64),
    table: &DeTable<'_>,
    probs: &mut Problems<'_>,
) {
    if let Err(e) = options
        .validate(model.dim(), t_span.0, t_span.1)
        .map_err(Error::from)
    {
        let (key, at) = match &e {
            Error::Ode(crate::ode::Error::BadOption { name: "t_eval", .. }) => {
                ("output.n_points".to_string(), top_span(table, "output"))
            }
            Error::Ode(crate::ode::Error::BadOption { name, .. }) => (
                format!("solver.{name}"),
                key_span(table, "solver", name).or_else(|| top_span(table, "solver")),
            ),
            _ => ("solver".to_string(), top_span(table, "solver")),
        };
        probs.add(at, &key, e);
    }
    if let Err(e) = crate::ode::check_breakpoint_gap(model, t_span.0, t_span.1) {
        probs.add(top_span(table, "t_span"), "t_span", e);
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
        assert!(s.options.output.t_eval.is_none());
        // The same schedule at t = 1e17: segments of 1 are below the time
        // resolution there, so the file is refused instead of running forever.
        let far = src.replace(
            "t_span = [0.0, 20.0]",
            "t_span = [1e17, 1.000000000000001e17]",
        );
        let e = Scenario::parse(&far, None).unwrap_err().to_string();
        assert!(
            e.contains("key 't_span'") && e.contains("time resolution"),
            "{e}"
        );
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
        assert_eq!(s.options.output.t_eval.as_ref().unwrap().len(), 501);
    }

    /// A fresh folder under the system's temporary folder.
    fn scratch(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("satcons-scenario-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn file_scenario(path: &str) -> String {
        format!(
            "model = \"single\"\nt_span = [0.0, 1.0]\n[graph]\nkind = \"file\"\npath = {path:?}\n[saturation]\nkind = \"symmetric\"\nlevels = 1.0\n[initial]\nkind = \"uniform\"\nlo = -1\nhi = 1\n"
        )
    }

    /// Loads `dir/s.toml` naming `path` as its edge file; the error text.
    fn load_error(dir: &Path, path: &str, opts: &LoadOptions) -> String {
        let s = dir.join("s.toml");
        std::fs::write(&s, file_scenario(path)).unwrap();
        Scenario::load_with(&s, opts).unwrap_err().to_string()
    }

    const SECRET: &str = "0,1\nTOP-SECRET-CONTENT,2\n";

    #[test]
    fn edge_files_inside_the_folder_are_read() {
        let d = scratch("inside");
        std::fs::create_dir_all(d.join("sub")).unwrap();
        std::fs::write(d.join("sub/e.csv"), "i,j\n0,1\n1,2 # comment\n").unwrap();
        let s = d.join("s.toml");
        std::fs::write(&s, file_scenario("sub/../sub/e.csv")).unwrap();
        let sc = Scenario::load(&s).unwrap();
        assert_eq!(sc.model.n(), 3);
    }

    #[test]
    fn paths_that_leave_the_folder_are_refused_without_quoting() {
        let d = scratch("escape");
        let inner = d.join("inner");
        std::fs::create_dir_all(&inner).unwrap();
        std::fs::write(d.join("outside.csv"), SECRET).unwrap();
        let opts = LoadOptions::default();
        let e = load_error(&inner, "../outside.csv", &opts);
        assert!(
            e.contains("key 'graph.path'") && e.contains("leaves the scenario's folder"),
            "{e}"
        );
        assert!(!e.contains("TOP-SECRET"), "{e}");
        // Absolute: refused, and read only when the caller opts in.
        let abs = d.join("outside.csv").display().to_string();
        let e = load_error(&inner, &abs, &opts);
        assert!(e.contains("absolute paths are refused"), "{e}");
        let allow = LoadOptions {
            allow_outside: true,
        };
        let e = load_error(&inner, &abs, &allow);
        assert!(e.contains("line 2, cell 1: not a number"), "{e}");
        assert!(!e.contains("TOP-SECRET"), "{e}");
        // Given as text, a scenario has no folder.
        let e = Scenario::parse(&file_scenario("e.csv"), None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no folder"), "{e}");
    }

    #[cfg(unix)]
    #[test]
    fn symbolic_links_that_escape_are_refused() {
        let d = scratch("symlink");
        let inner = d.join("inner");
        std::fs::create_dir_all(&inner).unwrap();
        std::fs::write(d.join("outside.csv"), SECRET).unwrap();
        std::os::unix::fs::symlink(d.join("outside.csv"), inner.join("link.csv")).unwrap();
        std::os::unix::fs::symlink(&d, inner.join("up")).unwrap();
        for p in ["link.csv", "up/outside.csv"] {
            let e = load_error(&inner, p, &LoadOptions::default());
            assert!(e.contains("leaves the scenario's folder"), "{p}: {e}");
        }
        // A link that stays inside is fine.
        std::fs::write(inner.join("e.csv"), "0,1\n").unwrap();
        std::os::unix::fs::symlink(inner.join("e.csv"), inner.join("ok.csv")).unwrap();
        std::fs::write(inner.join("s.toml"), file_scenario("ok.csv")).unwrap();
        assert!(Scenario::load(&inner.join("s.toml")).is_ok());
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn only_regular_files_are_read() {
        let d = scratch("special");
        std::fs::create_dir_all(d.join("dir")).unwrap();
        let e = load_error(&d, "dir", &LoadOptions::default());
        assert!(e.contains("not a regular file"), "{e}");
        let allow = LoadOptions {
            allow_outside: true,
        };
        let e = load_error(&d, "/dev/zero", &allow);
        assert!(e.contains("not a regular file"), "{e}");
        let e = Scenario::load(Path::new("/dev/zero"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a regular file"), "{e}");
        let e = Scenario::load(&d).unwrap_err().to_string();
        assert!(e.contains("not a regular file"), "{e}");
    }

    #[test]
    fn binary_and_oversized_files_are_refused() {
        let d = scratch("binary");
        std::fs::write(d.join("nul.csv"), vec![0u8; 100_000]).unwrap();
        let e = load_error(&d, "nul.csv", &LoadOptions::default());
        assert!(e.contains("not a text file"), "{e}");
        std::fs::write(d.join("latin.csv"), b"0,1\n\xff\xfe,2\n").unwrap();
        let e = load_error(&d, "latin.csv", &LoadOptions::default());
        assert!(
            e.contains("not a text file (invalid UTF-8 on line 2)"),
            "{e}"
        );
        std::fs::write(d.join("long.csv"), "1".repeat(10_000)).unwrap();
        let e = load_error(&d, "long.csv", &LoadOptions::default());
        assert!(e.contains("longer than"), "{e}");
        // Sparse files: the size is refused before anything is read.
        let big = std::fs::File::create(d.join("big.csv")).unwrap();
        big.set_len(MAX_EDGE_FILE_BYTES + 1).unwrap();
        let e = load_error(&d, "big.csv", &LoadOptions::default());
        assert!(e.contains("above the cap of"), "{e}");
        let big = std::fs::File::create(d.join("big.toml")).unwrap();
        big.set_len(MAX_SCENARIO_BYTES + 1).unwrap();
        let e = Scenario::load(&d.join("big.toml")).unwrap_err().to_string();
        assert!(
            e.contains("above the cap of 16777216 bytes for a scenario file"),
            "{e}"
        );
        std::fs::write(d.join("nul.toml"), vec![0u8; 1000]).unwrap();
        let e = Scenario::load(&d.join("nul.toml")).unwrap_err().to_string();
        assert!(e.contains("not a text file"), "{e}");
    }

    #[test]
    fn sizes_beyond_the_budget_name_their_key() {
        let src = "model = \"single\"\nt_span = [0.0, 1.0]\n[graph]\nkind = \"generator\"\ngenerator = \"ring\"\nn = 10000000\nk = 4000000\n[saturation]\nkind = \"symmetric\"\nlevels = 1.0\n[initial]\nkind = \"uniform\"\nlo = -1\nhi = 1\n";
        let e = Scenario::parse(src, None).unwrap_err().to_string();
        assert!(
            e.contains("line 7, key 'graph.k'") && e.contains("memory budget"),
            "{e}"
        );
        let src = "model = \"single\"\nt_span = [0.0, 1.0]\n[graph]\nkind = \"generator\"\ngenerator = \"complete\"\nn = 9000000\n[saturation]\nkind = \"symmetric\"\nlevels = 1.0\n[initial]\nkind = \"uniform\"\nlo = -1\nhi = 1\n";
        let e = Scenario::parse(src, None).unwrap_err().to_string();
        assert!(
            e.contains("line 6, key 'graph.n'") && e.contains("memory budget"),
            "{e}"
        );
        let src = "model = \"single\"\nt_span = [0.0, 1.0]\n[schedule]\nn = 1000000000000\n[[schedule.segments]]\nduration = 1.0\nedges = [[0, 1, { law = \"const\", a = 1.0 }]]\n[saturation]\nkind = \"symmetric\"\nlevels = 1.0\n[initial]\nkind = \"uniform\"\nlo = -1\nhi = 1\n";
        let e = Scenario::parse(src, None).unwrap_err().to_string();
        assert!(
            e.contains("line 4, key 'schedule.n'") && e.contains("limit"),
            "{e}"
        );
    }

    #[test]
    fn generators_are_the_core_families_with_their_defaults() {
        let src = |graph: &str| {
            format!("model = \"single\"\nt_span = [0.0, 1.0]\n[graph]\nkind = \"generator\"\n{graph}\n[saturation]\nkind = \"identity\"\n[initial]\nkind = \"uniform\"\nlo = -1\nhi = 1\n")
        };
        let s = Scenario::parse(&src("generator = \"grid\"\nn = 4"), None).unwrap();
        assert_eq!(s.model.n(), 16);
        let s = Scenario::parse(&src("generator = \"random_regular\"\nn = 10"), None).unwrap();
        assert_eq!(s.model.n(), 10);
        let e = Scenario::parse(&src("generator = \"ring\"\nn = 8\nd = 3"), None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(
                "line 7, key 'graph.d': unknown key (expected one of kind, generator, n, k)"
            ),
            "{e}"
        );
        let e = Scenario::parse(&src("generator = \"grid\"\nn = 4000"), None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 6, key 'graph.n'") && e.contains("16000000 agents"),
            "{e}"
        );
    }

    #[test]
    fn serde_s_refusals_are_told_in_plain_words_at_their_element() {
        let src = "model = \"triple\"\nt_span = [0.0]\n[graph]\nkind = \"edges\"\nn = 3\nedges = [[0, 1], [0, \"x\"], 5]\n[saturation]\nkind = \"symmetric\"\nlevels = [1.0, true, 2.0]\n[initial]\nkind = \"uniform\"\nlo = -1\nhi = 1\nseed = -2\n";
        let p = problems(src);
        assert_eq!(
            p,
            [
                "line 1, key 'model': 'triple' is not a known model (expected one of \"single\", \"double\")",
                "line 2, key 't_span': expected an array of length 2, got 1 entry",
                "line 6, key 'graph.edges[1]': expected an edge [i, j] or [i, j, w], got an array of 2 entries",
                "line 6, key 'graph.edges[2]': expected an edge [i, j] or [i, j, w], got an integer",
                "line 9, key 'saturation.levels[1]': expected a number, got a boolean",
                "line 14, key 'initial.seed': expected a non-negative integer, got integer `-2`",
            ],
            "{p:#?}"
        );
        let p = problems(&src.replace("levels = [1.0, true, 2.0]", "levels = \"high\""));
        assert!(
            p.contains(&"line 9, key 'saturation.levels': expected a number (for every agent) or a list of numbers (one per agent), got a string".to_string()),
            "{p:#?}"
        );
        let p = problems(&src.replace(
            "kind = \"symmetric\"\nlevels = [1.0, true, 2.0]",
            "kind = \"identity\"\nlevels = 1.0",
        ));
        assert!(
            p.contains(
                &"line 9, key 'saturation.levels': unknown key (expected kind only)".to_string()
            ),
            "{p:#?}"
        );
    }

    /// The problems of `src`, which must fail to parse.
    fn problems(src: &str) -> Vec<String> {
        match Scenario::parse(src, None) {
            Err(Error::Scenario(p)) => p,
            other => panic!("should fail with problems: {other:?}"),
        }
    }

    /// The `line N, key 'k'` part of each problem.
    fn places(p: &[String]) -> Vec<&str> {
        p.iter()
            .map(|s| s.split(':').next().unwrap_or(""))
            .collect()
    }

    #[test]
    fn wrong_keys_across_sections_are_all_reported_each_at_its_line() {
        let src = r#"model = "single"
t_span = [0.0, 10.0]
[graph]
kind = "generator"
generator = "ring"
n = -3
[schedule]
n = 3
[[schedule.segments]]
duration = 1.0
edges = [[0, 1, { law = "const", a = 1.0 }], [1, 2, 2.0]]
[[schedule.segments]]
duration = "long"
edges = [[0, 1, { law = "sine", offset = 1.0 }]]
[saturation]
kind = "asymmetric"
lo = [-1.0, "x"]
hi = true
[initial]
kind = "uniform"
lo = "low"
hi = 1.0
seed = -1
[solver]
rtol = "tight"
[output]
plot = "yes"
n_points = 1.5
"#;
        let p = problems(src);
        assert_eq!(
            places(&p),
            [
                "line 6, key 'graph.n'",
                "line 11, key 'schedule.segments[0].edges[1][2]'",
                "line 13, key 'schedule.segments[1].duration'",
                "line 14, key 'schedule.segments[1].edges[0][2]'",
                "line 17, key 'saturation.lo[1]'",
                "line 18, key 'saturation.hi'",
                "line 21, key 'initial.lo'",
                "line 23, key 'initial.seed'",
                "line 25, key 'solver.rtol'",
                "line 27, key 'output.plot'",
                "line 28, key 'output.n_points'",
                "key 'graph'",
            ],
            "{p:#?}"
        );
        assert!(
            p[3].contains("missing key 'amplitude' (required by law = \"sine\")"),
            "{p:#?}"
        );
        assert!(
            p[11].contains("give exactly one of [graph] or [schedule]"),
            "{p:#?}"
        );
    }

    #[test]
    fn a_plain_number_as_a_weight_law_says_what_to_write() {
        let src = "model = \"single\"\nt_span = [0.0, 1.0]\n[schedule]\nn = 2\n[[schedule.segments]]\nduration = 1.0\nedges = [[0, 1, 2.5]]\n[saturation]\nkind = \"identity\"\n[initial]\nkind = \"uniform\"\nlo = -1\nhi = 1\n";
        let p = problems(src);
        assert_eq!(p.len(), 1, "{p:#?}");
        let msg = &p[0];
        assert!(
            msg.starts_with("line 7, key 'schedule.segments[0].edges[0][2]': a plain number is not a weight law"),
            "{msg}"
        );
        assert!(msg.contains("write { law = \"const\", a = 2.5 }"), "{msg}");
        assert!(msg.contains("{ law = \"sine\", offset = "), "{msg}");
        assert!(!msg.contains("internally tagged"), "{msg}");
        // The forms it suggests are what the schedule takes.
        for law in [
            "{ law = \"const\", a = 1.5 }",
            "{ law = \"sine\", offset = 2.0, amplitude = 1.0 }",
        ] {
            let s = Scenario::parse(&src.replace("2.5", law), None);
            assert!(s.is_ok(), "{law}: {s:?}");
        }
        // An edge without its law says the same.
        let p = problems(&src.replace("[0, 1, 2.5]", "[0, 1]"));
        assert!(
            p[0].starts_with("line 7, key 'schedule.segments[0].edges[0]': expected an edge [i, j, law] with a weight law such as { law = \"const\""),
            "{p:#?}"
        );
    }

    #[test]
    fn unknown_keys_in_every_section_are_reported_at_their_line() {
        let src = r#"model = "single"
t_span = [0.0, 1.0]
top_extra = 1
[graph]
kind = "edges"
n = 2
edges = [[0, 1]]
graph_extra = 1
[schedule]
n = 2
schedule_extra = 1
[[schedule.segments]]
duration = 1.0
segment_extra = 1
edges = [[0, 1, { law = "const", a = 1.0, law_extra = 1 }]]
[saturation]
kind = "identity"
saturation_extra = 1
[initial]
kind = "explicit"
values = [1.0, 2.0]
initial_extra = 1
[solver]
solver_extra = 1
[output]
output_extra = 1
"#;
        let p = problems(src);
        let unknown: Vec<&str> = p
            .iter()
            .filter(|s| s.contains("unknown"))
            .map(|s| s.split(':').next().unwrap_or(""))
            .collect();
        assert_eq!(
            unknown,
            [
                "line 3, key 'top_extra'",
                "line 8, key 'graph.graph_extra'",
                "line 11, key 'schedule.schedule_extra'",
                "line 14, key 'schedule.segments[0].segment_extra'",
                "line 15, key 'schedule.segments[0].edges[0][2].law_extra'",
                "line 18, key 'saturation.saturation_extra'",
                "line 22, key 'initial.initial_extra'",
                "line 24, key 'solver.solver_extra'",
                "line 26, key 'output.output_extra'",
            ],
            "{p:#?}"
        );
        assert!(
            p[1].ends_with("unknown key (expected one of kind, n, directed, edges)"),
            "{p:#?}"
        );
        // Each kind of graph takes its own keys.
        for (kind, extra) in [
            ("generator", "edges = []"),
            ("file", "generator = \"ring\""),
        ] {
            let src = format!("model = \"single\"\nt_span = [0.0, 1.0]\n[graph]\nkind = \"{kind}\"\n{extra}\n[saturation]\nkind = \"identity\"\n[initial]\nkind = \"uniform\"\nlo = -1\nhi = 1\n");
            let p = problems(&src);
            // A generator names its family first; a file takes no generator.
            let want = match kind {
                "generator" => {
                    "missing key 'generator' (one of \"complete\", \"path\", \"ring\", \"grid\""
                }
                _ => "unknown key",
            };
            assert!(
                p.iter().any(|q| q.starts_with("line ")
                    && q.contains("key 'graph")
                    && q.contains(want)),
                "{kind}: {p:#?}"
            );
        }
    }

    #[test]
    fn tags_and_section_shapes_are_checked_first() {
        let src = "model = \"single\"\nt_span = [0.0, 1.0]\nsaturation = 3\n[graph]\nn = 3\n[initial]\nkind = \"gaussian\"\nsigma = 1\n";
        let p = problems(src);
        assert_eq!(
            places(&p),
            [
                "line 3, key 'saturation'",
                "line 4, key 'graph'",
                "line 7, key 'initial.kind'",
            ],
            "{p:#?}"
        );
        assert!(p[0].ends_with("must be a table, got an integer"), "{p:#?}");
        assert!(p[1].contains("missing key 'kind'"), "{p:#?}");
        assert!(p[2].contains("'gaussian' is not a known kind"), "{p:#?}");
    }

    #[test]
    fn bad_saturation_values_are_reported_at_their_key() {
        let src = "model = \"single\"\nt_span = [0.0, 1.0]\n[graph]\nkind = \"generator\"\ngenerator = \"ring\"\nn = 3\n[saturation]\nkind = \"symmetric\"\nlevels = [1.0, -1.0, 2.0]\n[initial]\nkind = \"uniform\"\nlo = -1\nhi = 1\n";
        let p = problems(src);
        assert_eq!(places(&p), ["line 9, key 'saturation.levels'"], "{p:#?}");
        assert!(p[0].contains("s[1] = -1"), "{p:#?}");
        let p = problems(&src.replace("[1.0, -1.0, 2.0]", "[]"));
        assert_eq!(places(&p), ["line 9, key 'saturation.levels'"], "{p:#?}");
        // Bounds out of order are about both keys: the section.
        let asym = src.replace(
            "kind = \"symmetric\"\nlevels = [1.0, -1.0, 2.0]",
            "kind = \"asymmetric\"\nlo = 1.0\nhi = -1.0",
        );
        assert_eq!(places(&problems(&asym)), ["line 7, key 'saturation'"]);
    }
}
