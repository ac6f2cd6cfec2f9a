//! Scenario tables read by serde alone, key by key, as
//! [`crate::ode::Options::from_settings`] reads the solver's settings: the
//! names, types and defaults are those of the serde types, not a second
//! list.
//!
//! A table is read whole first. When serde refuses it, every key is read
//! on its own (the table narrowed to that key and the keys naming its
//! variant, [`TAGS`]), and so on down, each list element on its own, so
//! that every wrong value is found, each at its own place. A key missing in
//! a narrowed read is the narrowing's doing and is not reported; one
//! missing from the table itself is. Lists serde reads as tuples
//! (`[i, j, law]`, `[t0, t1]`) are not narrowed; lists inside a tagged
//! table (which serde buffers before it reads them, so that their places
//! are lost) are narrowed only when some element passes alone.

use std::cell::RefCell;
use std::collections::{HashMap, HashSet};
use std::fmt;
use std::ops::Range;

use serde::de::value::StrDeserializer;
use serde::de::{self, DeserializeOwned, DeserializeSeed, IntoDeserializer, Visitor};
use serde::Deserialize;
use toml::de::{DeValue, ValueDeserializer};
use toml::Spanned;

/// A parsed value with its span.
pub(super) type Node<'i> = Spanned<DeValue<'i>>;

/// The keys that name a table's variant (`kind = "uniform"`, `law =
/// "sine"`, `generator = "ring"`): kept in every narrowed read, since
/// without them no other key can be read.
const TAGS: [&str; 3] = ["kind", "law", "generator"];

/// How deep below a section problems are looked for, one read a level:
/// deeper than any scenario's tables and lists go.
const MAX_DEPTH: usize = 16;

/// A node, by address.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct Id(usize);

fn id(n: &Node<'_>) -> Id {
    Id(std::ptr::from_ref(n) as usize)
}

/// What a narrowed table or list keeps.
#[derive(Debug, Clone, PartialEq)]
enum Keep {
    /// Its tags and this key.
    Key(String),
    /// Its tags only.
    Tags,
    /// This element.
    Index(usize),
}

/// One step of a path into a table.
#[derive(Debug, Clone, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

/// Why serde refused a value.
#[derive(Debug, Clone, PartialEq)]
enum Why {
    Missing(&'static str),
    UnknownKey(&'static [&'static str]),
    UnknownVariant {
        got: String,
        expected: &'static [&'static str],
    },
    Length {
        expected: String,
        got: usize,
    },
    Type {
        got: String,
        expected: String,
    },
    Other(String),
}

/// serde's error: why, and the path (outermost first) to the value.
#[derive(Debug)]
struct Fault {
    path: Vec<Step>,
    why: Why,
    /// Raised by reading a key itself (an unknown key), not its value.
    keyed: bool,
}

impl Fault {
    fn at(mut self, step: Step) -> Self {
        self.path.insert(0, step);
        self
    }
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.why)
    }
}

impl std::error::Error for Fault {}

impl de::Error for Fault {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Self::new(Why::Other(msg.to_string()))
    }
    fn missing_field(field: &'static str) -> Self {
        Self::new(Why::Missing(field))
    }
    fn unknown_field(_field: &str, expected: &'static [&'static str]) -> Self {
        Self::new(Why::UnknownKey(expected))
    }
    fn unknown_variant(variant: &str, expected: &'static [&'static str]) -> Self {
        Self::new(Why::UnknownVariant {
            got: variant.to_string(),
            expected,
        })
    }
    fn invalid_type(got: de::Unexpected<'_>, expected: &dyn de::Expected) -> Self {
        Self::new(Why::Type {
            got: got.to_string(),
            expected: expected.to_string(),
        })
    }
    fn invalid_value(got: de::Unexpected<'_>, expected: &dyn de::Expected) -> Self {
        Self::invalid_type(got, expected)
    }
    fn invalid_length(len: usize, expected: &dyn de::Expected) -> Self {
        Self::new(Why::Length {
            expected: expected.to_string(),
            got: len,
        })
    }
}

impl Fault {
    fn new(why: Why) -> Self {
        Fault {
            path: Vec::new(),
            why,
            keyed: false,
        }
    }
}

/// One read: the narrowing it follows, and the lists serde took as tuples
/// or as lists of any length.
struct Reading<'v> {
    keep: &'v HashMap<Id, Keep>,
    tuples: RefCell<HashSet<Id>>,
    lists: RefCell<HashSet<Id>>,
}

