//! The files a scenario reads: the scenario itself and edge-list CSVs,
//! confined to the scenario's folder, bounded in size and never quoted in
//! errors.

use std::path::{Path, PathBuf};

use super::{LoadOptions, MAX_AGENTS, MAX_EDGE_FILE_BYTES};
use crate::error::{Error, Result};
use crate::graph::Graph;

/// Longest line of an edge file, in bytes.
const MAX_EDGE_LINE: usize = 4096;

pub(super) fn file_error(path: &Path, why: impl Into<String>) -> Error {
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
pub(super) fn confine(path: &Path, base: Option<&Path>, opts: &LoadOptions) -> Result<PathBuf> {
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
    if climbs_out(path) && !opts.allow_outside {
        return Err(outside());
    }
    let root = std::fs::canonicalize(base)
        .map_err(|e| file_error(path, format!("cannot resolve the scenario's folder: {e}")))?;
    let full = resolve(&root.join(path))?;
    if !opts.allow_outside && !full.starts_with(&root) {
        return Err(outside());
    }
    Ok(full)
}

/// Whether a relative `path` climbs above its starting folder by its
/// `..` components alone (decided without touching the file system).
fn climbs_out(path: &Path) -> bool {
    let mut depth = 0usize;
    for c in path.components() {
        match c {
            std::path::Component::Normal(_) => depth += 1,
            std::path::Component::ParentDir => match depth.checked_sub(1) {
                Some(d) => depth = d,
                None => return true,
            },
            _ => {}
        }
    }
    false
}

/// Opens `path` for reading at most `cap + 1` bytes, refusing anything but a
/// regular file (a FIFO would block, a device never end) and files above
/// `cap`. `shown` is the path as the user gave it.
///
/// # Errors
/// [`Error::File`] naming `shown`.
pub(super) fn open_bounded(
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
pub(super) fn text_of(bytes: Vec<u8>, shown: &Path) -> Result<String> {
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

/// An edge `(i, j, w)` read from an edge file.
type FileEdge = (usize, usize, f64);

/// Parses one line of an edge file (`lineno` counts from 1) into `edges`:
/// blank and comment lines and a header on line 1 add nothing.
fn parse_edge_line(
    line: &[u8],
    lineno: usize,
    shown: &Path,
    edges: &mut Vec<FileEdge>,
) -> Result<()> {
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
    let ok_index = |x: f64| x >= 0.0 && x.fract() == 0.0 && x < MAX_AGENTS as f64;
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
}

/// An edge file read line by line, within the caps: the bytes of the line
/// being read, and counts of lines and bytes so far.
struct LineReader<R> {
    reader: R,
    shown: PathBuf,
    cap: u64,
    line: Vec<u8>,
    lineno: usize,
    total: u64,
}

impl<R: std::io::BufRead> LineReader<R> {
    /// The next whole line (without its newline, the last one possibly
    /// unterminated) and its number; `None` at the end. Refuses NUL bytes,
    /// a file above the cap and lines above [`MAX_EDGE_LINE`] as soon as
    /// they show.
    fn next_line(&mut self) -> Result<Option<(&[u8], usize)>> {
        self.line.clear();
        loop {
            let chunk = self
                .reader
                .fill_buf()
                .map_err(|e| file_error(&self.shown, format!("cannot read it: {e}")))?;
            if chunk.is_empty() {
                if self.line.is_empty() {
                    return Ok(None);
                }
                self.lineno += 1;
                return Ok(Some((&self.line, self.lineno)));
            }
            let end = chunk.iter().position(|&b| b == b'\n');
            let piece = &chunk[..end.unwrap_or(chunk.len())];
            if let Some(at) = piece.iter().position(|&b| b == 0) {
                return Err(file_error(
                    &self.shown,
                    format!(
                        "is not a text file (a NUL byte on line {}, at offset {})",
                        self.lineno + 1,
                        self.total + at as u64
                    ),
                ));
            }
            self.line.extend_from_slice(piece);
            let used = end.map_or(piece.len(), |e| e + 1);
            self.reader.consume(used);
            self.total += used as u64;
            self.check_caps()?;
            if end.is_some() {
                self.lineno += 1;
                return Ok(Some((&self.line, self.lineno)));
            }
        }
    }

    /// Refuses a file above the cap, or a line above [`MAX_EDGE_LINE`].
    fn check_caps(&self) -> Result<()> {
        if self.total > self.cap {
            return Err(file_error(
                &self.shown,
                format!(
                    "is larger than the cap of {} bytes for an edge file",
                    self.cap
                ),
            ));
        }
        if self.line.len() > MAX_EDGE_LINE {
            return Err(file_error(
                &self.shown,
                format!(
                    "line {} is longer than {MAX_EDGE_LINE} bytes",
                    self.lineno + 1
                ),
            ));
        }
        Ok(())
    }
}

/// Reads an edge-list CSV, line by line: bounded in size and line length,
/// refused as soon as a NUL byte or invalid UTF-8 shows, stoppable by an
/// interrupt. Its errors give line and cell numbers, never the file's text.
pub(super) fn read_csv_edges(
    path: &Path,
    shown: &Path,
    directed: bool,
    n: Option<usize>,
) -> Result<Graph> {
    let cap = edge_file_cap();
    let mut lines = LineReader {
        reader: std::io::BufReader::new(open_bounded(path, shown, cap, "an edge file")?),
        shown: shown.to_path_buf(),
        cap,
        line: Vec::new(),
        lineno: 0,
        total: 0,
    };
    let mut poll = crate::interrupt::Poll::new();
    let mut edges: Vec<FileEdge> = Vec::new();
    loop {
        poll.check("reading an edge file")?;
        let Some((line, lineno)) = lines.next_line()? else {
            break;
        };
        parse_edge_line(line, lineno, shown, &mut edges)?;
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
