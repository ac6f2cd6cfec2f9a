//! Key-by-key checks of a parsed scenario file, located by the parser's
//! spans.
//!
//! Each section is described by the keys it takes ([`Key`]); a tagged
//! section (`kind = ...`, `law = ...`) by the keys of each of its variants
//! ([`Tagged`]). Every key's value is checked on its own, so every problem
//! in a file is found and each is reported at the span of the key, array
//! element or table it is about. Nothing here reads serde's messages: they
//! are shown to the user as they are, never searched.
//!
//! The key lists mirror the serde types they check ([`GraphSpec`],
//! [`InitialSpec`], [`OutputSpec`], [`crate::saturation::Saturation`],
//! [`crate::schedule::ScheduleData`], [`crate::schedule::Segment`],
//! [`crate::schedule::WeightLaw`]); the section is deserialised whole once
//! its keys pass, and the tests in `mod.rs` check every variant's keys
//! against serde.
//!
//! [`GraphSpec`]: super::GraphSpec
//! [`InitialSpec`]: super::InitialSpec
//! [`OutputSpec`]: super::OutputSpec

use std::ops::Range;

use serde::de::{Deserialize, DeserializeOwned};
use toml::de::{DeTable, DeValue, ValueDeserializer};
use toml::Spanned;

use super::{ModelKind, Problems};

/// A parsed value with its span.
pub(super) type Node<'i> = Spanned<DeValue<'i>>;

/// Checks one value: `at` is the span of its key (where problems about the
/// value as a whole go), `path` its dotted key as printed. Reports every
/// problem found; `true` when there is none.
type Check = fn(&Node<'_>, &Range<usize>, &str, &mut Problems<'_>) -> bool;

/// A key a table takes.
pub(super) struct Key {
    /// The key.
    pub(super) name: &'static str,
    /// Whether the table must have it.
    required: bool,
    /// How its value is checked.
    check: Check,
}

/// A required key.
const fn req(name: &'static str, check: Check) -> Key {
    Key {
        name,
        required: true,
        check,
    }
}

/// An optional key.
const fn opt(name: &'static str, check: Check) -> Key {
    Key {
        name,
        required: false,
        check,
    }
}

/// A table whose keys depend on the string under `tag`.
pub(super) struct Tagged {
    /// The key naming the variant.
    tag: &'static str,
    /// Each variant's name and the keys it takes besides the tag.
    variants: &'static [(&'static str, &'static [Key])],
}

/// The top level of a scenario file. All optional here: the required ones
/// are reported by the caller, without a line.
pub(super) const TOP: &[Key] = &[
    opt("name", typed::<String>),
    opt("description", typed::<String>),
    opt("model", typed::<ModelKind>),
    opt("dim", dim),
    opt("t_span", typed::<[f64; 2]>),
    opt("graph", |v, at, p, probs| tagged(v, at, p, &GRAPH, probs)),
    opt("schedule", |v, at, p, probs| {
        table(v, at, p, SCHEDULE, probs)
    }),
    opt("saturation", |v, at, p, probs| {
        tagged(v, at, p, &SATURATION, probs)
    }),
    opt("initial", |v, at, p, probs| {
        tagged(v, at, p, &INITIAL, probs)
    }),
    // Checked setting by setting by `Options::from_settings`.
    opt("solver", |_, _, _, _| true),
    opt("output", |v, at, p, probs| table(v, at, p, OUTPUT, probs)),
];

/// `[graph]`, as [`super::GraphSpec`].
pub(super) const GRAPH: Tagged = Tagged {
    tag: "kind",
    variants: &[
        (
            "edges",
            &[
                req("n", typed::<usize>),
                opt("directed", typed::<bool>),
                req("edges", graph_edges),
            ],
        ),
        (
            "generator",
            &[
                req("generator", typed::<String>),
                req("n", typed::<usize>),
                opt("p", typed::<f64>),
                opt("k", typed::<usize>),
                opt("d", typed::<usize>),
                opt("seed", typed::<u64>),
            ],
        ),
        (
            "file",
            &[
                req("path", typed::<std::path::PathBuf>),
                opt("n", typed::<usize>),
                opt("directed", typed::<bool>),
            ],
        ),
    ],
};

/// `[initial]`, as [`super::InitialSpec`].
pub(super) const INITIAL: Tagged = Tagged {
    tag: "kind",
    variants: &[
        ("explicit", &[req("values", numbers)]),
        (
            "uniform",
            &[
                req("lo", typed::<f64>),
                req("hi", typed::<f64>),
                opt("seed", typed::<u64>),
                opt("mean", typed::<f64>),
                opt("weighted_mean", typed::<f64>),
                opt("velocity_mean", typed::<f64>),
            ],
        ),
    ],
};

