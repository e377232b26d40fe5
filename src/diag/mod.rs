//! Diagnostics as data (code, severity, message, labelled spans, help), kept
//! apart from their rendering. The checker collects every finding in a
//! [`Sink`]; `render` turns them into miette reports for the terminal, and
//! `to_json` into machine-readable records.

pub mod code;
pub mod excerpt;

pub use code::Code;
use serde::Serialize;

/// A byte range in one source file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

impl Span {
    pub fn new(start: usize, end: usize) -> Span {
        Span {
            start,
            end: end.max(start),
        }
    }
    pub fn join(self, o: Span) -> Span {
        Span::new(self.start.min(o.start), self.end.max(o.end))
    }
    pub fn len(self) -> usize {
        self.end - self.start
    }
    pub fn is_empty(self) -> bool {
        self.end == self.start
    }
}

impl From<Span> for miette::SourceSpan {
    fn from(s: Span) -> Self {
        (s.start, s.len()).into()
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Error,
    Warning,
}

/// Which file a span points into: the strategy or the vehicle file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SourceKind {
    #[default]
    Strategy,
    Vehicle,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    pub span: Span,
    pub text: String,
    pub primary: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    /// `EMS001` … (see [`code`]).
    pub code: Code,
    pub severity: Severity,
    pub message: String,
    pub source: SourceKind,
    pub labels: Vec<Label>,
    pub help: Option<String>,
}

impl Diagnostic {
    pub fn new(code: Code, severity: Severity, message: impl Into<String>) -> Self {
        Diagnostic {
            code,
            severity,
            message: message.into(),
            source: SourceKind::Strategy,
            labels: Vec::new(),
            help: None,
        }
    }
    pub fn error(code: Code, message: impl Into<String>) -> Self {
        Self::new(code, Severity::Error, message)
    }
    pub fn warning(code: Code, message: impl Into<String>) -> Self {
        Self::new(code, Severity::Warning, message)
    }
    pub fn label(mut self, span: Span, text: impl Into<String>) -> Self {
        let primary = self.labels.is_empty();
        self.labels.push(Label {
            span,
            text: text.into(),
            primary,
        });
        self
    }
    pub fn help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
    pub fn in_vehicle(mut self) -> Self {
        self.source = SourceKind::Vehicle;
        self
    }
    /// Start of the primary label, for sorting and line/column.
    pub fn primary_span(&self) -> Span {
        self.labels.first().map(|l| l.span).unwrap_or_default()
    }
}

/// Collects every diagnostic of one compile.
#[derive(Debug, Default, Clone)]
pub struct Sink {
    pub diags: Vec<Diagnostic>,
}

impl Sink {
    pub fn push(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }
    pub fn has_errors(&self) -> bool {
        self.diags.iter().any(|d| d.severity == Severity::Error)
    }
    pub fn error_count(&self) -> usize {
        self.diags.iter().filter(|d| d.severity == Severity::Error).count()
    }
    pub fn warning_count(&self) -> usize {
        self.diags.iter().filter(|d| d.severity == Severity::Warning).count()
    }
    /// Stable order: by file, then position, then code.
    pub fn sorted(&self) -> Vec<Diagnostic> {
        let mut v = self.diags.clone();
        v.sort_by(|a, b| {
            (a.source, a.primary_span().start, a.code, &a.message).cmp(&(
                b.source,
                b.primary_span().start,
                b.code,
                &b.message,
            ))
        });
        v.dedup();
        v
    }
}

/// A named source text, for rendering and line/column computation.
/// Its text is read-only once made, so that the line index stays valid.
#[derive(Clone, Debug)]
pub struct SourceFile {
    pub name: String,
    pub text: String,
    /// Byte offsets of the line starts, made on first use.
    line_starts: std::sync::OnceLock<Vec<usize>>,
}