/// A node as serde reads it, narrowed as the reading says.
struct Walk<'a, 'i> {
    node: &'a Node<'i>,
    r: &'a Reading<'a>,
}

impl<'de> de::Deserializer<'de> for Walk<'_, '_> {
    type Error = Fault;

    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Fault> {
        match self.node.get_ref() {
            DeValue::Table(t) => {
                let keep = self.r.keep.get(&id(self.node));
                let entries = t
                    .iter()
                    .map(|(k, v)| (k.get_ref().as_ref(), v))
                    .filter(|(k, _)| match keep {
                        Some(Keep::Key(only)) => k == only || TAGS.contains(k),
                        Some(Keep::Tags) => TAGS.contains(k),
                        _ => true,
                    })
                    .collect();
                v.visit_map(Entries {
                    entries,
                    at: 0,
                    r: self.r,
                })
            }
            DeValue::Array(a) => {
                let keep = self.r.keep.get(&id(self.node));
                let items = a
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| !matches!(keep, Some(Keep::Index(only)) if only != i))
                    .collect();
                v.visit_seq(Items {
                    items,
                    at: 0,
                    r: self.r,
                })
            }
            _ => scalar(self.node, v),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Fault> {
        v.visit_some(self)
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        v: V,
    ) -> Result<V::Value, Fault> {
        v.visit_newtype_struct(self)
    }

    fn deserialize_seq<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Fault> {
        self.r.lists.borrow_mut().insert(id(self.node));
        self.deserialize_any(v)
    }

    fn deserialize_tuple<V: Visitor<'de>>(self, _len: usize, v: V) -> Result<V::Value, Fault> {
        self.r.tuples.borrow_mut().insert(id(self.node));
        self.deserialize_any(v)
    }

    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        len: usize,
        v: V,
    ) -> Result<V::Value, Fault> {
        self.deserialize_tuple(len, v)
    }

    /// A choice among names (`model = "single"`) is a string.
    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, Fault> {
        match self.node.get_ref() {
            DeValue::String(s) => v.visit_enum(s.to_string().into_deserializer()),
            _ => self.deserialize_any(v),
        }
    }

    fn deserialize_ignored_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Fault> {
        v.visit_unit()
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf unit unit_struct map struct identifier
    }
}

/// A number, string, boolean or date, as TOML reads it.
fn scalar<'de, V: Visitor<'de>>(node: &Node<'_>, v: V) -> Result<V::Value, Fault> {
    let value = toml::Value::deserialize(ValueDeserializer::from(node.clone()))
        .map_err(|e| Fault::new(Why::Other(e.message().trim().to_string())))?;
    match value {
        toml::Value::Integer(i) => v.visit_i64(i),
        toml::Value::Float(x) => v.visit_f64(x),
        toml::Value::Boolean(b) => v.visit_bool(b),
        toml::Value::String(s) => v.visit_string(s),
        other => v.visit_string(other.to_string()),
    }
}

/// A table's entries as serde's map.
struct Entries<'a, 'i> {
    entries: Vec<(&'a str, &'a Node<'i>)>,
    at: usize,
    r: &'a Reading<'a>,
}

impl<'de> de::MapAccess<'de> for Entries<'_, '_> {
    type Error = Fault;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, Fault> {
        let Some(&(k, _)) = self.entries.get(self.at) else {
            return Ok(None);
        };
        seed.deserialize(StrDeserializer::<Fault>::new(k))
            .map(Some)
            .map_err(|e| {
                let keyed = e.path.is_empty();
                let mut e = e.at(Step::Key(k.to_string()));
                e.keyed = keyed;
                e
            })
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, Fault> {
        let Some(&(k, node)) = self.entries.get(self.at) else {
            return Err(Fault::new(Why::Other("a value without its key".into())));
        };
        self.at += 1;
        seed.deserialize(Walk { node, r: self.r })
            .map_err(|e| e.at(Step::Key(k.to_string())))
    }
}

/// A list's elements (with their indices in the file) as serde's sequence.
struct Items<'a, 'i> {
    items: Vec<(usize, &'a Node<'i>)>,
    at: usize,
    r: &'a Reading<'a>,
}

impl<'de> de::SeqAccess<'de> for Items<'_, '_> {
    type Error = Fault;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, Fault> {
        let Some(&(i, node)) = self.items.get(self.at) else {
            return Ok(None);
        };
        self.at += 1;
        seed.deserialize(Walk { node, r: self.r })
            .map(Some)
            .map_err(|e| e.at(Step::Index(i)))
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.items.len() - self.at)
    }
}

/// A problem found, at its place inside the table read.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Found {
    /// The dotted path below the table (`lo[1]`, `segments[0].duration`;
    /// empty for the table itself).
    pub(super) path: String,
    /// Where in the file.
    pub(super) span: Range<usize>,
    /// What is wrong, in words.
    pub(super) message: String,
}