/// `[saturation]`, as [`crate::saturation::Saturation`].
pub(super) const SATURATION: Tagged = Tagged {
    tag: "kind",
    variants: &[
        ("identity", &[]),
        ("symmetric", &[req("levels", levels)]),
        ("asymmetric", &[req("lo", levels), req("hi", levels)]),
        ("smooth", &[req("levels", levels)]),
        ("radial", &[req("levels", levels)]),
    ],
};

/// `[output]`, as [`super::OutputSpec`] (every key has a default).
pub(super) const OUTPUT: &[Key] = &[
    opt("n_points", typed::<usize>),
    opt("format", typed::<String>),
    opt("plot", typed::<bool>),
    opt("title", typed::<String>),
];

/// `[schedule]`, as [`crate::schedule::ScheduleData`].
pub(super) const SCHEDULE: &[Key] = &[
    req("n", typed::<usize>),
    req("segments", |v, at, p, probs| {
        each(
            v,
            at,
            p,
            "a list of [[schedule.segments]] tables",
            probs,
            |e, p, probs| table(e, &e.span(), p, SEGMENT, probs),
        )
    }),
    opt("periodic", typed::<bool>),
    opt("directed", typed::<bool>),
];

/// One `[[schedule.segments]]` entry, as [`crate::schedule::Segment`].
pub(super) const SEGMENT: &[Key] = &[
    req("duration", typed::<f64>),
    req("edges", |v, at, p, probs| {
        each(
            v,
            at,
            p,
            "a list of edges [i, j, law]",
            probs,
            schedule_edge,
        )
    }),
];

/// A weight law, as [`crate::schedule::WeightLaw`].
pub(super) const WEIGHT_LAW: Tagged = Tagged {
    tag: "law",
    variants: &[
        ("const", &[req("a", typed::<f64>)]),
        (
            "sine",
            &[
                req("offset", typed::<f64>),
                req("amplitude", typed::<f64>),
                opt("omega", typed::<f64>),
                opt("phase", typed::<f64>),
            ],
        ),
    ],
};

/// What to write for a weight law.
pub(super) const LAW_FORMS: &str = "{ law = \"const\", a = 1.5 } or { law = \"sine\", offset = 2.0, amplitude = 1.0 } (a sine also takes omega = 1.0 and phase = 0.0)";
/// What to write for a weight law varying in time.
const SINE_FORM: &str =
    "{ law = \"sine\", offset = 2.0, amplitude = 1.0 } (omega = 1.0 and phase = 0.0 optional)";

/// Checks `v` by deserialising it as a `T` on its own, reporting serde's
/// message at the value.
fn typed<T: DeserializeOwned>(
    v: &Node<'_>,
    _at: &Range<usize>,
    path: &str,
    probs: &mut Problems<'_>,
) -> bool {
    match T::deserialize(ValueDeserializer::from(v.clone())) {
        Ok(_) => true,
        Err(e) => {
            probs.add(Some(v.span()), path, e.message().trim());
            false
        }
    }
}

/// The dotted key of `key` inside the table at `path`.
fn join(path: &str, key: &str) -> String {
    format!("{path}.{key}")
}

/// The names of `keys`, for messages.
fn names(keys: &[Key]) -> String {
    keys.iter().map(|k| k.name).collect::<Vec<_>>().join(", ")
}

/// Checks the top level of a file: each known key's value, and unknown
/// keys at their line. Returns the keys whose values passed.
pub(super) fn top(t: &DeTable<'_>, probs: &mut Problems<'_>) -> Vec<&'static str> {
    let mut good = Vec::new();
    for (k, v) in t.iter() {
        let name = k.get_ref().as_ref();
        match TOP.iter().find(|key| key.name == name) {
            Some(key) if (key.check)(v, &k.span(), name, probs) => good.push(key.name),
            Some(_) => {}
            None => {
                let msg = format!("unknown key (expected one of {})", names(TOP));
                probs.add(Some(k.span()), name, msg);
            }
        }
    }
    good
}

