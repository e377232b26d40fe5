//! pest pairs → AST. The grammar guarantees the shape of the pairs, so the
//! walk uses `unreachable!` for impossible rules; every user error is a pest
//! error turned into an `EMS000` diagnostic with its span.

use super::ast::*;
use crate::diag::Code;
use crate::diag::{Diagnostic, Span};
use pest::iterators::Pair;
use pest::pratt_parser::{Assoc, Op, PrattParser};
use pest::Parser;
use pest_derive::Parser;
use std::sync::OnceLock;

#[derive(Parser)]
#[grammar = "../grammar/ems.pest"]
struct EmsParser;

/// A syntax error, already in diagnostic form.
pub type ParseError = Diagnostic;

fn pratt() -> &'static PrattParser<Rule> {
    static P: OnceLock<PrattParser<Rule>> = OnceLock::new();
    P.get_or_init(|| {
        PrattParser::new()
            .op(Op::infix(Rule::or, Assoc::Left))
            .op(Op::infix(Rule::and, Assoc::Left))
            .op(Op::infix(Rule::eq, Assoc::Left) | Op::infix(Rule::ne, Assoc::Left))
            .op(Op::infix(Rule::lt, Assoc::Left)
                | Op::infix(Rule::le, Assoc::Left)
                | Op::infix(Rule::gt, Assoc::Left)
                | Op::infix(Rule::ge, Assoc::Left))
            .op(Op::infix(Rule::add, Assoc::Left) | Op::infix(Rule::sub, Assoc::Left))
            .op(Op::infix(Rule::mul, Assoc::Left) | Op::infix(Rule::div, Assoc::Left))
            .op(Op::prefix(Rule::neg) | Op::prefix(Rule::not))
    })
}

/// Parse a whole file. On a syntax error the file is split at top-level
/// declarations and each piece is parsed alone, so that every independent
/// syntax error is reported and the pieces that parse are kept.
pub fn parse(src: &str) -> (Option<File>, Vec<ParseError>) {
    if src.len() > MAX_SOURCE_BYTES {
        let e = Diagnostic::error(
            Code::SyntaxError,
            format!(
                "the strategy is {:.1} MB, more than the {} MB a strategy may have",
                src.len() as f64 / (1 << 20) as f64,
                MAX_SOURCE_BYTES >> 20
            ),
        )
        .label(Span::new(0, 1), "this file")
        .help("a table this large belongs in the vehicle's calibration or a map, not in the strategy");
        return (None, vec![e]);
    }
    if let Some(e) = too_deep(src) {
        return (None, vec![e]);
    }
    match EmsParser::parse(Rule::file, src) {
        Ok(mut pairs) => {
            let file = pairs.next().map(build_file);
            (file, Vec::new())
        }
        Err(e) => {
            let first = pest_error(&e, 0);
            let (file, mut errs, failed) = recover(src);
            // The whole-file error is one of the pieces' errors, unless it
            // lies outside every piece that failed.
            let at = first.primary_span().start;
            if !failed.iter().any(|&(a, b)| a <= at && at <= b)
                && !errs.iter().any(|x| x.primary_span() == first.primary_span())
            {
                errs.insert(0, first);
            }
            errs.sort_by_key(|d| d.primary_span().start);
            (file, errs)
        }
    }
}

/// Deepest nesting of `(` and `[` the parser accepts.
pub const MAX_BRACKET_DEPTH: usize = 64;
/// Most operators (and `if`s) one statement may have.
pub const MAX_OPERATORS: usize = 256;
/// Largest strategy file, bytes (a bundled one is about 15 kB; the parse
/// tree takes ≈ 100 bytes per source byte of a number list).
pub const MAX_SOURCE_BYTES: usize = 2 << 20;

