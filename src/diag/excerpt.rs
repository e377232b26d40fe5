//! The part of a source file a diagnostic shows: the lines around its
//! labels, with an over-long line cut to a window around the primary span.
//!
//! miette finds a span's line by scanning the whole text from its start, so
//! handing it the file makes rendering n diagnostics O(n · file size), and a
//! line of millions of characters is printed whole (and overflows its
//! column arithmetic). An excerpt keeps each render proportional to what is
//! shown: a contiguous slice of the original text, so offsets stay valid.

use miette::{MietteError, MietteSpanContents, SourceCode, SourceSpan, SpanContents};
use std::ops::Range;

/// Lines of context shown around the labels.
const CONTEXT_LINES: usize = 2;
/// Longest line shown whole; a longer one is cut to a window of about this
/// many bytes around the primary span.
pub const MAX_LINE_BYTES: usize = 400;

/// A slice of a source file with where it starts in it.
#[derive(Clone, Debug)]
pub struct Excerpt {
    name: String,
    data: String,
    /// Byte offset of `data` in the file.
    offset: usize,
    /// 0-based line and column (bytes) of `data`'s first byte in the file.
    line: usize,
    column: usize,
}

impl Excerpt {
    /// The excerpt of `text` that shows `spans` (the primary one first), given
    /// the file's line starts (`line_starts[0] == 0`). Labels outside it are
    /// dropped by [`Excerpt::contains`]'s callers.
    pub fn new(name: &str, text: &str, line_starts: &[usize], spans: &[Range<usize>]) -> Excerpt {
        let len = text.len();
        let line_of = |off: usize| line_starts.partition_point(|&s| s <= off).saturating_sub(1);
        let line_end = |l: usize| line_starts.get(l + 1).copied().unwrap_or(len);
        let Some(primary) = spans.first() else {
            return Excerpt::whole_line(name, text, line_starts, 0);
        };
        let lo = spans.iter().map(|s| s.start.min(len)).min().unwrap_or(0);
        let hi = spans.iter().map(|s| s.end.min(len)).max().unwrap_or(0);
        let first = line_of(lo).saturating_sub(CONTEXT_LINES);
        let last = (line_of(hi) + CONTEXT_LINES).min(line_starts.len().saturating_sub(1));
        let long = (first..=last).any(|l| line_end(l) - line_starts[l] > MAX_LINE_BYTES);
        if !long && line_end(last) - line_starts[first] <= 64 * MAX_LINE_BYTES {
            return Excerpt {
                name: name.into(),
                data: text[line_starts[first]..line_end(last)].to_string(),
                offset: line_starts[first],
                line: first,
                column: 0,
            };
        }
        // Only the primary span's line, cut to a window around the span.
        let p = primary.start.min(len);
        let l = line_of(p);
        let (ls, le) = (line_starts[l], line_end(l));
        let half = MAX_LINE_BYTES / 2;
        let mut a = p.saturating_sub(half).max(ls);
        let mut b = (primary.end.min(len).max(p) + half).min(p + half).min(le).max(a);
        while !text.is_char_boundary(a) {
            a -= 1;
        }
        while !text.is_char_boundary(b) {
            b += 1;
        }
        Excerpt {
            name: name.into(),
            data: text[a..b].to_string(),
            offset: a,
            line: l,
            column: a - ls,
        }
    }

    /// [`Excerpt::new`] for one span.
    pub fn around(name: &str, text: &str, line_starts: &[usize], span: Range<usize>) -> Excerpt {
        Excerpt::new(name, text, line_starts, std::slice::from_ref(&span))
    }

    fn whole_line(name: &str, text: &str, line_starts: &[usize], l: usize) -> Excerpt {
        let s = line_starts.get(l).copied().unwrap_or(0);
        let e = line_starts
            .get(l + 1)
            .copied()
            .unwrap_or(text.len())
            .min(s + MAX_LINE_BYTES);
        let mut e = e.max(s);
        while !text.is_char_boundary(e) {
            e -= 1;
        }
        Excerpt {
            name: name.into(),
            data: text[s..e].to_string(),
            offset: s,
            line: l,
            column: 0,
        }
    }

    /// Whether the excerpt shows the whole of `span` (a span longer than a
    /// cut line's window is not shown: cut it with [`Excerpt::clip`]).
    pub fn contains(&self, span: &Range<usize>) -> bool {
        span.start >= self.offset && span.end <= self.offset + self.data.len()
    }

    /// `span` cut to what a window around its start can show.
    pub fn clip(span: Range<usize>) -> Range<usize> {
        span.start..span.end.min(span.start + MAX_LINE_BYTES / 2)
    }

    /// The byte offsets where each line of `text` starts.
    pub fn line_starts(text: &str) -> Vec<usize> {
        std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect()
    }
}

impl SourceCode for Excerpt {
    fn read_span<'a>(
        &'a self,
        span: &SourceSpan,
        context_lines_before: usize,
        context_lines_after: usize,
    ) -> Result<Box<dyn SpanContents<'a> + 'a>, MietteError> {
        let start = span.offset().checked_sub(self.offset).ok_or(MietteError::OutOfBounds)?;
        if start + span.len() > self.data.len() {
            return Err(MietteError::OutOfBounds);
        }
        let local = SourceSpan::new(start.into(), span.len());
        let inner = self
            .data
            .as_str()
            .read_span(&local, context_lines_before, context_lines_after)?;
        let column = if inner.line() == 0 {
            inner.column() + self.column
        } else {
            inner.column()
        };
        Ok(Box::new(MietteSpanContents::new_named(
            self.name.clone(),
            inner.data(),
            SourceSpan::new((inner.span().offset() + self.offset).into(), inner.span().len()),
            inner.line() + self.line,
            column,
            // miette counts lines from the start of the source to the end of the
            // context (its merging of nearby labels relies on that): keep it absolute.
            inner.line_count() + self.line,
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn render(ex: &Excerpt, span: Range<usize>) -> String {
        #[derive(Debug, thiserror::Error, miette::Diagnostic)]
        #[error("bad")]
        struct E {
            #[source_code]
            src: Excerpt,
            #[label("here")]
            at: SourceSpan,
        }
        let e = E {
            src: ex.clone(),
            at: (span.start, span.end - span.start).into(),
        };
        let mut s = String::new();
        miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
            .render_report(&mut s, &e)
            .unwrap();
        s
    }

    #[test]
    fn shows_the_lines_around_the_span_with_their_numbers() {
        let text: String = (1..=50).map(|i| format!("line {i}\n")).collect();
        let starts = Excerpt::line_starts(&text);
        let at = text.find("line 30").unwrap();
        let ex = Excerpt::around("f", &text, &starts, at..at + 7);
        let s = render(&ex, at..at + 7);
        assert!(s.contains("[f:30:1]"), "{s}");
        assert!(s.contains("30 │ line 30") && s.contains("29 │ line 29"), "{s}");
        assert!(!s.contains("line 20"), "{s}");
    }

    #[test]
    fn cuts_a_long_line_to_a_window() {
        let text = format!("a\n{}XYZ{}\nb\n", "x".repeat(100_000), "y".repeat(100_000));
        let starts = Excerpt::line_starts(&text);
        let at = text.find("XYZ").unwrap();
        let ex = Excerpt::around("f", &text, &starts, at..at + 3);
        let s = render(&ex, at..at + 3);
        assert!(s.len() < 4 * MAX_LINE_BYTES, "{} bytes", s.len());
        assert!(s.contains("XYZ") && s.contains("[f:2:"), "{s}");
    }
}