/// Checks a table against the keys it takes: each key's value, unknown
/// keys (at their own line) and missing required ones (at `at`, the
/// table's key or, for an array element, the table itself).
pub(super) fn table(
    v: &Node<'_>,
    at: &Range<usize>,
    path: &str,
    keys: &[Key],
    probs: &mut Problems<'_>,
) -> bool {
    let Some(t) = v.get_ref().as_table() else {
        probs.add(
            Some(at.clone()),
            path,
            format!("must be a table, got {}", shape(v)),
        );
        return false;
    };
    let needs = format!("required in {path}");
    entries(t, at, path, keys, None, &needs, probs)
}

/// [`table`] for a table already known to be one, with the tag `skip`
/// (checked by [`tagged`]) allowed besides `keys`; `needs` says why a
/// missing key is required.
fn entries(
    t: &DeTable<'_>,
    at: &Range<usize>,
    path: &str,
    keys: &[Key],
    skip: Option<&str>,
    needs: &str,
    probs: &mut Problems<'_>,
) -> bool {
    let mut ok = true;
    for (k, v) in t.iter() {
        let name = k.get_ref().as_ref();
        if skip == Some(name) {
            continue;
        }
        match keys.iter().find(|key| key.name == name) {
            Some(key) => ok &= (key.check)(v, &k.span(), &join(path, name), probs),
            None => {
                let expected = match skip {
                    Some(tag) if keys.is_empty() => format!("{tag} only"),
                    Some(tag) => format!("one of {tag}, {}", names(keys)),
                    None => format!("one of {}", names(keys)),
                };
                probs.add(
                    Some(k.span()),
                    &join(path, name),
                    format!("unknown key (expected {expected})"),
                );
                ok = false;
            }
        }
    }
    for key in keys.iter().filter(|k| k.required) {
        if !t.iter().any(|(k, _)| k.get_ref().as_ref() == key.name) {
            let msg = format!("missing key '{}' ({needs})", key.name);
            probs.add(Some(at.clone()), path, msg);
            ok = false;
        }
    }
    ok
}

/// Checks a tagged table: reads the tag first, then checks the keys the
/// variant it names takes (an unknown variant hides the other keys: what
/// they should be is not known).
pub(super) fn tagged(
    v: &Node<'_>,
    at: &Range<usize>,
    path: &str,
    spec: &Tagged,
    probs: &mut Problems<'_>,
) -> bool {
    let Some(t) = v.get_ref().as_table() else {
        probs.add(
            Some(at.clone()),
            path,
            format!("must be a table, got {}", shape(v)),
        );
        return false;
    };
    let variants = spec
        .variants
        .iter()
        .map(|(name, _)| format!("\"{name}\""))
        .collect::<Vec<_>>()
        .join(", ");
    let Some((k, tag)) = t.iter().find(|(k, _)| k.get_ref().as_ref() == spec.tag) else {
        let msg = format!("missing key '{}' (one of {variants})", spec.tag);
        probs.add(Some(at.clone()), path, msg);
        return false;
    };
    let chosen = tag
        .get_ref()
        .as_str()
        .and_then(|s| spec.variants.iter().find(|(name, _)| *name == s));
    let Some((variant, keys)) = chosen else {
        let got = match tag.get_ref().as_str() {
            Some(s) => format!("'{s}'"),
            None => a(tag.get_ref().type_str()),
        };
        let msg = format!(
            "{got} is not a known {} (expected one of {variants})",
            spec.tag
        );
        probs.add(Some(k.span()), &join(path, spec.tag), msg);
        return false;
    };
    let needs = format!("required by {} = \"{variant}\"", spec.tag);
    entries(t, at, path, keys, Some(spec.tag), &needs, probs)
}

/// Checks that `v` is an array (else says it should be `what`) and checks
/// each element with `check`, under `path[k]`.
fn each(
    v: &Node<'_>,
    at: &Range<usize>,
    path: &str,
    what: &str,
    probs: &mut Problems<'_>,
    check: impl Fn(&Node<'_>, &str, &mut Problems<'_>) -> bool,
) -> bool {
    let Some(xs) = v.get_ref().as_array() else {
        probs.add(
            Some(at.clone()),
            path,
            format!("expected {what}, got {}", shape(v)),
        );
        return false;
    };
    let mut ok = true;
    for (k, x) in xs.iter().enumerate() {
        ok &= check(x, &format!("{path}[{k}]"), probs);
    }
    ok
}

/// A number, checked as an `f64` at its own span.
fn number(v: &Node<'_>, path: &str, probs: &mut Problems<'_>) -> bool {
    typed::<f64>(v, &v.span(), path, probs)
}

/// A list of numbers, each checked at its own span.
fn numbers(v: &Node<'_>, at: &Range<usize>, path: &str, probs: &mut Problems<'_>) -> bool {
    each(v, at, path, "a list of numbers", probs, number)
}