/// Reject text whose expressions nest so deeply that parsing them, or any
/// later recursive pass over them (and even dropping the tree), could
/// overflow the stack: brackets deeper than [`MAX_BRACKET_DEPTH`], or more
/// than [`MAX_OPERATORS`] operators and `if`s in one statement (an
/// expression's depth is at most their number plus the bracket depth).
/// Table bodies (long lists of numbers) are not statements here.
fn too_deep(src: &str) -> Option<ParseError> {
    let b = src.as_bytes();
    let (mut i, mut depth, mut ops, mut braces) = (0usize, 0usize, 0usize, 0usize);
    let (mut in_table, mut table_item, mut word_start) = (false, false, true);
    let err = |at: usize, msg: String, label: &str| {
        Some(
            Diagnostic::error(Code::SyntaxError, msg)
                .label(Span::new(at, at + 1), label.to_string())
                .help("split the expression into signals"),
        )
    };
    while i < b.len() {
        let c = b[i];
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
            continue;
        }
        if c == b'/' && b.get(i + 1) == Some(&b'*') {
            i += 2;
            while i < b.len() && !(b[i] == b'*' && b.get(i + 1) == Some(&b'/')) {
                i += 1;
            }
            i += 2;
            continue;
        }
        if c == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += 1;
            }
            i += 1;
            continue;
        }
        let is_word = c.is_ascii_alphanumeric() || c == b'_';
        if is_word && word_start {
            let end = (i..b.len())
                .find(|&j| !(b[j].is_ascii_alphanumeric() || b[j] == b'_'))
                .unwrap_or(b.len());
            let w = &src[i..end];
            if braces == 0 && TOP_KEYWORDS.contains(&w) {
                table_item = w == "table";
            }
            if w == "if" && !in_table {
                ops += 1;
            }
        }
        word_start = !is_word;
        match c {
            b'(' | b'[' => {
                depth += 1;
                if depth > MAX_BRACKET_DEPTH {
                    return err(
                        i,
                        format!("syntax error: brackets nested deeper than {MAX_BRACKET_DEPTH}"),
                        "too deep",
                    );
                }
            }
            b')' | b']' => depth = depth.saturating_sub(1),
            b'{' => {
                braces += 1;
                in_table = table_item;
                ops = 0;
            }
            b'}' => {
                braces = braces.saturating_sub(1);
                if braces == 0 {
                    in_table = false;
                }
                ops = 0;
            }
            b';' => ops = 0,
            b'+' | b'-' | b'*' | b'/' | b'<' | b'>' | b'=' | b'!' | b'&' | b'|' if !in_table => ops += 1,
            _ => {}
        }
        if ops > MAX_OPERATORS {
            return err(
                i,
                format!("syntax error: more than {MAX_OPERATORS} operators in one statement"),
                "too many operators",
            );
        }
        i += 1;
    }
    None
}

const TOP_KEYWORDS: [&str; 7] = ["input", "output", "param", "table", "signal", "machine", "allow"];

/// Byte offsets where top-level items start (brace depth 0, keyword at a word start).
fn item_starts(src: &str) -> Vec<usize> {
    let b = src.as_bytes();
    let mut starts = Vec::new();
    let mut depth: i32 = 0;
    let mut i = 0;
    let mut prev_word = false;
    while i < b.len() {
        let c = b[i];
        if c == b'/' && i + 1 < b.len() && b[i + 1] == b'/' {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
            continue;
        }
        if c == b'{' {
            depth += 1;
        } else if c == b'}' {
            depth = (depth - 1).max(0);
        } else if depth == 0 && !prev_word && c.is_ascii_alphabetic() {
            for kw in TOP_KEYWORDS {
                let end = i + kw.len();
                if src.get(i..end) == Some(kw) && b.get(end).is_none_or(|x| !(x.is_ascii_alphanumeric() || *x == b'_'))
                {
                    starts.push(i);
                }
            }
        }
        prev_word = c.is_ascii_alphanumeric() || c == b'_';
        i += 1;
    }
    starts
}

/// End of the code of a declaration: before trailing blanks and `//` comments.
fn code_end(text: &str) -> usize {
    let mut end = text.trim_end().len();
    loop {
        let line_start = text[..end].rfind('\n').map(|i| i + 1).unwrap_or(0);
        match text[line_start..end].find("//") {
            Some(c) => {
                let new = text[..line_start + c].trim_end().len();
                if new >= end {
                    break;
                }
                end = new;
            }
            None => break,
        }
    }
    end
}

