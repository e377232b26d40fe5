//! Where each field of a RON text sits: a lenient scanner that records the
//! byte span of every `field: value` (and every sequence element) under its
//! path, e.g. `engine.full_load.torque_nm[3]`. Used to point diagnostics at
//! the offending field. `Some(..)` and enum-variant wrappers are transparent.

use std::ops::Range;

#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    pub path: String,
    /// Span of the key (or of the element for sequence items).
    pub key: Range<usize>,
    /// Span of the value.
    pub value: Range<usize>,
}

/// All entries of `src`, in text order. Never fails: on malformed text it
/// returns what it found up to the problem.
pub fn scan(src: &str) -> Vec<Entry> {
    let mut s = Scanner {
        b: src.as_bytes(),
        i: 0,
        out: Vec::new(),
        depth: 0,
    };
    s.skip_ws();
    // Inner attributes like #![enable(implicit_some)].
    while s.peek() == Some(b'#') {
        while let Some(c) = s.peek() {
            s.i += 1;
            if c == b']' {
                break;
            }
        }
        s.skip_ws();
    }
    s.value("");
    s.out
}

/// The span of `path`'s value, if present.
pub fn find<'a>(entries: &'a [Entry], path: &str) -> Option<&'a Entry> {
    entries.iter().find(|e| e.path == path)
}

/// The deepest entry whose value contains `offset`.
pub fn innermost(entries: &[Entry], offset: usize) -> Option<&Entry> {
    entries
        .iter()
        .filter(|e| e.value.start <= offset && offset <= e.value.end)
        .max_by_key(|e| (e.path.len(), usize::MAX - (e.value.end - e.value.start)))
}

struct Scanner<'a> {
    b: &'a [u8],
    i: usize,
    out: Vec<Entry>,
    depth: usize,
}

