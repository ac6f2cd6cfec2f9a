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
use crate::ode::{OdeSystem, Options, Setting};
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
        Error::NotApplicable(m) => m.clone(),
        e => e.to_string(),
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
/// Longest line of an edge file, in bytes.
const MAX_EDGE_LINE: usize = 4096;
/// Bytes of parsed TOML per byte of scenario text, an upper bound for
/// edge lists (the worst case: many small arrays), with room for one copy.
const PARSE_BYTES_PER_BYTE: usize = 128;

fn file_error(path: &Path, why: impl Into<String>) -> Error {
    Error::File {
        path: path.display().to_string(),
        why: why.into(),
    }
}

const OPT_IN: &str =
    "allow it with allow_outside=True, or --allow-outside-files on the command line";

/// Resolves `path`, named in a scenario whose folder is `base`, refusing
/// (unless `opts` allow it) absolute paths and paths that leave the folder,
/// also through symbolic links. Refusals are decided before the file is
/// touched where the path alone shows it, so that they tell nothing about
/// what lies outside.
///
/// # Errors
/// [`Error::File`] naming `path` as given.
fn confine(path: &Path, base: Option<&Path>, opts: &LoadOptions) -> Result<PathBuf> {
    let resolve = |p: &Path| {
        std::fs::canonicalize(p).map_err(|e| file_error(path, format!("cannot open it: {e}")))
    };
    if path.is_absolute() || path.has_root() {
        if !opts.allow_outside {
            return Err(file_error(
                path,
                format!("absolute paths are refused; a scenario may name only files inside its own folder ({OPT_IN})"),
            ));
        }
        return resolve(path);
    }
    let Some(base) = base else {
        if !opts.allow_outside {
            return Err(file_error(
                path,
                format!("a scenario given as text has no folder to read files from ({OPT_IN})"),
            ));
        }
        return resolve(path);
    };
    let base = if base.as_os_str().is_empty() {
        Path::new(".")
    } else {
        base
    };
    let outside = || {
        file_error(
            path,
            format!(
                "leaves the scenario's folder; a scenario may name only files inside it ({OPT_IN})"
            ),
        )
    };
    let mut depth = 0usize;
    for c in path.components() {
        match c {
            std::path::Component::Normal(_) => depth += 1,
            std::path::Component::ParentDir => match depth.checked_sub(1) {
                Some(d) => depth = d,
                None if opts.allow_outside => {}
                None => return Err(outside()),
            },
            _ => {}
        }
    }
    let root = std::fs::canonicalize(base)
        .map_err(|e| file_error(path, format!("cannot resolve the scenario's folder: {e}")))?;
    let full = resolve(&root.join(path))?;
    if !opts.allow_outside && !full.starts_with(&root) {
        return Err(outside());
    }
    Ok(full)
}

/// Opens `path` for reading at most `cap + 1` bytes, refusing anything but a
/// regular file (a FIFO would block, a device never end) and files above
/// `cap`. `shown` is the path as the user gave it.
///
/// # Errors
/// [`Error::File`] naming `shown`.
fn open_bounded(
    path: &Path,
    shown: &Path,
    cap: u64,
    kind: &str,
) -> Result<std::io::Take<std::fs::File>> {
    use std::io::Read;
    let not_regular = || {
        file_error(shown, "is not a regular file (a directory, device, FIFO or socket); only regular files are read")
    };
    let too_large = |len: u64| {
        file_error(
            shown,
            format!("is {len} bytes, above the cap of {cap} bytes for {kind}"),
        )
    };
    let meta =
        std::fs::metadata(path).map_err(|e| file_error(shown, format!("cannot open it: {e}")))?;
    if !meta.is_file() {
        return Err(not_regular());
    }
    if meta.len() > cap {
        return Err(too_large(meta.len()));
    }
    let file =
        std::fs::File::open(path).map_err(|e| file_error(shown, format!("cannot open it: {e}")))?;
    // The path may have been replaced between the two looks.
    let meta = file
        .metadata()
        .map_err(|e| file_error(shown, format!("cannot read it: {e}")))?;
    if !meta.is_file() {
        return Err(not_regular());
    }
    Ok(file.take(cap.saturating_add(1)))
}