/// A declaration that parses once `;` is added at its end: the item and the
/// error that says so (pest does not name literal tokens in its errors).
/// `chunk` is the piece of the file that starts at byte `base`.
fn missing_semicolon(chunk: &str, base: usize) -> Option<(Item, ParseError)> {
    let end = code_end(chunk);
    let last = chunk.get(..end)?.char_indices().last()?.0;
    let fixed = format!("{};{}", &chunk[..end], &chunk[end..]);
    let pair = EmsParser::parse(Rule::item_only, &fixed)
        .ok()?
        .next()?
        .into_inner()
        .next()?;
    if pair.as_rule() == Rule::EOI {
        return None;
    }
    let d = Diagnostic::error(Code::SyntaxError, "syntax error: expected `;`")
        .label(Span::new(base + last, base + end), "expected `;` after this")
        .help("every declaration ends with `;`");
    Some((with_base(base, || build_item(pair)), d))
}

thread_local! {
    /// Byte offset of the text being turned into AST within the file (the
    /// start of the piece during error recovery), added to every span.
    static BASE: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// Build AST with spans shifted by `base`.
fn with_base<T>(base: usize, f: impl FnOnce() -> T) -> T {
    let saved = BASE.with(|b| b.replace(base));
    let r = f();
    BASE.with(|b| b.set(saved));
    r
}

/// Parse each top-level declaration alone. Returns the file of the pieces
/// that parse, their errors, and the byte ranges of the pieces that failed.
fn recover(src: &str) -> (Option<File>, Vec<ParseError>, Vec<(usize, usize)>) {
    let starts = item_starts(src);
    let mut errs = Vec::new();
    let mut failed = Vec::new();
    let header_end = starts.first().copied().unwrap_or(src.len());
    let mut file = File {
        name: Ident {
            name: String::new(),
            span: Span::default(),
        },
        target: None,
        items: Vec::new(),
    };
    // Header: parse the text before the first item as a file with no items.
    match EmsParser::parse(Rule::file, &src[..header_end]) {
        Ok(mut p) => {
            if let Some(f) = p.next() {
                let f = build_file(f);
                file.name = f.name;
                file.target = f.target;
            }
        }
        Err(e) => {
            failed.push((0, header_end));
            errs.push(pest_error(&e, 0))
        }
    }
    for (k, &s) in starts.iter().enumerate() {
        let e = starts.get(k + 1).copied().unwrap_or(src.len());
        // Parse the piece alone; spans are shifted back to file offsets.
        let chunk = &src[s..e];
        match EmsParser::parse(Rule::item_only, chunk) {
            Ok(mut p) => {
                if let Some(pair) = p.next().and_then(|x| x.into_inner().next()) {
                    if pair.as_rule() != Rule::EOI {
                        file.items.push(with_base(s, || build_item(pair)));
                    }
                }
            }
            Err(err) => {
                failed.push((s, e));
                // A missing `;` shows as an error at the declaration's last tokens.
                let at = match err.location {
                    pest::error::InputLocation::Pos(p) | pest::error::InputLocation::Span((p, _)) => p,
                };
                let near_end = at + 32 >= code_end(chunk);
                match if near_end { missing_semicolon(chunk, s) } else { None } {
                    Some((item, d)) => {
                        file.items.push(item);
                        errs.push(d);
                    }
                    None => errs.push(pest_error(&err, s)),
                }
            }
        }
    }
    (Some(file), errs, failed)
}

fn rule_name(r: &Rule) -> String {
    match r {
        Rule::ident => "a name".into(),
        Rule::unit | Rule::unit_atom | Rule::unit_term => "a unit (e.g. `km/h`, `Nm`, `%`)".into(),
        Rule::expr
        | Rule::primary
        | Rule::paren
        | Rule::if_expr
        | Rule::in_expr
        | Rule::ref_expr
        | Rule::call_args
        | Rule::member
        | Rule::arg
        | Rule::bool_lit
        | Rule::mode_lit
        | Rule::neg
        | Rule::not => "an expression".into(),
        Rule::number | Rule::literal => "a number".into(),
        Rule::type_ref => "a type (`bool`, `mode` or a unit)".into(),
        Rule::header => "`strategy NAME;`".into(),
        Rule::input_decl => "`input`".into(),
        Rule::output_decl => "`output`".into(),
        Rule::param_decl => "`param`".into(),
        Rule::fit | Rule::kw_fit => "`fit in [low, high]`".into(),
        Rule::table_decl => "`table`".into(),
        Rule::signal_decl => "`signal`".into(),
        Rule::machine_decl => "`machine`".into(),
        Rule::allow_decl => "`allow`".into(),
        Rule::state_decl => "`state`".into(),
        Rule::local_decl => "`local`".into(),
        Rule::transition => "`on GUARD -> State;`".into(),
        Rule::assign => "an assignment `name = expr;`".into(),
        Rule::mem_decl => "`mem`".into(),
        Rule::entry_block => "`entry { … }`".into(),
        Rule::EOI => "end of file".into(),
        Rule::or
        | Rule::and
        | Rule::eq
        | Rule::ne
        | Rule::le
        | Rule::ge
        | Rule::lt
        | Rule::gt
        | Rule::add
        | Rule::sub
        | Rule::mul
        | Rule::div => "an operator".into(),
        Rule::num_list => "a list `[…]`".into(),
        Rule::table_body => "a table body `{ … }`".into(),
        Rule::string | Rule::string_inner => "a quoted reason".into(),
        // Every rule has words: no grammar rule name ever reaches a user
        // (the match is exhaustive, so a new rule must be named here).
        Rule::WHITESPACE | Rule::COMMENT => "a space or a comment".into(),
        Rule::num_item => "a number".into(),
        Rule::prefix => "an expression".into(),
        Rule::infix => "an operator".into(),
        Rule::file | Rule::item_only | Rule::item => {
            "a declaration (`input`, `output`, `param`, `table`, `signal`, `machine` or `allow`)".into()
        }
        Rule::ident_char | Rule::keyword => "a name".into(),
        Rule::kw_for => "`for`".into(),
        Rule::kw_final => "`final`".into(),
        Rule::kw_bool => "`bool`".into(),
        Rule::kw_mode => "`mode`".into(),
        Rule::kw_extrapolate => "`extrapolate;`".into(),
        Rule::unit_exp => "a whole-number exponent".into(),
        Rule::range => "a range `in [low, high]`".into(),
        Rule::lint_ref => "a lint code or name (e.g. `EMS105`)".into(),
        Rule::axis => "a table axis `name: unit`".into(),
        Rule::table_row => "a table row `name = [...];` or `extrapolate;`".into(),
        Rule::signed_number => "a number".into(),
        Rule::prio => "`prio N`".into(),
        Rule::int => "a whole number".into(),
    }
}

/// A pest error in text that starts at byte `base` of the file.
fn pest_error(e: &pest::error::Error<Rule>, base: usize) -> ParseError {
    let (start, end) = match e.location {
        pest::error::InputLocation::Pos(p) => (base + p, base + p + 1),
        pest::error::InputLocation::Span((a, b)) => (base + a, base + b.max(a + 1)),
    };
    let msg = match &e.variant {
        pest::error::ErrorVariant::ParsingError { positives, negatives } => {
            let mut p: Vec<String> = positives.iter().map(rule_name).collect();
            p.sort();
            p.dedup();
            if p.iter().any(|x| x == "an expression") {
                p.retain(|x| x != "a name" && x != "a number");
            }
            let n: Vec<String> = negatives.iter().map(rule_name).collect();
            match (p.is_empty(), n.is_empty()) {
                (false, _) => format!("expected {}", p.join(", ")),
                (true, false) => format!("unexpected {}", n.join(", ")),
                _ => "syntax error".into(),
            }
        }
        pest::error::ErrorVariant::CustomError { message } => message.clone(),
    };
    Diagnostic::error(Code::SyntaxError, format!("syntax error: {msg}"))
        .label(Span::new(start, end), msg.clone())
        .help("see docs/semantics.md for the grammar; every declaration ends with `;`")
}

fn span(p: &Pair<Rule>) -> Span {
    let s = p.as_span();
    let base = BASE.with(|b| b.get());
    Span::new(base + s.start(), base + s.end())
}

fn ident(p: Pair<Rule>) -> Ident {
    debug_assert_eq!(p.as_rule(), Rule::ident);
    Ident {
        name: p.as_str().to_string(),
        span: span(&p),
    }
}

fn build_file(p: Pair<Rule>) -> File {
    let mut inner = p.into_inner();
    let header = inner.next().unwrap_or_else(|| unreachable!("file without header"));
    let mut h = header.into_inner();
    let name = ident(h.next().unwrap_or_else(|| unreachable!("header name")));
    let target = match h.next() {
        Some(kw) if kw.as_rule() == Rule::kw_for => h.next().map(ident),
        _ => None,
    };
    let items = inner.filter(|x| x.as_rule() != Rule::EOI).map(build_item).collect();
    File { name, target, items }
}

fn build_item(p: Pair<Rule>) -> Item {
    let sp = span(&p);
    match p.as_rule() {
        Rule::input_decl => {
            let mut names = Vec::new();
            let mut ty = None;
            let mut range = None;
            for c in p.into_inner() {
                match c.as_rule() {
                    Rule::ident => names.push(ident(c)),
                    Rule::type_ref => ty = Some(type_ref(c)),
                    Rule::range => range = Some(range_of(c)),
                    r => unreachable!("rule {r:?} in input"),
                }
            }
            Item::Input(InputDecl {
                names,
                ty: ty.unwrap_or_else(|| unreachable!("input type")),
                range,
                span: sp,
            })
        }
        Rule::output_decl | Rule::param_decl => {
            let rule = p.as_rule();
            let mut c = p.into_inner();
            let name = ident(c.next().unwrap_or_else(|| unreachable!("name")));
            let ty = type_ref(c.next().unwrap_or_else(|| unreachable!("type")));
            let mut value = None;
            let mut fit = None;
            for x in c {
                match x.as_rule() {
                    Rule::expr => value = Some(expr(x)),
                    Rule::fit => fit = Some(fit_decl(x)),
                    r => unreachable!("rule {r:?} in param/output"),
                }
            }
            if rule == Rule::output_decl {
                Item::Output(OutputDecl {
                    name,
                    ty,
                    default: value,
                    span: sp,
                })
            } else {
                Item::Param(ParamDecl {
                    name,
                    ty,
                    value,
                    fit,
                    span: sp,
                })
            }
        }
        Rule::signal_decl => {
            let mut name = None;
            let mut ty = None;
            let mut e = None;
            for c in p.into_inner() {
                match c.as_rule() {
                    Rule::ident => name = Some(ident(c)),
                    Rule::type_ref => ty = Some(type_ref(c)),
                    Rule::expr => e = Some(expr(c)),
                    r => unreachable!("rule {r:?} in signal"),
                }
            }
            Item::Signal(SignalDecl {
                name: name.unwrap_or_else(|| unreachable!("signal name")),
                ty,
                expr: e.unwrap_or_else(|| unreachable!("signal expr")),
                span: sp,
            })
        }
        Rule::allow_decl => {
            let mut c = p.into_inner();
            let code = c.next().unwrap_or_else(|| unreachable!("allow code"));
            let code = Ident {
                name: code.as_str().to_string(),
                span: span(&code),
            };
            let reason = c
                .next()
                .and_then(|s| s.into_inner().next())
                .map(|s| s.as_str().to_string())
                .unwrap_or_default();
            Item::Allow(AllowDecl { code, reason, span: sp })
        }
        Rule::table_decl => {
            let mut name = None;
            let mut axes = Vec::new();
            let mut out_unit = None;
            let mut body = None;
            let mut fit = None;
            for c in p.into_inner() {
                match c.as_rule() {
                    Rule::ident => name = Some(ident(c)),
                    Rule::axis => {
                        let mut a = c.into_inner();
                        let n = ident(a.next().unwrap_or_else(|| unreachable!("axis name")));
                        let u = unit_ref(a.next().unwrap_or_else(|| unreachable!("axis unit")));
                        axes.push(Axis { name: n, unit: u });
                    }
                    Rule::unit => out_unit = Some(unit_ref(c)),
                    Rule::table_body => body = Some(table_body(c)),
                    Rule::fit => fit = Some(fit_decl(c)),
                    r => unreachable!("rule {r:?} in table"),
                }
            }
            Item::Table(TableDecl {
                name: name.unwrap_or_else(|| unreachable!("table name")),
                axes,
                out_unit: out_unit.unwrap_or_else(|| unreachable!("table unit")),
                fit,
                body,
                span: sp,
            })
        }
        Rule::machine_decl => {
            let mut c = p.into_inner();
            let name = ident(c.next().unwrap_or_else(|| unreachable!("machine name")));
            let initial = ident(c.next().unwrap_or_else(|| unreachable!("machine initial")));
            let mut locals = Vec::new();
            let mut states = Vec::new();
            for x in c {
                match x.as_rule() {
                    Rule::local_decl => {
                        let lsp = span(&x);
                        let mut l = x.into_inner();
                        let name = ident(l.next().unwrap_or_else(|| unreachable!("local")));
                        let ty = type_ref(l.next().unwrap_or_else(|| unreachable!("local ty")));
                        let default = expr(l.next().unwrap_or_else(|| unreachable!("local def")));
                        locals.push(LocalDecl {
                            name,
                            ty,
                            default,
                            span: lsp,
                        });
                    }
                    Rule::state_decl => states.push(state(x)),
                    r => unreachable!("rule {r:?} in machine"),
                }
            }
            Item::Machine(MachineDecl {
                name,
                initial,
                locals,
                states,
                span: sp,
            })
        }
        r => unreachable!("rule {r:?} as item"),
    }
}

fn range_of(p: Pair<Rule>) -> (Expr, Expr) {
    let mut r = p.into_inner();
    let lo = expr(r.next().unwrap_or_else(|| unreachable!("range lo")));
    let hi = expr(r.next().unwrap_or_else(|| unreachable!("range hi")));
    (lo, hi)
}

fn fit_decl(p: Pair<Rule>) -> FitDecl {
    let sp = span(&p);
    let range = p.into_inner().find(|c| c.as_rule() == Rule::range).map(range_of);
    FitDecl { range, span: sp }
}

fn table_body(p: Pair<Rule>) -> TableBody {
    let sp = span(&p);
    let mut rows = Vec::new();
    let mut extrapolate = None;
    for r in p.into_inner() {
        let mut c = r.into_inner();
        let first = c.next().unwrap_or_else(|| unreachable!("table row"));
        if first.as_rule() == Rule::kw_extrapolate {
            extrapolate = Some(span(&first));
        } else {
            let key = ident(first);
            let values = num_list(c.next().unwrap_or_else(|| unreachable!("row values")));
            rows.push(TableRow { key, values });
        }
    }
    TableBody {
        rows,
        extrapolate,
        span: sp,
    }
}

fn num_list(p: Pair<Rule>) -> NumList {
    let sp = span(&p);
    let items = p
        .into_inner()
        .map(|c| match c.as_rule() {
            Rule::num_list => NumItem::List(num_list(c)),
            Rule::signed_number => NumItem::Num(parse_f64(c.as_str()), span(&c)),
            r => unreachable!("rule {r:?} in list"),
        })
        .collect();
    NumList { items, span: sp }
}

fn parse_f64(s: &str) -> f64 {
    // The grammar admits only decimal literals; overflow gives inf, caught by sema.
    s.parse().unwrap_or(f64::NAN)
}

fn state(p: Pair<Rule>) -> StateDecl {
    let sp = span(&p);
    let mut c = p.into_inner().peekable();
    let mut is_final = false;
    if c.peek().map(|x| x.as_rule()) == Some(Rule::kw_final) {
        is_final = true;
        c.next();
    }
    let name = ident(c.next().unwrap_or_else(|| unreachable!("state name")));
    let mut st = StateDecl {
        name,
        is_final,
        mems: Vec::new(),
        entry: Vec::new(),
        equations: Vec::new(),
        transitions: Vec::new(),
        span: sp,
    };
    for x in c {
        match x.as_rule() {
            Rule::mem_decl => {
                let msp = span(&x);
                let mut m = x.into_inner();
                let name = ident(m.next().unwrap_or_else(|| unreachable!("mem")));
                let ty = type_ref(m.next().unwrap_or_else(|| unreachable!("mem ty")));
                let init = expr(m.next().unwrap_or_else(|| unreachable!("mem init")));
                st.mems.push(MemDecl {
                    name,
                    ty,
                    init,
                    span: msp,
                });
            }
            Rule::entry_block => st.entry.extend(x.into_inner().map(assign)),
            Rule::assign => st.equations.push(assign(x)),
            Rule::transition => {
                let tsp = span(&x);
                let mut prio = None;
                let mut guard = None;
                let mut target = None;
                for t in x.into_inner() {
                    match t.as_rule() {
                        Rule::prio => {
                            let n = t.into_inner().next().unwrap_or_else(|| unreachable!("prio"));
                            let v = n.as_str().parse::<u32>().unwrap_or(u32::MAX);
                            prio = Some((v, span(&n)));
                        }
                        Rule::expr => guard = Some(expr(t)),
                        Rule::ident => target = Some(ident(t)),
                        r => unreachable!("rule {r:?} in transition"),
                    }
                }
                st.transitions.push(Transition {
                    prio,
                    guard: guard.unwrap_or_else(|| unreachable!("guard")),
                    target: target.unwrap_or_else(|| unreachable!("target")),
                    span: tsp,
                });
            }
            r => unreachable!("rule {r:?} in state"),
        }
    }
    st
}

fn assign(p: Pair<Rule>) -> Assign {
    let sp = span(&p);
    let mut c = p.into_inner();
    let target = ident(c.next().unwrap_or_else(|| unreachable!("assign target")));
    let e = expr(c.next().unwrap_or_else(|| unreachable!("assign expr")));
    Assign {
        target,
        expr: e,
        span: sp,
    }
}

fn type_ref(p: Pair<Rule>) -> TypeRef {
    let c = p.into_inner().next().unwrap_or_else(|| unreachable!("type_ref"));
    match c.as_rule() {
        Rule::kw_bool => TypeRef::Bool(span(&c)),
        Rule::kw_mode => TypeRef::Mode(span(&c)),
        Rule::unit => TypeRef::Unit(unit_ref(c)),
        r => unreachable!("rule {r:?} as type"),
    }
}

fn unit_ref(p: Pair<Rule>) -> UnitRef {
    UnitRef {
        text: p.as_str().to_string(),
        span: span(&p),
    }
}

fn expr(p: Pair<Rule>) -> Expr {
    pratt()
        .map_primary(primary)
        .map_prefix(|op, rhs| {
            let sp = span(&op).join(rhs.span);
            let u = match op.as_rule() {
                Rule::neg => UnOp::Neg,
                Rule::not => UnOp::Not,
                r => unreachable!("prefix {r:?}"),
            };
            Expr {
                kind: ExprKind::Unary(u, Box::new(rhs)),
                span: sp,
            }
        })
        .map_infix(|lhs, op, rhs| {
            let sp = lhs.span.join(rhs.span);
            let b = match op.as_rule() {
                Rule::or => BinOp::Or,
                Rule::and => BinOp::And,
                Rule::eq => BinOp::Eq,
                Rule::ne => BinOp::Ne,
                Rule::le => BinOp::Le,
                Rule::ge => BinOp::Ge,
                Rule::lt => BinOp::Lt,
                Rule::gt => BinOp::Gt,
                Rule::add => BinOp::Add,
                Rule::sub => BinOp::Sub,
                Rule::mul => BinOp::Mul,
                Rule::div => BinOp::Div,
                r => unreachable!("infix {r:?}"),
            };
            Expr {
                kind: ExprKind::Binary(b, Box::new(lhs), Box::new(rhs)),
                span: sp,
            }
        })
        .parse(p.into_inner())
}

fn primary(p: Pair<Rule>) -> Expr {
    let sp = span(&p);
    let kind = match p.as_rule() {
        Rule::paren => return expr(p.into_inner().next().unwrap_or_else(|| unreachable!("paren"))),
        Rule::expr => return expr(p),
        Rule::if_expr => {
            let mut c = p.into_inner();
            let mut next = || expr(c.next().unwrap_or_else(|| unreachable!("if part")));
            let (a, b, d) = (next(), next(), next());
            ExprKind::If(Box::new(a), Box::new(b), Box::new(d))
        }
        Rule::in_expr => {
            let mut c = p.into_inner();
            let m = ident(c.next().unwrap_or_else(|| unreachable!("in machine")));
            let s = ident(c.next().unwrap_or_else(|| unreachable!("in state")));
            ExprKind::InState(m, s)
        }
        Rule::ref_expr => {
            let mut c = p.into_inner();
            let name = ident(c.next().unwrap_or_else(|| unreachable!("name")));
            match c.next() {
                // The rule's span may include the blanks pest skipped looking
                // for a tail: a plain name spans just the name.
                None => {
                    return Expr {
                        span: name.span,
                        kind: ExprKind::Name(name),
                    }
                }
                Some(t) if t.as_rule() == Rule::member => {
                    let m = ident(t.into_inner().next().unwrap_or_else(|| unreachable!("member")));
                    return Expr {
                        span: name.span.join(m.span),
                        kind: ExprKind::Path(name, m),
                    };
                }
                Some(t) => {
                    let args = t
                        .into_inner()
                        .map(|a| {
                            let mut parts: Vec<Pair<Rule>> = a.into_inner().collect();
                            let e = expr(parts.pop().unwrap_or_else(|| unreachable!("arg expr")));
                            let label = parts.pop().map(ident);
                            Arg { label, expr: e }
                        })
                        .collect();
                    ExprKind::Call(name, args)
                }
            }
        }
        Rule::literal => {
            let mut c = p.into_inner();
            let n = parse_f64(c.next().unwrap_or_else(|| unreachable!("number")).as_str());
            let u = c.next().map(unit_ref);
            ExprKind::Num(n, u)
        }
        Rule::bool_lit => ExprKind::Bool(p.as_str() == "true"),
        Rule::mode_lit => ExprKind::ModeLit(p.as_str()[1..].to_string()),
        Rule::ident => ExprKind::Name(ident(p)),
        r => unreachable!("rule {r:?} as primary"),
    };
    Expr { kind, span: sp }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_units_and_precedence() {
        let (f, e) = parse(
            "strategy s for p2;\ninput v : km/h in [0 km/h, 200 km/h];\nsignal a = v > 60 km/h && !(v < 10 km/h) || false;\n",
        );
        assert!(e.is_empty(), "{e:?}");
        let f = f.unwrap();
        assert_eq!(f.target.unwrap().name, "p2");
        let Item::Signal(s) = &f.items[1] else { panic!() };
        assert!(matches!(s.expr.kind, ExprKind::Binary(BinOp::Or, _, _)));
    }

    #[test]
    fn arrow_is_not_minus() {
        let src = "strategy s;\nmachine M initial A { state A { on x - 1 Nm > 0 Nm -> B; } state B {} }\n";
        let (_, e) = parse(src);
        assert!(e.is_empty(), "{e:?}");
    }

    #[test]
    fn reports_every_independent_syntax_error() {
        let src = "strategy s;\ninput v : km/h\nsignal a = 1 +;\nsignal ok = 2;\nparam p : Nm = ;\n";
        let (f, e) = parse(src);
        assert_eq!(e.len(), 3, "{e:?}");
        assert!(f
            .unwrap()
            .items
            .iter()
            .any(|i| matches!(i, Item::Signal(s) if s.name.name == "ok")));
    }
}
