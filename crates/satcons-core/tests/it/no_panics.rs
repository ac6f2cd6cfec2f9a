//! No input may panic the core: an audit of its source.
//!
//! The test reads every file under `src/`, drops comments, string and char
//! literals and `#[cfg(test)]` items, and lists each `.unwrap()`,
//! `.expect(`, `panic!`, `unreachable!`, `todo!`, `unimplemented!` and
//! `assert!`/`assert_eq!`/`assert_ne!` left (`debug_assert!` is not in
//! release builds and is not listed). Each must be on [`ALLOWED`], keyed by
//! file and trimmed line, with the reason it cannot fire on any input; a new
//! one fails the test until it is argued there or replaced by an error, and
//! an entry whose line is gone fails it too, so that the list stays the
//! code's.
//!
//! # Indexing
//!
//! Numeric kernels index everywhere, so indexing is argued here rather than
//! listed. Every index follows from a length fixed at construction:
//!
//! - `Graph` (`from_edges`, `from_adjacency`, the generators, and
//!   deserialisation, which goes through them): a CSR adjacency checked by
//!   `CsrMatrix::try_from_csr_data` (monotone offsets, column indices below
//!   `n`, sorted and unique per row) and `degrees` of length `n`.
//! - `Kernel::new` copies that CSR: `offsets` has `n + 1` entries, `cols`
//!   and `weights` `nnz`; `rows` reads `offsets[row0..=row0 + len]` for a
//!   chunk of an `out` whose length `filled` first checks to be `n`, and the
//!   gather is `y[j & mask]` into a power-of-two buffer, in bounds whatever
//!   `j`. Other lengths of `x` or `out` give NaN instead of a panic.
//! - `Saturation` (constructors and deserialisation both run `validate`):
//!   per-agent levels are non-empty and, for asymmetric bounds, of one
//!   length; `SingleIntegrator::new` and `DoubleIntegrator::new` check them
//!   against `n` (`check_agents`). `Levels::get` reads with `get`, so even
//!   an unchecked index gives NaN, and indices from callers go through
//!   `Saturation::check_agent` (`bounds`, `kinks`, `linear_region` return
//!   its error).
//! - `Schedule::new` (and its deserialisation) checks every edge against
//!   `n`, so the switching right-hand side's `x[i]`, `dx[j]` are in range.
//! - The integrator checks `x0` against the system's dimension and sizes
//!   every stage by it, so a model's right-hand side sees `x` and `dx` of
//!   length `dim`; `predict` checks `x0` the same way before reading it.
//! - `ode::monitor::Monitor` reads the order range with `get`, and its report
//!   has one entry per invariant, made with them.
//! - `sums` works over the common length of its inputs (`as_chunks`, zips).

use std::path::{Path, PathBuf};

/// `(file under src/, trimmed line, why it cannot fire on any input)`.
const ALLOWED: &[(&str, &str, &str)] = &[
    (
        "fuzzing.rs",
        "assert!(sol.t_final <= 5.0);",
        "a fuzz harness's property: panicking is how it reports a bug to the fuzzer; the library never calls it",
    ),
    (
        "kernel.rs",
        "assert!(y.len().is_power_of_two() && y.len() >= self.degrees.len());",
        "rows is private and only called from filled, whose y is its buffer of n.next_power_of_two() entries; the assert lets the compiler drop the bounds checks",
    ),
    (
        "schedule.rs",
        "Schedule::new(4, segs, true).expect(\"the paper's schedule is valid\")",
        "a constant schedule with no input (paper_section_6_2); its unit test builds it",
    ),
    (
        "schedule.rs",
        "Graph::from_edges(self.n, &edges, self.directed).expect(\"checked edges\")",
        "the edges come from a Schedule, whose constructor refused n = 0, endpoints out of range and self-loops; the BTreeSet of pairs ((min, max) when undirected, (i, j) when directed) has no duplicates, and the weight is 1",
    ),
    (
        "model/vector.rs",
        "crate::model::Topology::Switching(_) => unreachable!(\"built on a fixed graph\"),",
        "the scalar model is a private field that VectorIntegrator::new (the only constructor, which deserialisation goes through) builds with SingleIntegrator::fixed",
    ),
    (
        "model/vector.rs",
        "self.scalar.kernel().expect(\"built on a fixed graph\")",
        "as above: the scalar model is on a fixed graph, for which SingleIntegrator::kernel always answers (it makes the kernel if missing)",
    ),
];