/// Reads `T` from `root`, the value of the key `name` (at `at`): the
/// value, or every problem found, each at its place.
pub(super) fn read<T: DeserializeOwned>(
    root: &Node<'_>,
    name: &str,
    at: &Range<usize>,
) -> Result<T, Vec<Found>> {
    let keep = HashMap::new();
    let (value, _) = attempt::<T>(root, &keep);
    match value {
        Ok(t) => Ok(t),
        Err(_) => {
            let ctx = Context { root, at, name };
            let mut found = ctx.collect::<T>(&keep, root, 0);
            found.dedup();
            if found.is_empty() {
                found.push(Found {
                    path: String::new(),
                    span: at.clone(),
                    message: "could not be read".into(),
                });
            }
            Err(found)
        }
    }
}

/// The lists serde read as tuples, and as lists of any length.
#[derive(Default)]
struct Seen {
    tuples: HashSet<Id>,
    lists: HashSet<Id>,
}

/// What serde makes of `root` narrowed by `keep`, and how it read lists.
fn attempt<T: DeserializeOwned>(
    root: &Node<'_>,
    keep: &HashMap<Id, Keep>,
) -> (Result<T, Fault>, Seen) {
    let r = Reading {
        keep,
        tuples: RefCell::default(),
        lists: RefCell::default(),
    };
    let value = T::deserialize(Walk { node: root, r: &r });
    let seen = Seen {
        tuples: r.tuples.into_inner(),
        lists: r.lists.into_inner(),
    };
    (value, seen)
}

/// The table a search runs in.
struct Context<'a, 'i> {
    root: &'a Node<'i>,
    at: &'a Range<usize>,
    name: &'a str,
}

/// A fault at its node: the path walked, the node, and where to report it.
struct Placed<'a, 'i> {
    path: Vec<Step>,
    node: &'a Node<'i>,
    /// The table or list holding `node`.
    parent: Option<&'a Node<'i>>,
    /// The name of the value read, for a fault about it as a whole.
    name: &'a str,
    /// Whether the last step was to the key or element the fault is
    /// about (not a table the fault was lost in).
    exact: bool,
    span: Range<usize>,
    why: Why,
}

impl<'a, 'i> Context<'a, 'i> {
    /// Every problem of `n` (a node of the table, the path to it kept by
    /// `keep`).
    fn collect<T: DeserializeOwned>(
        &self,
        keep: &HashMap<Id, Keep>,
        n: &'a Node<'i>,
        depth: usize,
    ) -> Vec<Found> {
        let (value, seen) = attempt::<T>(self.root, keep);
        let Err(fault) = value else {
            return Vec::new();
        };
        let placed = self.place(fault, keep);
        if Self::artifact(&placed, keep) {
            return Vec::new();
        }
        // A key or variant that is not known, found below `n`, is all there
        // is to say; so is anything below the deepest a scenario nests.
        let unknown = matches!(placed.why, Why::UnknownKey(_) | Why::UnknownVariant { .. });
        if (unknown && std::ptr::eq(placed.node, n) && !placed.path.is_empty() && placed.exact)
            || depth >= MAX_DEPTH
        {
            return vec![self.found_in::<T>(&placed)];
        }
        let below = match n.get_ref() {
            DeValue::Table(t) => {
                if let Some(tag) = self.tag_problem::<T>(keep, n, t) {
                    return vec![tag];
                }
                let mut found: Vec<Found> = t
                    .iter()
                    .filter(|(k, _)| !TAGS.contains(&k.get_ref().as_ref()))
                    .flat_map(|(k, v)| {
                        let k = k.get_ref().to_string();
                        self.collect::<T>(&narrowed(keep, n, Keep::Key(k)), v, depth + 1)
                    })
                    .collect();
                if matches!(placed.why, Why::Missing(_)) && std::ptr::eq(placed.node, n) {
                    found.push(self.found_in::<T>(&placed));
                }
                found
            }
            DeValue::Array(a) if !seen.tuples.contains(&id(n)) => {
                let each: Vec<Vec<Found>> = a
                    .iter()
                    .enumerate()
                    .map(|(i, v)| {
                        self.collect::<T>(&narrowed(keep, n, Keep::Index(i)), v, depth + 1)
                    })
                    .collect();
                let failing = each.iter().filter(|f| !f.is_empty()).count();
                let list = seen.lists.contains(&id(n));
                if list || failing < each.len() {
                    each.into_iter().flatten().collect()
                } else {
                    Vec::new()
                }
            }
            // A tuple is not narrowed; the fault is looked for inside the
            // element it lies in.
            DeValue::Array(_) => match self.next_on_path(&placed, n) {
                Some(c) => self.collect::<T>(keep, c, depth + 1),
                None => Vec::new(),
            },
            _ => Vec::new(),
        };
        if below.is_empty() {
            vec![self.found_in::<T>(&placed)]
        } else {
            below
        }
    }

