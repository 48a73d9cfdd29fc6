//! A minimal reader of the ASCII OpenFOAM subset that `foamDictionary -expand` and blockMesh's ASCII
//! polyMesh files use (no directives, no macros). It exists only so that the blockMesh comparison can
//! run while `coarsefoam::foam::read_file` is still a stub on the branch; once the real parser is
//! merged, `read_any` uses it and this fallback is never taken.
#![allow(dead_code)]

use std::path::Path;
use std::sync::Arc;

use coarsefoam::foam::{Dict, Entry, Item, Key, List, Pos, Value};

#[derive(Debug, Clone)]
enum Tok {
    Open,
    Close,
    BOpen,
    BClose,
    Semi,
    Word(String),
    Str(String),
    Int(i64),
    Num(f64),
}

/// Tokens with line, column, and whether whitespace came right before.
fn lex(s: &str) -> Vec<(Tok, u32, u32, bool)> {
    let b = s.as_bytes();
    let mut spaced = true;
    let mut i = 0;
    let (mut line, mut col0) = (1u32, 0usize);
    let mut out = Vec::new();
    while i < b.len() {
        let c = b[i];
        if c == b'\n' {
            line += 1;
            col0 = i + 1;
            i += 1;
            spaced = true;
            continue;
        }
        if c.is_ascii_whitespace() {
            i += 1;
            spaced = true;
            continue;
        }
        if c == b'/' && i + 1 < b.len() && b[i + 1] == b'/' {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
            continue;
        }
        if c == b'/' && i + 1 < b.len() && b[i + 1] == b'*' {
            i += 2;
            while i + 1 < b.len() && !(b[i] == b'*' && b[i + 1] == b'/') {
                if b[i] == b'\n' {
                    line += 1;
                    col0 = i + 1;
                }
                i += 1;
            }
            i += 2;
            continue;
        }
        let col = (i - col0 + 1) as u32;
        let t = match c {
            b'(' => Some(Tok::Open),
            b')' => Some(Tok::Close),
            b'{' => Some(Tok::BOpen),
            b'}' => Some(Tok::BClose),
            b';' => Some(Tok::Semi),
            _ => None,
        };
        if let Some(t) = t {
            out.push((t, line, col, spaced));
            spaced = false;
            i += 1;
            continue;
        }
        if c == b'"' {
            let st = i + 1;
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += 1;
            }
            out.push((Tok::Str(s[st..i].to_string()), line, col, spaced));
            spaced = false;
            i += 1;
            continue;
        }
        let st = i;
        while i < b.len() && !b[i].is_ascii_whitespace() && !b"(){};".contains(&b[i]) {
            i += 1;
        }
        let w = &s[st..i];
        let t = if let Ok(v) = w.parse::<i64>() {
            Tok::Int(v)
        } else if let Ok(v) = w.parse::<f64>() {
            Tok::Num(v)
        } else {
            Tok::Word(w.to_string())
        };
        out.push((t, line, col, spaced));
        spaced = false;
    }
    out
}

struct P<'a> {
    t: &'a [(Tok, u32, u32, bool)],
    top: bool,
    i: usize,
    file: Option<Arc<std::path::PathBuf>>,
}