/// `text` as UTF-8 without NUL bytes, or why it is not a text file (the
/// byte offset, never the content).
fn text_of(bytes: Vec<u8>, shown: &Path) -> Result<String> {
    if let Some(at) = bytes.iter().position(|&b| b == 0) {
        return Err(file_error(
            shown,
            format!("is not a text file (a NUL byte at offset {at})"),
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        file_error(
            shown,
            format!(
                "is not a text file (invalid UTF-8 at offset {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

/// The cap on an edge file: [`MAX_EDGE_FILE_BYTES`], or the memory budget
/// when that is smaller.
fn edge_file_cap() -> u64 {
    MAX_EDGE_FILE_BYTES.min(u64::try_from(crate::limits::budget()).unwrap_or(u64::MAX))
}

/// Reads an edge-list CSV, line by line: bounded in size and line length,
/// refused as soon as a NUL byte or invalid UTF-8 shows, stoppable by an
/// interrupt. Its errors give line and cell numbers, never the file's text.
fn read_csv_edges(path: &Path, shown: &Path, directed: bool, n: Option<usize>) -> Result<Graph> {
    use std::io::BufRead;
    let cap = edge_file_cap();
    let mut reader = std::io::BufReader::new(open_bounded(path, shown, cap, "an edge file")?);
    let mut poll = crate::interrupt::Poll::new();
    let mut edges: Vec<(usize, usize, f64)> = Vec::new();
    let mut line: Vec<u8> = Vec::new();
    let mut lineno = 0usize;
    let mut total = 0u64;
    let ok_index = |x: f64| x >= 0.0 && x.fract() == 0.0 && x < MAX_AGENTS as f64;
    let handle = |line: &[u8], lineno: usize, edges: &mut Vec<(usize, usize, f64)>| -> Result<()> {
        let Ok(text) = std::str::from_utf8(line) else {
            return Err(file_error(
                shown,
                format!("is not a text file (invalid UTF-8 on line {lineno})"),
            ));
        };
        let text = text.split('#').next().unwrap_or("").trim();
        if text.is_empty() {
            return Ok(());
        }
        let mut v = [0.0f64; 3];
        let mut cells = 0usize;
        for (c, cell) in text.split(',').enumerate() {
            let Ok(x) = cell.trim().parse::<f64>() else {
                if lineno == 1 {
                    return Ok(()); // a header
                }
                return Err(file_error(
                    shown,
                    format!(
                        "line {lineno}, cell {}: not a number (expected 'i,j' or 'i,j,w')",
                        c + 1
                    ),
                ));
            };
            if c < 3 {
                v[c] = x;
            }
            cells = c + 1;
        }
        if !(cells == 2 || cells == 3) || !ok_index(v[0]) || !ok_index(v[1]) {
            return Err(file_error(
                shown,
                format!("line {lineno}: expected 'i,j' or 'i,j,w' with integers 0 <= i, j < {MAX_AGENTS}, got {cells} cell(s)"),
            ));
        }
        if edges.len() == edges.capacity() {
            let more = edges.len().max(1024);
            crate::limits::try_reserve("graph.path (edges)", edges, more)?;
        }
        edges.push((
            v[0] as usize,
            v[1] as usize,
            if cells == 3 { v[2] } else { 1.0 },
        ));
        Ok(())
    };
    loop {
        poll.check("reading an edge file")?;
        let chunk = reader
            .fill_buf()
            .map_err(|e| file_error(shown, format!("cannot read it: {e}")))?;
        if chunk.is_empty() {
            if !line.is_empty() {
                lineno += 1;
                handle(&line, lineno, &mut edges)?;
            }
            break;
        }
        let end = chunk.iter().position(|&b| b == b'\n');
        let piece = &chunk[..end.unwrap_or(chunk.len())];
        if let Some(at) = piece.iter().position(|&b| b == 0) {
            return Err(file_error(
                shown,
                format!(
                    "is not a text file (a NUL byte on line {}, at offset {})",
                    lineno + 1,
                    total + at as u64
                ),
            ));
        }
        line.extend_from_slice(piece);
        let used = end.map_or(piece.len(), |e| e + 1);
        reader.consume(used);
        total += used as u64;
        if total > cap {
            return Err(file_error(
                shown,
                format!("is larger than the cap of {cap} bytes for an edge file"),
            ));
        }
        if line.len() > MAX_EDGE_LINE {
            return Err(file_error(
                shown,
                format!("line {} is longer than {MAX_EDGE_LINE} bytes", lineno + 1),
            ));
        }
        if end.is_some() {
            lineno += 1;
            handle(&line, lineno, &mut edges)?;
            line.clear();
        }
    }
    if let Some(n) = n {
        if n > MAX_AGENTS {
            return Err(file_error(
                shown,
                format!("n = {n} is above the limit of {MAX_AGENTS} agents"),
            ));
        }
    }
    let n = n.unwrap_or_else(|| edges.iter().map(|e| e.0.max(e.1) + 1).max().unwrap_or(0));
    if n == 0 {
        return Err(file_error(shown, "has no edges, and no 'n' is given"));
    }
    Graph::from_edges(n, &edges, directed)
}

/// A problem with the graph section: the key it is about and what.
struct GraphProblem {
    key: String,
    error: Error,
}

impl GraphProblem {
    fn new(key: &str, error: Error) -> Self {
        GraphProblem {
            key: format!("graph.{key}"),
            error,
        }
    }
    fn msg(key: &str, msg: impl Into<String>) -> Self {
        Self::new(key, Error::NotApplicable(msg.into()))
    }
}

/// Bytes a graph of `n` agents and `entries` directed edges takes while it
/// is built: the edge list (24 bytes an edge) and the CSR arrays (16 an
/// entry, 16 an agent).
fn graph_bytes(n: usize, entries: usize) -> usize {
    entries
        .saturating_mul(40)
        .saturating_add(n.saturating_mul(16))
}

/// Checks a generator's size against the memory budget before it runs.
fn check_generator_size(
    generator: &str,
    n: usize,
    p: Option<f64>,
    k: Option<usize>,
    d: Option<usize>,
) -> std::result::Result<(), GraphProblem> {
    let pairs = n.saturating_mul(n.saturating_sub(1));
    let (key, entries) = match generator {
        "complete" => ("n", pairs),
        "erdos_renyi" => {
            let p = p.filter(|p| p.is_finite()).unwrap_or(0.0).clamp(0.0, 1.0);
            ("p", (pairs as f64 * p).min(usize::MAX as f64) as usize)
        }
        "ring" | "watts_strogatz" => ("k", n.saturating_mul(k.unwrap_or(1)).saturating_mul(2)),
        "random_regular" => ("d", n.saturating_mul(d.unwrap_or(0))),
        _ => ("n", n.saturating_mul(2)),
    };
    let what = format!("graph.{key}");
    crate::limits::check(&what, graph_bytes(n, entries)).map_err(|e| GraphProblem::new(key, e))
}

/// The key a generator's error is about.
fn generator_key(e: &Error) -> &str {
    let named = match e {
        Error::BadParameter { name, .. } => *name,
        Error::MemoryBudget { what, .. } => what.as_str(),
        _ => "n",
    };
    ["n", "p", "k", "d", "beta", "seed"]
        .into_iter()
        .find(|k| named == *k || named.ends_with(&format!(".{k}")))
        .unwrap_or("n")
}

fn build_graph(
    spec: GraphSpec,
    base: Option<&Path>,
    opts: &LoadOptions,
) -> std::result::Result<Graph, GraphProblem> {
    let need = |v: Option<f64>, name: &str| {
        v.ok_or_else(|| GraphProblem::msg(name, format!("generator needs '{name}'")))
    };
    let needu = |v: Option<usize>, name: &str| {
        v.ok_or_else(|| GraphProblem::msg(name, format!("generator needs '{name}'")))
    };
    let too_many = |n: usize| {
        GraphProblem::msg(
            "n",
            format!("n = {n} is above the limit of {MAX_AGENTS} agents"),
        )
    };
    match spec {
        GraphSpec::Edges { n, directed, edges } => {
            if n > MAX_AGENTS {
                return Err(too_many(n));
            }
            let mut e = crate::limits::with_capacity("graph.edges", edges.len())
                .map_err(|e| GraphProblem::new("edges", e))?;
            e.extend(edges.into_iter().map(EdgeSpec::triple));
            crate::limits::check("graph.n", graph_bytes(n, e.len().saturating_mul(2)))
                .map_err(|e| GraphProblem::new("n", e))?;
            Graph::from_edges(n, &e, directed).map_err(|e| GraphProblem::new("edges", e))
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
                return Err(too_many(n));
            }
            check_generator_size(&generator, n, p, k, d)?;
            let g = match generator.as_str() {
                "complete" => Graph::complete(n),
                "path" => Graph::path(n),
                "ring" => Graph::ring(n, k.unwrap_or(1)),
                "star" => Graph::star(n),
                "erdos_renyi" => Graph::erdos_renyi(n, need(p, "p")?, seed),
                "random_regular" => Graph::random_regular(n, needu(d, "d")?, seed),
                "watts_strogatz" => {
                    Graph::watts_strogatz(n, needu(k, "k")?, need(beta, "beta")?, seed)
                }
                other => {
                    return Err(GraphProblem::msg(
                        "generator",
                        format!(
                            "unknown generator '{other}' (complete, path, ring, star, erdos_renyi, random_regular, watts_strogatz)"
                        ),
                    ))
                }
            };
            g.map_err(|e| {
                let key = generator_key(&e).to_string();
                GraphProblem::new(&key, e)
            })
        }
        GraphSpec::File { path, n, directed } => {
            let full = confine(&path, base, opts).map_err(|e| GraphProblem::new("path", e))?;
            read_csv_edges(&full, &path, directed, n).map_err(|e| GraphProblem::new("path", e))
        }
    }
}

fn initial_state(spec: InitialSpec, model: &Model) -> Result<Vec<f64>> {
    let dim = model.dim();
    let n = model.n();
    let bad = |msg: String| Error::NotApplicable(msg);
    match spec {
        InitialSpec::Explicit { values } => {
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
        InitialSpec::Uniform {
            lo,
            hi,
            seed,
            mean,
            weighted_mean,
            velocity_mean,
        } => {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(bad(format!(
                    "needs finite lo < hi, got lo = {lo}, hi = {hi}"
                )));
            }
            if mean.is_some() && weighted_mean.is_some() {
                return Err(bad("give mean or weighted_mean, not both".into()));
            }
            let mut d = Draw::new(seed);
            let mut x: Vec<f64> = crate::limits::with_capacity("initial", dim)?;
            x.extend((0..dim).map(|_| d.uniform_in(lo, hi)));
            // Shifts so that the (weighted) average is `target`; no weights
            // means equal ones, without allocating them.
            let shift = |v: &mut [f64], w: Option<&[f64]>, target: f64| {
                let c = match w {
                    Some(w) => {
                        v.iter().zip(w).map(|(a, b)| a * b).sum::<f64>() / w.iter().sum::<f64>()
                    }
                    None => v.iter().sum::<f64>() / v.len().max(1) as f64,
                };
                for a in v.iter_mut() {
                    *a += target - c;
                }
            };
            if let Some(m) = mean {
                shift(&mut x[..n], None, m);
            }
            if let Some(m) = weighted_mean {
                let Model::Single(s) = model else {
                    return Err(bad("weighted_mean applies to single integrators".into()));
                };
                let p = s
                    .invariant_weights()
                    .ok_or_else(|| bad("weighted_mean needs a strongly connected graph".into()))?;
                shift(&mut x, Some(p), m);
            }
            if let Some(m) = velocity_mean {
                if !matches!(model, Model::Double(_)) {
                    return Err(bad("velocity_mean applies to double integrators".into()));
                }
                shift(&mut x[n..], None, m);
            }
            Ok(x)
        }
    }
}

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
    /// As [`Scenario::load`]; [`Error::Interrupted`] when the caller's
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
    /// [`Error::Interrupted`] when the caller's interrupt check fires.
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
        let solver = solver_options(table, &mut probs);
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
            (Some((g, span)), None) => match build_graph(g, base, opts) {
                Ok(g) => Some(Topology::Fixed(g)),
                Err(GraphProblem {
                    error: e @ Error::Interrupted { .. },
                    ..
                }) => return Err(e),
                Err(p) => {
                    let leaf = p.key.trim_start_matches("graph.");
                    let at = key_span(table, "graph", leaf).unwrap_or(span);
                    probs.add(Some(at), &p.key, problem_text(&p.error));
                    None
                }
            },
            (None, Some((s, span))) if s.n > MAX_AGENTS => {
                probs.add(
                    key_span(table, "schedule", "n").or(Some(span)),
                    "schedule.n",
                    format!("n = {} is above the limit of {MAX_AGENTS} agents", s.n),
                );
                None
            }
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
                    probs.add(Some(span), "initial", problem_text(&e));
                    None
                }
            },
            _ => None,
        };
        if let Some(m) = &model {
            // The stored trajectory: one state per output time.
            let bytes = crate::limits::bytes::<f64>(output.n_points.saturating_mul(m.dim()));
            if let Err(e) = crate::limits::check("output.n_points", bytes) {
                probs.add(
                    key_span(table, "output", "n_points").or_else(|| span_of("output")),
                    "output.n_points",
                    format!(
                        "{} output times of {} states each: {e}",
                        output.n_points,
                        m.dim()
                    ),
                );
            }
        }
        let (Some(model), Some(x0), Some(t_span)) = (model, x0, t_span) else {
            return Err(probs.into_error());
        };
        let t_eval = if output.n_points >= 2 {
            let m = output.n_points - 1;
            let mut t = match crate::limits::with_capacity("output.n_points", output.n_points) {
                Ok(t) => t,
                Err(e) => {
                    probs.add(span_of("output"), "output.n_points", e);
                    return Err(probs.into_error());
                }
            };
            t.extend((0..=m).map(|k| {
                if k == m {
                    t_span.1
                } else {
                    t_span.0 + (t_span.1 - t_span.0) * k as f64 / m as f64
                }
            }));
            Some(t)
        } else {
            None
        };
        let Some(mut options) = solver else {
            return Err(probs.into_error());
        };
        options.output.t_eval = t_eval;
        if let Err(e) = options.validate(model.dim(), t_span.0, t_span.1) {
            let (key, at) = match &e {
                Error::BadOption { name: "t_eval", .. } => {
                    ("output.n_points".to_string(), span_of("output"))
                }
                Error::BadOption { name, .. } => (
                    format!("solver.{name}"),
                    key_span(table, "solver", name).or_else(|| span_of("solver")),
                ),
                _ => ("solver".to_string(), span_of("solver")),
            };
            probs.add(at, &key, e);
        }
        if let Err(e) = crate::ode::check_breakpoint_gap(&model, t_span.0, t_span.1) {
            probs.add(span_of("t_span"), "t_span", e);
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
}