    /// The child of `n` that the path of `p` goes through.
    fn next_on_path(&self, p: &Placed<'a, 'i>, n: &Node<'_>) -> Option<&'a Node<'i>> {
        let mut at = self.root;
        for step in &p.path {
            let (next, _) = child(at, step)?;
            if std::ptr::eq(at, n) {
                return Some(next);
            }
            at = next;
        }
        None
    }

    /// The problem of a table's tags read alone (an unknown variant hides
    /// the other keys: what they should be is not known).
    fn tag_problem<T: DeserializeOwned>(
        &self,
        keep: &HashMap<Id, Keep>,
        n: &'a Node<'i>,
        t: &toml::de::DeTable<'_>,
    ) -> Option<Found> {
        if !t.iter().any(|(k, _)| TAGS.contains(&k.get_ref().as_ref())) {
            return None;
        }
        let tags_only = narrowed(keep, n, Keep::Tags);
        let fault = attempt::<T>(self.root, &tags_only).0.err()?;
        let placed = self.place(fault, &tags_only);
        (!Self::artifact(&placed, &tags_only)).then(|| self.found(&placed))
    }

    /// The node a fault is about: down its path, then (when serde lost
    /// the path inside a tagged table) down what the narrowing kept.
    fn place(&self, fault: Fault, keep: &HashMap<Id, Keep>) -> Placed<'a, 'i> {
        let mut p = Placed {
            path: Vec::new(),
            node: self.root,
            parent: None,
            name: self.name,
            exact: false,
            span: self.at.clone(),
            why: fault.why,
        };
        // Down the path as far as it goes.
        let walked = fault.path.iter().all(|step| p.step(step));
        p.exact = fault.keyed && walked;
        if let Why::UnknownVariant { got, .. } = &p.why {
            let tag = TAGS.iter().find(|t| {
                child(p.node, &Step::Key(t.to_string()))
                    .is_some_and(|(v, _)| v.get_ref().as_str() == Some(got.as_str()))
            });
            if let Some(t) = tag {
                p.step(&Step::Key(t.to_string()));
            }
            return p;
        }
        if matches!(p.why, Why::Missing(_)) {
            return p;
        }
        while let Some(k) = keep.get(&id(p.node)) {
            let step = match k {
                Keep::Key(k) => Step::Key(k.clone()),
                Keep::Index(i) => Step::Index(*i),
                Keep::Tags => break,
            };
            if !p.step(&step) {
                break;
            }
            p.exact = true;
        }
        p
    }

    /// Whether a fault comes from the narrowing, not the file: a key
    /// missing from a narrowed table, a length of a narrowed list.
    fn artifact(p: &Placed<'_, '_>, keep: &HashMap<Id, Keep>) -> bool {
        matches!(
            (&p.why, keep.get(&id(p.node))),
            (Why::Missing(_), Some(Keep::Key(_) | Keep::Tags))
                | (Why::Length { .. }, Some(Keep::Index(_)))
        )
    }

    /// [`Context::found`], a missing tag of the table with its choices.
    fn found_in<T: DeserializeOwned>(&self, p: &Placed<'_, '_>) -> Found {
        let mut f = self.found(p);
        if let Why::Missing(tag) = p.why {
            if let Some(choices) = self.choices::<T>(p.node, tag) {
                f.message = format!("missing key '{tag}' (one of {})", names(choices, true));
            }
        }
        f
    }