impl P<'_> {
    fn pos(&self) -> Pos {
        let (l, c) = self.t.get(self.i).map(|x| (x.1, x.2)).unwrap_or((0, 0));
        Pos::new(self.file.clone(), l, c)
    }

    fn list(&mut self) -> List {
        // after '('
        let mut items = Vec::new();
        while self.i < self.t.len() {
            if matches!(self.t[self.i].0, Tok::Close) {
                self.i += 1;
                break;
            }
            if let Some(it) = self.item() {
                items.push(it);
            }
        }
        if !items.is_empty() && items.iter().all(|x| matches!(x, Item::Label(_))) {
            return List::Labels(items.iter().filter_map(Item::as_i64).collect());
        }
        if !items.is_empty() && items.iter().all(|x| x.as_f64().is_some()) {
            return List::Scalars(items.iter().filter_map(Item::as_f64).collect());
        }
        List::Items(items)
    }

    fn dict_body(&mut self, pos: Pos) -> Dict {
        let mut d = Dict::new(pos);
        while self.i < self.t.len() {
            match &self.t[self.i].0 {
                Tok::BClose => {
                    self.i += 1;
                    break;
                }
                Tok::Semi => {
                    self.i += 1;
                }
                Tok::Word(_) | Tok::Str(_) | Tok::Int(_) => {
                    let pos = self.pos();
                    let key = match &self.t[self.i].0 {
                        Tok::Word(w) | Tok::Str(w) => w.clone(),
                        Tok::Int(v) => v.to_string(),
                        _ => unreachable!(),
                    };
                    self.i += 1;
                    if matches!(self.t.get(self.i).map(|x| &x.0), Some(Tok::BOpen)) {
                        self.i += 1;
                        let sub = self.dict_body(pos.clone());
                        d.merge_entry(Entry {
                            key: Key::Word(key),
                            value: Value::Dict(sub),
                            pos,
                        });
                    } else {
                        let mut s = Vec::new();
                        while self.i < self.t.len()
                            && !matches!(self.t[self.i].0, Tok::Semi | Tok::BClose)
                        {
                            if let Some(it) = self.item() {
                                s.push(it);
                            }
                        }
                        if matches!(self.t.get(self.i).map(|x| &x.0), Some(Tok::Semi)) {
                            self.i += 1;
                        }
                        d.merge_entry(Entry {
                            key: Key::Word(key),
                            value: Value::Stream(s),
                            pos,
                        });
                    }
                }
                _ => {
                    self.i += 1;
                }
            }
        }
        d
    }

    fn item(&mut self) -> Option<Item> {
        let (t, _, _, _) = self.t[self.i].clone();
        self.i += 1;
        Some(match t {
            Tok::Open => Item::List(self.list()),
            Tok::BOpen => {
                let pos = self.pos();
                Item::Dict(self.dict_body(pos))
            }
            Tok::Int(v) => {
                // A count before a list is dropped: `4(0 1 2 3)`.
                // Only `N(` without a space, or a top-level `N` before `(` (a file's list).
                let next = self.t.get(self.i);
                if next.is_some_and(|x| matches!(x.0, Tok::Open) && (!x.3 || self.top)) {
                    self.i += 1;
                    Item::List(self.list())
                } else {
                    Item::Label(v)
                }
            }
            Tok::Num(v) => Item::Scalar(v),
            Tok::Word(w) => Item::Word(w),
            Tok::Str(w) => Item::Str(w),
            Tok::Close | Tok::BClose | Tok::Semi => return None,
        })
    }
}

/// Parses text: body entries and top-level items (the list of a points/faces/boundary file).
pub fn parse(text: &str, file: Option<&Path>) -> (Dict, Vec<Item>) {
    let toks = lex(text);
    let file = file.map(|f| Arc::new(f.to_path_buf()));
    let mut p = P {
        t: &toks,
        i: 0,
        file: file.clone(),
        top: true,
    };
    let mut body = Dict::new(Pos::new(file, 1, 1));
    let mut items = Vec::new();
    while p.i < toks.len() {
        match &toks[p.i].0 {
            Tok::Word(w) if w == "FoamFile" => {
                p.i += 2;
                let pos = p.pos();
                let _ = p.dict_body(pos);
            }
            Tok::Word(_) => {
                // An entry: reuse the dict parser for one entry.
                let pos = p.pos();
                let one = {
                    let start = p.i;
                    let mut depth = 0i32;
                    let mut j = start + 1;
                    while j < toks.len() {
                        match toks[j].0 {
                            Tok::Open | Tok::BOpen => depth += 1,
                            Tok::Close | Tok::BClose => {
                                depth -= 1;
                                if depth == 0 && matches!(toks[j].0, Tok::BClose) {
                                    j += 1;
                                    break;
                                }
                            }
                            Tok::Semi if depth == 0 => {
                                j += 1;
                                break;
                            }
                            _ => {}
                        }
                        j += 1;
                    }
                    let mut q = P {
                        t: &toks[start..j],
                        i: 0,
                        file: p.file.clone(),
                        top: false,
                    };
                    p.i = j;
                    q.dict_body(pos)
                };
                for e in one.entries {
                    body.merge_entry(e);
                }
            }
            _ => {
                if let Some(it) = p.item() {
                    items.push(it);
                }
            }
        }
    }
    (body, items)
}

/// Reads a file (gzip-compressed if it ends in `.gz`).
pub fn read(path: &Path) -> (Dict, Vec<Item>) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let text = if path.extension().is_some_and(|e| e == "gz") {
        use std::io::Read;
        let mut s = String::new();
        flate2::read::GzDecoder::new(&bytes[..])
            .read_to_string(&mut s)
            .expect("gunzip");
        s
    } else {
        String::from_utf8_lossy(&bytes).into_owned()
    };
    parse(&text, Some(path))
}
