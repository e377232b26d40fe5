//! Vehicle file → [`VehicleSpec`], with errors as spanned miette diagnostics
//! that name the file, line/column and field.
//!
//! Pure: the caller reads the file and passes its text and name.

// The error carries the source text for rendering; it is returned once per load.
#![allow(clippy::result_large_err)]

use super::ron_paths::{self, Entry};
use super::spec::VehicleSpec;
use super::validate::{validate, Issue};
use crate::diag::excerpt::Excerpt;
use miette::{Diagnostic, SourceSpan};
use ron::error::Error as RonError;

/// One physical problem, pointing at its field.
#[derive(Debug, thiserror::Error, Diagnostic)]
#[error("{file}:{line}:{col}: `{field}`: {message}")]
#[diagnostic(code(emsc::vehicle::invalid))]
pub struct Problem {
    pub file: String,
    pub line: usize,
    pub col: usize,
    pub field: String,
    pub message: String,
    #[source_code]
    pub src: Excerpt,
    #[label("{message}")]
    pub span: SourceSpan,
}

#[derive(Debug, thiserror::Error, Diagnostic)]
pub enum LoadError {
    /// Malformed RON or a field that does not fit the schema (missing, unknown, wrong type).
    #[error("{file}:{line}:{col}: {}{message}", field.as_ref().map(|f| format!("`{f}`: ")).unwrap_or_default())]
    #[diagnostic(code(emsc::vehicle::syntax))]
    Parse {
        file: String,
        line: usize,
        col: usize,
        /// Field path when known, e.g. `engine.fuel`.
        field: Option<String>,
        message: String,
        #[source_code]
        src: Excerpt,
        #[label("{label}")]
        span: SourceSpan,
        label: String,
        #[help]
        help: Option<String>,
    },
    /// Parsed, but physically inconsistent. The first problem is the main
    /// diagnostic; the others are related.
    #[error("{}", first)]
    #[diagnostic(code(emsc::vehicle::invalid))]
    Invalid {
        first: Box<Problem>,
        #[source_code]
        src: Excerpt,
        #[label("{}", first.message)]
        span: SourceSpan,
        #[related]
        others: Vec<Problem>,
    },
}

impl LoadError {
    /// The field paths the error names (first one first).
    pub fn fields(&self) -> Vec<String> {
        match self {
            LoadError::Parse { field, .. } => field.iter().cloned().collect(),
            LoadError::Invalid { first, others, .. } => std::iter::once(first.field.clone())
                .chain(others.iter().map(|p| p.field.clone()))
                .collect(),
        }
    }
}

/// Parse and validate a vehicle file. `file` names it in diagnostics.
pub fn parse(file: &str, src: &str) -> Result<VehicleSpec, LoadError> {
    let opts = ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let entries = ron_paths::scan(src);
    let spec: VehicleSpec = opts.from_str(src).map_err(|e| parse_error(file, src, &entries, e))?;
    let issues = validate(&spec);
    if issues.is_empty() {
        Ok(spec)
    } else {
        Err(invalid(file, src, &entries, issues))
    }
}

/// The part of `src` the report shows: around `span`, long lines cut.
/// The values of a valid file that are possible but unusual
/// (`plausible.rs`), each as `file:line:col: `field`: message`.
pub fn warnings(file: &str, src: &str, spec: &VehicleSpec) -> Vec<String> {
    let entries = ron_paths::scan(src);
    let starts = Excerpt::line_starts(src);
    super::plausible::check(spec)
        .1
        .into_iter()
        .map(|i| {
            let p = problem(file, src, &starts, &entries, i);
            format!("{}:{}:{}: `{}`: {}", p.file, p.line, p.col, p.field, p.message)
        })
        .collect()
}

fn named(file: &str, src: &str, starts: &[usize], span: SourceSpan) -> Excerpt {
    let a = span.offset().min(src.len());
    Excerpt::around(file, src, starts, a..(a + span.len()).min(src.len()))
}

/// Byte offset of a 1-based line/column (ron counts columns in bytes).
fn offset_of(src: &str, line: usize, col: usize) -> usize {
    let mut off = 0;
    for (i, l) in src.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            let mut o = (off + col.saturating_sub(1)).min(off + l.len()).min(src.len());
            // A position inside a multi-byte character (truncated text) goes to its start.
            while !src.is_char_boundary(o) {
                o -= 1;
            }
            return o;
        }
        off += l.len();
    }
    src.len()
}

fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let mut o = offset.min(src.len());
    while !src.is_char_boundary(o) {
        o -= 1;
    }
    let before = &src[..o];
    let line = before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map(|i| i + 1).unwrap_or(0) + 1;
    (line, col)
}