    /// The values serde takes for the tag `tag` of the table read, when
    /// `n` is that table: what it names when told a value it does not
    /// know, the table's other tags kept.
    fn choices<T: DeserializeOwned>(
        &self,
        n: &Node<'_>,
        tag: &str,
    ) -> Option<&'static [&'static str]> {
        if !std::ptr::eq(n, self.root) || !TAGS.contains(&tag) {
            return None;
        }
        let mut t = toml::Table::new();
        for k in TAGS {
            if let Some((v, _)) = child(n, &Step::Key(k.to_string())) {
                t.insert(
                    k.to_string(),
                    toml::Value::String(v.get_ref().as_str()?.to_string()),
                );
            }
        }
        t.insert(tag.to_string(), toml::Value::String(String::new()));
        let text = t.to_string();
        let doc = toml::de::DeTable::parse(&text).ok()?;
        let doc = Spanned::new(doc.span(), DeValue::Table(doc.into_inner()));
        match attempt::<T>(&doc, &HashMap::new()).0 {
            Err(Fault {
                why: Why::UnknownVariant { expected, .. },
                ..
            }) => Some(expected),
            _ => None,
        }
    }

    fn found(&self, p: &Placed<'_, '_>) -> Found {
        Found {
            path: dotted(&p.path),
            span: p.span.clone(),
            message: message(p),
        }
    }
}

impl<'a, 'i> Placed<'a, 'i> {
    /// Moves to the child at `step`; `false` when there is none.
    fn step(&mut self, step: &Step) -> bool {
        let Some((node, key_span)) = child(self.node, step) else {
            return false;
        };
        self.path.push(step.clone());
        self.parent = Some(self.node);
        self.node = node;
        // Tables are reported at their key (their header), values at
        // themselves.
        self.span = match node.get_ref() {
            DeValue::Table(_) => key_span.unwrap_or_else(|| node.span()),
            _ => node.span(),
        };
        true
    }
}

/// The child of `n` at `step`, with the span of its key.
fn child<'a, 'i>(n: &'a Node<'i>, step: &Step) -> Option<(&'a Node<'i>, Option<Range<usize>>)> {
    match (n.get_ref(), step) {
        (DeValue::Table(t), Step::Key(k)) => t
            .iter()
            .find(|(key, _)| key.get_ref().as_ref() == k)
            .map(|(key, v)| (v, Some(key.span()))),
        (DeValue::Array(a), Step::Index(i)) => a.get(*i).map(|v| (v, None)),
        _ => None,
    }
}

/// `keep` with `n` narrowed to `k`.
fn narrowed(keep: &HashMap<Id, Keep>, n: &Node<'_>, k: Keep) -> HashMap<Id, Keep> {
    let mut out = keep.clone();
    out.insert(id(n), k);
    out
}

/// A path as written: `segments[0].edges[1][2]`.
fn dotted(path: &[Step]) -> String {
    let mut out = String::new();
    for s in path {
        match s {
            Step::Key(k) if out.is_empty() => out.push_str(k),
            Step::Key(k) => {
                out.push('.');
                out.push_str(k);
            }
            Step::Index(i) => out.push_str(&format!("[{i}]")),
        }
    }
    out
}

/// The tag of a table and its value, for "required by kind = ...": the
/// innermost tag it has.
fn tag_of(n: &Node<'_>) -> Option<(&'static str, String)> {
    TAGS.iter().rev().find_map(|t| {
        let (v, _) = child(n, &Step::Key(t.to_string()))?;
        Some((*t, v.get_ref().as_str()?.to_string()))
    })
}

/// What a value is, for messages: its type, and an array's length.
pub(super) fn shape(v: &Node<'_>) -> String {
    match v.get_ref().as_array() {
        Some(xs) => format!("an array of {} entries", xs.len()),
        None => a(v.get_ref().type_str()),
    }
}

/// `what` with its article: "an integer", "a string".
pub(super) fn a(what: &str) -> String {
    match what.chars().next() {
        Some('a' | 'e' | 'i' | 'o' | 'u') => format!("an {what}"),
        _ => format!("a {what}"),
    }
}

