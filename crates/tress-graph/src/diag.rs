//! Located error messages: every problem of a graph names its file, and where known the
//! line/column, node id and input.

use std::fmt;

/// One located problem of a graph document.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// The file (or other origin name) the document came from; empty when unknown.
    pub origin: String,
    /// Id of the node concerned.
    pub node: Option<String>,
    /// Name of the input concerned.
    pub input: Option<String>,
    /// 1-based line in the JSON text, when known.
    pub line: Option<usize>,
    /// 1-based column in the JSON text, when known.
    pub column: Option<usize>,
    /// What is wrong, and where possible how to fix it.
    pub message: String,
}

impl Diagnostic {
    /// A problem of the document as a whole.
    pub fn global(message: impl Into<String>) -> Self {
        Diagnostic {
            origin: String::new(),
            node: None,
            input: None,
            line: None,
            column: None,
            message: message.into(),
        }
    }

    /// A problem of one node (and optionally one of its inputs).
    pub fn at(node: &str, input: Option<&str>, message: impl Into<String>) -> Self {
        Diagnostic {
            node: Some(node.to_string()),
            input: input.map(str::to_string),
            ..Diagnostic::global(message)
        }
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let origin = if self.origin.is_empty() {
            "<graph>"
        } else {
            &self.origin
        };
        write!(f, "{origin}")?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(col) = self.column {
                write!(f, ":{col}")?;
            }
        }
        write!(f, ": ")?;
        let node = self.node.as_deref().map(escape_controls);
        let input = self.input.as_deref().map(escape_controls);
        match (node, input) {
            (Some(n), Some(i)) => write!(f, "node '{n}', input '{i}': ")?,
            (Some(n), None) => write!(f, "node '{n}': ")?,
            (None, Some(i)) => write!(f, "'{i}': ")?,
            (None, None) => {}
        }
        write!(f, "{}", escape_controls(&self.message))
    }
}

/// Control characters (a newline, a bell, an escape sequence in a node id) written as `\n`,
/// `\u{7}`, so a message stays one line and cannot drive the terminal.
pub fn escape_controls(s: &str) -> std::borrow::Cow<'_, str> {
    if !s.chars().any(char::is_control) {
        return s.into();
    }
    s.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect::<String>()
        .into()
}

/// All problems of a document at once (validation never stops at the first).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl Diagnostics {
    /// Whether there is no problem.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Number of problems.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Adds a problem.
    pub fn push(&mut self, d: Diagnostic) {
        self.0.push(d);
    }

    /// Sets the origin of every diagnostic that has none (validation does not know the file).
    pub fn with_origin(mut self, origin: &str) -> Self {
        for d in &mut self.0 {
            if d.origin.is_empty() {
                d.origin = origin.to_string();
            }
        }
        self
    }

    /// Fills in line and column of node/input diagnostics that have none, by finding the
    /// node's `"id": "..."` (and then the input's key) in the JSON `text` it was loaded from.
    pub fn locate_in(mut self, text: &str) -> Self {
        for d in &mut self.0 {
            if d.line.is_some() {
                continue;
            }
            let Some(node) = &d.node else { continue };
            if let Some(pos) = find_location(text, node, d.input.as_deref()) {
                let (line, column) = line_col(text, pos);
                d.line = Some(line);
                d.column = Some(column);
            }
        }
        // File order reads best; problems of the whole document (no line) come last.
        self.0
            .sort_by_key(|d| (d.line.is_none(), d.line.unwrap_or(0), d.column.unwrap_or(0)));
        self
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{d}")?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}

impl From<Diagnostic> for Diagnostics {
    fn from(d: Diagnostic) -> Self {
        Diagnostics(vec![d])
    }
}

/// 1-based line and column (in characters) of byte offset `pos`.
fn line_col(text: &str, pos: usize) -> (usize, usize) {
    let before = &text[..pos];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, text[line_start..pos].chars().count() + 1)
}

/// Byte offset of the first `"key"` followed by `:` at or after `from`, before `until`.
fn find_key(text: &str, key: &str, from: usize, until: usize) -> Option<usize> {
    let pattern = format!("\"{key}\"");
    let mut start = from;
    while let Some(rel) = text[start..until].find(&pattern) {
        let at = start + rel;
        let after = text[at + pattern.len()..until].trim_start();
        if after.starts_with(':') {
            return Some(at);
        }
        start = at + pattern.len();
    }
    None
}

/// Where node `id` (and its input `input`) is written: the `"id"` key whose value is `id`,
/// then the input's key before the next node's `"id"`.
fn find_location(text: &str, id: &str, input: Option<&str>) -> Option<usize> {
    let mut from = 0;
    let quoted = serde_json::to_string(id).ok()?;
    let node_at = loop {
        let at = find_key(text, "id", from, text.len())?;
        let after = &text[at + 4..];
        let value = after.trim_start().strip_prefix(':')?.trim_start();
        if value.starts_with(&quoted) {
            break at;
        }
        from = at + 4;
    };
    let Some(input) = input else {
        return Some(node_at);
    };
    // The node's object ends somewhere before the next node's "id" key; inputs precede or
    // follow "id" within the object, so search from the object's opening brace.
    let obj_start = text[..node_at].rfind('{').unwrap_or(0);
    let next = find_key(text, "id", node_at + 4, text.len()).unwrap_or(text.len());
    let obj_end = text[..next]
        .rfind('{')
        .filter(|&e| e > node_at)
        .unwrap_or(next);
    find_key(text, input, obj_start, obj_end).or(Some(node_at))
}

/// Levenshtein distance between two short names.
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// The candidate nearest to `name`, when it is near enough to be a plausible typo.
pub(crate) fn nearest<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let lower = name.to_ascii_lowercase();
    let candidates: Vec<&'a str> = candidates.into_iter().collect();
    // A typed prefix ("mul" for "multiply") beats a short edit distance ("min").
    if lower.len() >= 2 {
        if let Some(c) = candidates
            .iter()
            .find(|c| c.starts_with(&lower) && **c != lower)
        {
            return Some(c);
        }
    }
    candidates
        .into_iter()
        .map(|c| (edit_distance(&lower, c), c))
        .filter(|&(d, c)| d <= (c.len().max(name.len()) / 2).max(2))
        .min_by_key(|&(d, _)| d)
        .map(|(_, c)| c)
}

/// `"; did you mean 'x'?"` or nothing.
pub(crate) fn suggestion<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    match nearest(name, candidates) {
        Some(c) => format!("; did you mean '{c}'?"),
        None => String::new(),
    }
}