/// A label's span; a very long value (a table on one line) is marked by its
/// start only, so that the report's excerpt can show it.
fn span(r: &std::ops::Range<usize>) -> SourceSpan {
    let r = Excerpt::clip(r.clone());
    (r.start, (r.end - r.start).max(1)).into()
}

fn child(parent: Option<&Entry>, name: &str) -> String {
    match parent {
        Some(p) if !p.path.is_empty() => format!("{}.{name}", p.path),
        _ => name.to_string(),
    }
}

pub(super) fn parse_error(file: &str, src: &str, entries: &[Entry], e: ron::error::SpannedError) -> LoadError {
    let off = offset_of(src, e.position.line, e.position.col);
    let inner = ron_paths::innermost(entries, off);
    let (field, message, label, help, sp) = match &e.code {
        RonError::NoSuchStructField { expected, found, .. } => {
            // The innermost entry whose value holds the position is the struct the field is in,
            // unless the scanner recorded the unknown field itself.
            let parent = entries
                .iter()
                .filter(|x| {
                    x.value.start <= off
                        && off <= x.value.end
                        && !x.path.ends_with(&format!(".{found}"))
                        && x.path != *found
                })
                .max_by_key(|x| x.path.len());
            let path = child(parent, found);
            let sp = ron_paths::find(entries, &path)
                .map(|x| span(&x.key))
                .unwrap_or_else(|| (off.saturating_sub(found.len()), found.len().max(1)).into());
            (
                Some(path),
                format!("unknown field `{found}`"),
                "unknown field".to_string(),
                Some(format!("expected one of: {}", expected.join(", "))),
                sp,
            )
        }
        RonError::MissingStructField { field, .. } => {
            let path = child(inner, field);
            let sp = inner
                .map(|x| span(&x.key))
                .unwrap_or_else(|| (off.min(src.len().saturating_sub(1)), 1).into());
            (
                Some(path),
                format!("missing field `{field}`"),
                format!("this needs a `{field}` field"),
                Some(format!("add `{field}: ...` (docs/vehicle.md lists every field)")),
                sp,
            )
        }
        other => {
            let sp = inner
                .filter(|x| x.value.start <= off && off < x.value.end.max(x.value.start + 1))
                .map(|x| span(&x.value))
                .unwrap_or_else(|| (off.min(src.len().saturating_sub(1)), 1).into());
            let help = match other {
                RonError::NoSuchEnumVariant { expected, .. } => {
                    Some(format!("expected one of: {}", expected.join(", ")))
                }
                RonError::DuplicateStructField { .. } => Some("remove one of the two".to_string()),
                _ => None,
            };
            (
                inner.map(|x| x.path.clone()).filter(|p| !p.is_empty()),
                other.to_string(),
                other.to_string(),
                help,
                sp,
            )
        }
    };
    let (line, col) = line_col(src, sp.offset());
    LoadError::Parse {
        file: file.to_string(),
        line,
        col,
        field,
        message,
        src: named(file, src, &Excerpt::line_starts(src), sp),
        span: sp,
        label,
        help,
    }
}

fn problem(file: &str, src: &str, starts: &[usize], entries: &[Entry], i: Issue) -> Problem {
    // Point at the field; if the exact path is not written out (a default), at its nearest parent.
    let mut p = i.path.as_str();
    let sp = loop {
        if let Some(e) = ron_paths::find(entries, p) {
            break span(&e.value);
        }
        match p.rfind(['.', '[']) {
            Some(k) => p = &p[..k],
            None => break (0, 1).into(),
        }
    };
    let (line, col) = line_col(src, sp.offset());
    Problem {
        file: file.to_string(),
        line,
        col,
        field: i.path,
        message: i.message,
        src: named(file, src, starts, sp),
        span: sp,
    }
}

pub(super) fn invalid(file: &str, src: &str, entries: &[Entry], issues: Vec<Issue>) -> LoadError {
    let starts = Excerpt::line_starts(src);
    let mut ps = issues.into_iter().map(|i| problem(file, src, &starts, entries, i));
    let first = ps.next().expect("at least one issue");
    LoadError::Invalid {
        span: first.span,
        src: named(file, src, &starts, first.span),
        first: Box::new(first),
        others: ps.collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets() {
        let s = "ab\ncde\nf";
        assert_eq!(offset_of(s, 2, 2), 4);
        assert_eq!(line_col(s, 4), (2, 2));
        assert_eq!(line_col(s, 0), (1, 1));
        assert_eq!(offset_of(s, 9, 1), s.len());
    }
}