/// A list of names as a message shows it.
fn names(xs: &[&str], quoted: bool) -> String {
    xs.iter()
        .map(|x| {
            if quoted {
                format!("\"{x}\"")
            } else {
                x.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// What serde expected, in plain words.
fn expected(e: &str) -> String {
    match e {
        "f64" | "f32" => "a number".into(),
        "usize" | "u64" | "u32" | "u16" | "u8" => "a non-negative integer".into(),
        "i64" | "i32" => "an integer".into(),
        "a boolean" => "true or false".into(),
        e if e.starts_with("internally tagged enum ") || e.starts_with("struct ") => {
            "a table".into()
        }
        e => e.into(),
    }
}

/// A fault in words.
fn message(p: &Placed<'_, '_>) -> String {
    let tags = |n: &Node<'_>| -> Vec<&'static str> {
        TAGS.iter()
            .copied()
            .filter(|t| child(n, &Step::Key(t.to_string())).is_some())
            .collect()
    };
    match &p.why {
        Why::Missing(key) if TAGS.contains(key) => format!("missing key '{key}'"),
        Why::Missing(key) => match tag_of(p.node) {
            Some((t, v)) => format!("missing key '{key}' (required by {t} = \"{v}\")"),
            None if p.path.is_empty() => format!("missing key '{key}'"),
            None => format!("missing key '{key}' (required in {})", dotted(&p.path)),
        },
        Why::UnknownKey(fields) => {
            let mut all = p.parent.map(tags).unwrap_or_default();
            all.extend(fields.iter().copied());
            match (all.len(), fields.is_empty()) {
                (1, true) => format!("unknown key (expected {} only)", all[0]),
                _ => format!("unknown key (expected one of {})", names(&all, false)),
            }
        }
        Why::UnknownVariant { got, expected } => {
            let what = match p.path.last() {
                Some(Step::Key(k)) => k.as_str(),
                _ => p.name,
            };
            format!(
                "'{got}' is not a known {what} (expected one of {})",
                names(expected, true)
            )
        }
        Why::Length { .. } if in_edges(&p.path) => format!(
            "expected an edge [i, j, law] with a weight law such as {LAW_FORMS}, got {}",
            shape(p.node)
        ),
        Why::Length {
            expected: e,
            got: 1,
        } => format!("expected {e}, got 1 entry"),
        Why::Length { expected: e, got } => format!("expected {e}, got {got} entries"),
        Why::Type { expected: e, .. } if e == "internally tagged enum WeightLaw" => {
            law_advice(p.node)
        }
        Why::Type { got, expected: e } => {
            format!("expected {}, got {got}", expected(e))
        }
        // serde's words when no variant of `Levels` (a number or a list of
        // numbers) fits.
        Why::Other(m) if m == "data did not match any variant of untagged enum Levels" => {
            match p.path.last() {
                Some(Step::Index(_)) => format!("expected a number, got {}", shape(p.node)),
                _ => format!(
                    "expected a number (for every agent) or a list of numbers (one per agent), got {}",
                    shape(p.node)
                ),
            }
        }
        // An `expecting` of ours (an edge), completed with what is there.
        Why::Other(m) if m.starts_with("expected ") => format!("{m}, got {}", shape(p.node)),
        Why::Other(m) => m.clone(),
    }
}

/// What to write for a weight law.
const LAW_FORMS: &str = "{ law = \"const\", a = 1.5 } or { law = \"sine\", offset = 2.0, amplitude = 1.0 } (a sine also takes omega = 1.0 and phase = 0.0)";
/// What to write for a weight law varying in time.
const SINE_FORM: &str =
    "{ law = \"sine\", offset = 2.0, amplitude = 1.0 } (omega = 1.0 and phase = 0.0 optional)";

/// Whether `path` ends at an element of a list of edges.
fn in_edges(path: &[Step]) -> bool {
    matches!(path, [.., Step::Key(k), Step::Index(_)] if k == "edges")
}

/// What to write instead of `v` where a weight law belongs: a plain
/// number is told how to write it as a constant law.
fn law_advice(v: &Node<'_>) -> String {
    let plain = match v.get_ref() {
        DeValue::Integer(i) => Some(i.as_str()),
        DeValue::Float(x) => Some(x.as_str()),
        _ => None,
    };
    match plain {
        Some(w) => format!(
            "a plain number is not a weight law: write {{ law = \"const\", a = {w} }} for a constant weight, or a law varying in time such as {SINE_FORM}"
        ),
        None => format!("expected a weight law such as {LAW_FORMS}, got {}", shape(v)),
    }
}