const PATTERNS: &[&str] = &[
    ".unwrap()",
    ".expect(",
    "panic!",
    "unreachable!",
    "todo!",
    "unimplemented!",
    "assert!",
    "assert_eq!",
    "assert_ne!",
];

/// `text` with comments and the contents of string and char literals
/// replaced by spaces (newlines kept, so line numbers stay).
fn code_only(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < c.len() {
        let next = c.get(i + 1).copied();
        i = if c[i] == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                out.push(' ');
                i += 1;
            }
            i
        } else if c[i] == '/' && next == Some('*') {
            block_comment(&c, i, &mut out)
        } else if c[i] == 'r'
            && (next == Some('"') || next == Some('#'))
            && !ident(c.get(i.wrapping_sub(1)))
        {
            raw_string(&c, i, &mut out)
        } else if c[i] == '"' {
            string(&c, i, &mut out)
        } else if c[i] == '\'' {
            char_literal(&c, i, &mut out)
        } else {
            out.push(c[i]);
            i + 1
        };
    }
    out
}

/// A newline stays a newline; anything else becomes a space.
fn blank(ch: char) -> char {
    if ch == '\n' {
        '\n'
    } else {
        ' '
    }
}

/// Blanks the (nested) block comment opening at `c[i]`; returns the index
/// after it.
fn block_comment(c: &[char], mut i: usize, out: &mut String) -> usize {
    let mut depth = 0;
    while i < c.len() {
        if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            depth += 1;
            out.push_str("  ");
            i += 2;
        } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
            depth -= 1;
            out.push_str("  ");
            i += 2;
            if depth == 0 {
                break;
            }
        } else {
            out.push(blank(c[i]));
            i += 1;
        }
    }
    i
}

/// A raw string r#"..."# at `c[i]` (the `r`): finds the opening quote, then
/// the closing quote followed by as many hashes, and blanks what is between;
/// an `r` that opens none is copied. Returns the index after it.
fn raw_string(c: &[char], mut i: usize, out: &mut String) -> usize {
    let mut j = i + 1;
    let mut hashes = 0;
    while c.get(j) == Some(&'#') {
        hashes += 1;
        j += 1;
    }
    if c.get(j) != Some(&'"') {
        out.push(c[i]);
        return i + 1;
    }
    out.push('"');
    for _ in i + 1..=j {
        out.push(' ');
    }
    i = j + 1;
    while i < c.len() {
        if c[i] == '"' && (0..hashes).all(|h| c.get(i + 1 + h) == Some(&'#')) {
            out.push('"');
            for _ in 0..hashes {
                out.push(' ');
            }
            return i + 1 + hashes;
        }
        out.push(blank(c[i]));
        i += 1;
    }
    i
}

/// The string literal opening at `c[i]`, its contents blanked; returns the
/// index after it.
fn string(c: &[char], mut i: usize, out: &mut String) -> usize {
    out.push('"');
    i += 1;
    while i < c.len() && c[i] != '"' {
        if c[i] == '\\' {
            out.push(' ');
            i += 1;
        }
        if i < c.len() {
            out.push(blank(c[i]));
            i += 1;
        }
    }
    out.push('"');
    i + 1
}

/// A char literal ('x', '\n', '\u{..}') at `c[i]`, its contents blanked, or
/// the quote of a lifetime ('a) copied; returns the index after it.
fn char_literal(c: &[char], i: usize, out: &mut String) -> usize {
    let end = if c.get(i + 1) == Some(&'\\') {
        (i + 2..c.len().min(i + 12)).find(|&k| c[k] == '\'')
    } else if c.get(i + 2) == Some(&'\'') {
        Some(i + 2)
    } else {
        None
    };
    out.push('\'');
    match end {
        Some(e) => {
            for _ in i + 1..e {
                out.push(' ');
            }
            out.push('\'');
            e + 1
        }
        None => i + 1,
    }
}

fn ident(c: Option<&char>) -> bool {
    c.is_some_and(|c| c.is_alphanumeric() || *c == '_')
}