/// Saturation levels or bounds: one number for every agent, or a list of
/// one per agent.
fn levels(v: &Node<'_>, at: &Range<usize>, path: &str, probs: &mut Problems<'_>) -> bool {
    match v.get_ref() {
        DeValue::Array(_) => numbers(v, at, path, probs),
        DeValue::Integer(_) | DeValue::Float(_) => number(v, path, probs),
        other => {
            let msg = format!(
                "expected a number (for every agent) or a list of numbers (one per agent), got {}",
                a(other.type_str())
            );
            probs.add(Some(v.span()), path, msg);
            false
        }
    }
}

/// The top-level `dim`: a positive integer (0 is refused here too, in the
/// same words, rather than later as a model problem).
fn dim(v: &Node<'_>, at: &Range<usize>, path: &str, probs: &mut Problems<'_>) -> bool {
    let got = match i64::deserialize(ValueDeserializer::from(v.clone())) {
        Ok(d) if d > 0 => return typed::<usize>(v, at, path, probs),
        Ok(d) => d.to_string(),
        Err(_) => shape(v),
    };
    let msg = format!("dim must be a positive integer (the components of each agent), got {got}");
    probs.add(Some(v.span()), path, msg);
    false
}

/// The `edges` of `[graph] kind = "edges"`: `[i, j]` or `[i, j, w]` each.
fn graph_edges(v: &Node<'_>, at: &Range<usize>, path: &str, probs: &mut Problems<'_>) -> bool {
    each(
        v,
        at,
        path,
        "a list of edges [i, j] or [i, j, w]",
        probs,
        |e, path, probs| {
            let Some(xs) = e
                .get_ref()
                .as_array()
                .filter(|xs| (2..=3).contains(&xs.len()))
            else {
                let msg = format!("expected an edge [i, j] or [i, j, w], got {}", shape(e));
                probs.add(Some(e.span()), path, msg);
                return false;
            };
            let mut ok = true;
            for (k, x) in xs.iter().enumerate() {
                let at = format!("{path}[{k}]");
                ok &= if k < 2 {
                    typed::<usize>(x, &x.span(), &at, probs)
                } else {
                    number(x, &at, probs)
                };
            }
            ok
        },
    )
}

/// One edge of a schedule segment: `[i, j, law]`.
fn schedule_edge(e: &Node<'_>, path: &str, probs: &mut Problems<'_>) -> bool {
    let Some(xs) = e.get_ref().as_array().filter(|xs| xs.len() == 3) else {
        let msg = format!(
            "expected an edge [i, j, law] with a weight law such as {LAW_FORMS}, got {}",
            shape(e)
        );
        probs.add(Some(e.span()), path, msg);
        return false;
    };
    let mut ok = true;
    for (k, x) in xs.iter().take(2).enumerate() {
        ok &= typed::<usize>(x, &x.span(), &format!("{path}[{k}]"), probs);
    }
    if let Some(law) = xs.get(2) {
        ok &= weight_law(law, &format!("{path}[2]"), probs);
    }
    ok
}

/// A weight law: an inline table tagged by `law`. A plain number is told
/// how to write it as a constant law.
fn weight_law(v: &Node<'_>, path: &str, probs: &mut Problems<'_>) -> bool {
    let plain = match v.get_ref() {
        DeValue::Integer(i) => Some(i.as_str()),
        DeValue::Float(x) => Some(x.as_str()),
        DeValue::Table(_) => return tagged(v, &v.span(), path, &WEIGHT_LAW, probs),
        _ => None,
    };
    let msg = match plain {
        Some(w) => format!(
            "a plain number is not a weight law: write {{ law = \"const\", a = {w} }} for a constant weight, or a law varying in time such as {SINE_FORM}"
        ),
        None => format!(
            "expected a weight law such as {LAW_FORMS}, got {}",
            shape(v)
        ),
    };
    probs.add(Some(v.span()), path, msg);
    false
}

/// What a value is, for messages: its type, and an array's length.
fn shape(v: &Node<'_>) -> String {
    match v.get_ref().as_array() {
        Some(xs) => format!("an array of {} entries", xs.len()),
        None => a(v.get_ref().type_str()),
    }
}

/// `what` with its article: "an integer", "a string".
fn a(what: &str) -> String {
    match what.chars().next() {
        Some('a' | 'e' | 'i' | 'o' | 'u') => format!("an {what}"),
        _ => format!("a {what}"),
    }
}