impl SourceFile {
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Self {
        SourceFile {
            name: name.into(),
            text: text.into(),
            line_starts: std::sync::OnceLock::new(),
        }
    }
    /// Where each line starts (`[0, …]`).
    pub fn line_starts(&self) -> &[usize] {
        self.line_starts
            .get_or_init(|| excerpt::Excerpt::line_starts(&self.text))
    }
    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        if !self.text.is_char_boundary(offset) {
            return (1, 1);
        }
        let starts = self.line_starts();
        let l = starts.partition_point(|&s| s <= offset).saturating_sub(1);
        let col = self.text[starts[l]..offset].chars().count() + 1;
        (l + 1, col)
    }
    /// Byte offset of a 1-based line/column (as reported by ron), clamped.
    pub fn offset_of(&self, line: usize, col: usize) -> usize {
        let mut off = 0;
        for (i, l) in self.text.split_inclusive('\n').enumerate() {
            if i + 1 == line {
                let c = l
                    .char_indices()
                    .nth(col.saturating_sub(1))
                    .map(|(b, _)| b)
                    .unwrap_or(l.len());
                return off + c;
            }
            off += l.len();
        }
        self.text.len()
    }
}

/// The miette view of one diagnostic.
#[derive(Debug)]
pub struct Report {
    diag: Diagnostic,
    src: excerpt::Excerpt,
    url: String,
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.diag.message)
    }
}

impl std::error::Error for Report {}

impl miette::Diagnostic for Report {
    fn code<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        Some(Box::new(format!("ems::{}", self.diag.code)))
    }
    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.diag.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
        })
    }
    fn help<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        self.diag
            .help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn std::fmt::Display>)
    }
    fn url<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        if self.url.is_empty() {
            None
        } else {
            Some(Box::new(&self.url))
        }
    }
    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        if self.diag.labels.is_empty() {
            None
        } else {
            Some(&self.src)
        }
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        // A label the excerpt does not show (another part of a very long
        // file or line) is left out rather than failing the render.
        let shown = self.diag.labels.iter().filter_map(|l| {
            let full = l.span.start..l.span.end;
            let r = if self.src.contains(&full) {
                full
            } else {
                excerpt::Excerpt::clip(full)
            };
            self.src.contains(&r).then_some((l, r))
        });
        Some(Box::new(shown.map(move |(l, r)| {
            let s = Span::new(r.start, r.end);
            if l.primary {
                miette::LabeledSpan::new_primary_with_span(Some(l.text.clone()), s)
            } else {
                miette::LabeledSpan::new_with_span(Some(l.text.clone()), s)
            }
        })))
    }
}

/// Pair a diagnostic with the file it points into.
pub fn report(d: &Diagnostic, strategy: &SourceFile, vehicle: Option<&SourceFile>) -> Report {
    let file = match (d.source, vehicle) {
        (SourceKind::Vehicle, Some(v)) => v,
        _ => strategy,
    };
    let len = file.text.len();
    let mut spans: Vec<std::ops::Range<usize>> = d
        .labels
        .iter()
        .filter(|l| l.primary)
        .chain(d.labels.iter().filter(|l| !l.primary))
        .map(|l| l.span.start.min(len)..l.span.end.min(len))
        .collect();
    spans.truncate(16);
    Report {
        diag: d.clone(),
        src: excerpt::Excerpt::new(&file.name, &file.text, file.line_starts(), &spans),
        url: String::new(),
    }
}

/// Render to text without colour at a fixed width (used by snapshots and `--format text` when not a tty).
pub fn render_plain(d: &Diagnostic, strategy: &SourceFile, vehicle: Option<&SourceFile>, width: usize) -> String {
    let r = report(d, strategy, vehicle);
    let mut out = String::new();
    let handler =
        miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor()).with_width(width);
    if handler.render_report(&mut out, &r).is_err() {
        out = format!("{}: {}\n", d.code, d.message);
    }
    out
}

/// One finding as JSON (`emsc check --format json`).
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct JsonFinding {
    pub code: String,
    pub name: String,
    pub severity: Severity,
    pub file: String,
    pub line: usize,
    pub column: usize,
    pub message: String,
    pub help: Option<String>,
}

pub fn to_json(d: &Diagnostic, strategy: &SourceFile, vehicle: Option<&SourceFile>, name: &str) -> JsonFinding {
    let file = match (d.source, vehicle) {
        (SourceKind::Vehicle, Some(v)) => v,
        _ => strategy,
    };
    let (line, column) = file.line_col(d.primary_span().start);
    JsonFinding {
        code: d.code.to_string(),
        name: name.to_string(),
        severity: d.severity,
        file: file.name.clone(),
        line,
        column,
        message: d.message.clone(),
        help: d.help.clone(),
    }
}