/// `code` (from [`code_only`]) with every item or statement that follows a
/// `#[cfg(test)]` blanked: up to its `;`, or through its braces.
fn without_test_items(code: &str) -> String {
    let mut c: Vec<char> = code.chars().collect();
    let marker: Vec<char> = "#[cfg(test)]".chars().collect();
    let mut i = 0;
    while i + marker.len() <= c.len() {
        if c[i..i + marker.len()] != marker[..] {
            i += 1;
            continue;
        }
        let mut j = i + marker.len();
        let mut depth = 0usize;
        while j < c.len() {
            match c[j] {
                '{' => depth += 1,
                '}' => {
                    depth = depth.saturating_sub(1);
                    if depth == 0 {
                        break;
                    }
                }
                ';' if depth == 0 => break,
                _ => {}
            }
            j += 1;
        }
        let end = j.min(c.len() - 1) + 1;
        for ch in &mut c[i..end] {
            if *ch != '\n' {
                *ch = ' ';
            }
        }
        i = j + 1;
    }
    c.into_iter().collect()
}

/// Every `(line number, trimmed original line)` of `text` that holds one of
/// [`PATTERNS`] in code outside `#[cfg(test)]`.
fn findings(text: &str) -> Vec<(usize, String)> {
    let code = without_test_items(&code_only(text));
    let mut found = Vec::new();
    for (k, (line, original)) in code.lines().zip(text.lines()).enumerate() {
        let hit = PATTERNS.iter().any(|p| {
            line.match_indices(p).any(|(at, _)| {
                // `assert!` but not `debug_assert!`; `.expect(` is exact.
                !p.starts_with("assert") || !ident(line[..at].chars().last().as_ref())
            })
        });
        if hit {
            found.push((k + 1, original.trim().to_string()));
        }
    }
    found
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("src is readable")
        .map(|e| e.expect("a directory entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// `(file under src/, line number, trimmed line)` for the whole core.
fn audit() -> Vec<(String, usize, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    assert!(files.len() > 10, "found only {files:?}");
    let mut all = Vec::new();
    for f in files {
        let name = f
            .strip_prefix(&src)
            .expect("under src")
            .to_string_lossy()
            .replace('\\', "/");
        let text = std::fs::read_to_string(&f).expect("readable source");
        for (line, code) in findings(&text) {
            all.push((name.clone(), line, code));
        }
    }
    all
}

#[test]
fn every_panic_site_in_the_core_is_argued() {
    let found = audit();
    let unargued: Vec<String> = found
        .iter()
        .filter(|(f, _, code)| !ALLOWED.iter().any(|(af, ac, _)| af == f && ac == code))
        .map(|(f, line, code)| format!("  src/{f}:{line}: {code}"))
        .collect();
    assert!(
        unargued.is_empty(),
        "these can panic; return an error instead, or add them to ALLOWED in \
         tests/it/no_panics.rs with the reason they cannot fire on any input:\n{}",
        unargued.join("\n")
    );
    let stale: Vec<String> = ALLOWED
        .iter()
        .filter(|(af, ac, _)| !found.iter().any(|(f, _, code)| af == f && ac == code))
        .map(|(f, code, _)| format!("  src/{f}: {code}"))
        .collect();
    assert!(
        stale.is_empty(),
        "ALLOWED lists lines that are gone; remove them:\n{}",
        stale.join("\n")
    );
}

#[test]
fn the_audit_sees_through_comments_strings_and_test_items() {
    let src = r##"
//! Docs may say .unwrap() freely.
fn a(x: Option<u8>) -> u8 {
    let s = "panic! in a string, and .expect( too";
    let r = r#"unreachable!() in a raw "string""#;
    let c = '"'; let l: &'static str = "x";
    /* a block comment with .unwrap() */
    x.unwrap()
}
fn b() { debug_assert!(true); assert!(1 > 0); }
#[cfg(test)]
fn helper() { None::<u8>.unwrap(); }
#[cfg(test)]
mod tests {
    fn t() { panic!("{}", '}'); }
}
fn c(v: &[u8]) -> u8 { v.first().copied().expect("non-empty") }
fn d() { let _ = "}"; todo!() }
"##;
    let got: Vec<usize> = findings(src).into_iter().map(|(line, _)| line).collect();
    assert_eq!(got, vec![8, 10, 17, 18], "{:?}", findings(src));
}