impl Scanner<'_> {
    fn peek(&self) -> Option<u8> {
        self.b.get(self.i).copied()
    }

    fn skip_ws(&mut self) {
        loop {
            match self.peek() {
                Some(c) if c.is_ascii_whitespace() => self.i += 1,
                Some(b'/') if self.b.get(self.i + 1) == Some(&b'/') => {
                    while let Some(c) = self.peek() {
                        if c == b'\n' {
                            break;
                        }
                        self.i += 1;
                    }
                }
                Some(b'/') if self.b.get(self.i + 1) == Some(&b'*') => {
                    self.i += 2;
                    while self.i < self.b.len() && !(self.b[self.i] == b'*' && self.b.get(self.i + 1) == Some(&b'/')) {
                        self.i += 1;
                    }
                    self.i = (self.i + 2).min(self.b.len());
                }
                _ => break,
            }
        }
    }

    fn ident(&mut self) -> Option<Range<usize>> {
        let start = self.i;
        while let Some(c) = self.peek() {
            if c.is_ascii_alphanumeric() || c == b'_' {
                self.i += 1;
            } else {
                break;
            }
        }
        (self.i > start).then_some(start..self.i)
    }

    fn join(path: &str, key: &str) -> String {
        if path.is_empty() {
            key.to_string()
        } else {
            format!("{path}.{key}")
        }
    }

    /// Parses one value; returns its span.
    fn value(&mut self, path: &str) -> Range<usize> {
        self.depth += 1;
        let r = if self.depth > 256 {
            // Deeper than any vehicle file (ron refuses it too): stop, so
            // that the levels below do not each record an ever longer path.
            self.i = self.b.len();
            self.i..self.i
        } else {
            self.value_inner(path)
        };
        self.depth -= 1;
        r
    }

    fn value_inner(&mut self, path: &str) -> Range<usize> {
        self.skip_ws();
        let start = self.i;
        match self.peek() {
            None => start..start,
            Some(b'(') => {
                self.parens(path);
                start..self.i
            }
            Some(b'[') => {
                self.i += 1;
                self.list(b']', |s, k| {
                    let p = format!("{path}[{k}]");
                    let v = s.value(&p);
                    s.out.push(Entry {
                        path: p,
                        key: v.clone(),
                        value: v,
                    });
                });
                start..self.i
            }
            Some(b'{') => {
                self.i += 1;
                self.list(b'}', |s, _| {
                    let k = s.value(path);
                    let key = String::from_utf8_lossy(&s.b[k.clone()]).trim_matches('"').to_string();
                    s.skip_ws();
                    if s.peek() == Some(b':') {
                        s.i += 1;
                        let p = Self::join(path, &key);
                        let v = s.value(&p);
                        s.out.push(Entry {
                            path: p,
                            key: k,
                            value: v,
                        });
                    }
                });
                start..self.i
            }
            Some(b'"') => {
                self.i += 1;
                while let Some(c) = self.peek() {
                    self.i += 1;
                    if c == b'\\' {
                        self.i += 1;
                    } else if c == b'"' {
                        break;
                    }
                }
                start..self.i.min(self.b.len())
            }
            Some(c) if c.is_ascii_alphabetic() || c == b'_' => {
                self.ident();
                self.skip_ws();
                if self.peek() == Some(b'(') {
                    // Some(..), enum variant or named struct: transparent.
                    self.parens(path);
                }
                start..self.i
            }
            Some(_) => {
                // Number or anything else: up to a delimiter.
                while let Some(c) = self.peek() {
                    if matches!(c, b',' | b')' | b']' | b'}') || c.is_ascii_whitespace() {
                        break;
                    }
                    self.i += 1;
                }
                start..self.i
            }
        }
    }

    /// `( ... )`: named fields if it starts with `ident :`, else tuple elements.
    fn parens(&mut self, path: &str) {
        self.i += 1;
        self.list(b')', |s, _| {
            let save = s.i;
            if let Some(k) = s.ident() {
                s.skip_ws();
                if s.peek() == Some(b':') {
                    s.i += 1;
                    let key = String::from_utf8_lossy(&s.b[k.clone()]).to_string();
                    let p = Self::join(path, &key);
                    let v = s.value(&p);
                    s.out.push(Entry {
                        path: p,
                        key: k,
                        value: v,
                    });
                    return;
                }
                s.i = save;
            }
            s.value(path);
        });
    }

    /// The comma-separated items of a list up to `close` (its opener already
    /// consumed); `item` parses one, given its index. Every round advances,
    /// so garbage cannot loop.
    fn list(&mut self, close: u8, mut item: impl FnMut(&mut Self, usize)) {
        let mut k = 0;
        loop {
            self.skip_ws();
            match self.peek() {
                None => return,
                Some(c) if c == close => {
                    self.i += 1;
                    return;
                }
                Some(b',') => self.i += 1,
                Some(_) => {
                    let before = self.i;
                    item(self, k);
                    k += 1;
                    if self.i == before {
                        self.i += 1;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_and_spans() {
        let src = "#![enable(implicit_some)]\n(\n  name: \"v\", // c\n  engine: Some((full_load: (speed_rpm: [1, 2], torque_nm: [3, 4]))),\n  w: motor_speed((factor: [0.5])),\n  m: {\"a\": 1.5},\n)";
        let e = scan(src);
        let f = find(&e, "engine.full_load.torque_nm[1]").unwrap();
        assert_eq!(&src[f.value.clone()], "4");
        let f = find(&e, "name").unwrap();
        assert_eq!(&src[f.key.clone()], "name");
        assert_eq!(&src[f.value.clone()], "\"v\"");
        assert!(find(&e, "w.factor[0]").is_some());
        assert_eq!(&src[find(&e, "m.a").unwrap().value.clone()], "1.5");
        let off = src.find('3').unwrap();
        assert_eq!(innermost(&e, off).unwrap().path, "engine.full_load.torque_nm[0]");
    }

    #[test]
    fn survives_garbage() {
        for s in ["(", "((((", "[1, (a: ", "\"unterminated", "(a: [1, 2}", "/* x"] {
            let _ = scan(s);
        }
    }
}
