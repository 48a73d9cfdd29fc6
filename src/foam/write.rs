//! Writing files in OpenFOAM's own style: banner, FoamFile header, 16-column keyword alignment,
//! four-space indentation, long lists one element per line with their size, `N{value}` uniform lists,
//! writePrecision, ASCII or binary, optional gzip, atomically.
//!
//! A list is written with its count, and in binary when the format is binary, exactly where the parser
//! reads counted (and binary) lists: after a `List<T>` word, at the top level of a file, and inside a
//! counted list. Parsing what this module writes gives the same value tree.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::error::{FoamError, FoamResult};
use super::file::FoamFile;
use super::parse::{Arch, Elem};
use super::value::{Dict, Dims, Entry, Item, Key, List, Value};

/// ASCII or binary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Format {
    /// Text.
    #[default]
    Ascii,
    /// Raw little-endian numeric lists (`arch "LSB;label=32;scalar=64"`).
    Binary,
}

/// How to write.
#[derive(Clone, Copy, Debug)]
pub struct WriteOptions {
    /// ASCII or binary.
    pub format: Format,
    /// Significant digits for scalars (controlDict `writePrecision`, default 6); 0 writes the shortest
    /// text that reads back to the same number.
    pub precision: usize,
    /// gzip the file (`writeCompression on`); the name gets `.gz`.
    pub compress: bool,
}

impl Default for WriteOptions {
    fn default() -> Self {
        WriteOptions {
            format: Format::Ascii,
            precision: 6,
            compress: false,
        }
    }
}

impl WriteOptions {
    /// Options that lose nothing: ASCII, shortest round-trip numbers.
    pub fn exact() -> Self {
        WriteOptions {
            precision: 0,
            ..Default::default()
        }
    }
}

const BANNER: &str = r"/*--------------------------------*- C++ -*----------------------------------*\
| =========                 |                                                 |
| \\      /  F ield         | OpenFOAM: The Open Source CFD Toolbox           |
|  \\    /   O peration     | Version:  v1912                                 |
|   \\  /    A nd           | Website:  www.openfoam.com                      |
|    \\/     M anipulation  | Written by coarsefoam                           |
\*---------------------------------------------------------------------------*/
";
const SEPARATOR: &str =
    "// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //\n";
const FOOTER: &str =
    "// ************************************************************************* //\n";

/// Lists longer than this are written one element per line (OpenFOAM's `shortListLen`).
const SHORT_LIST: usize = 10;

/// Formats a scalar as C's `%.{p}g` does (`p` = 0: shortest round-trip digits).
pub fn fmt_scalar(x: f64, p: usize, out: &mut String) {
    use std::fmt::Write as _;
    if x.is_nan() {
        out.push_str("nan");
        return;
    }
    if x.is_infinite() {
        out.push_str(if x > 0.0 { "inf" } else { "-inf" });
        return;
    }
    if x == 0.0 {
        out.push_str(if x.is_sign_negative() { "-0" } else { "0" });
        return;
    }
    // Format into a stack buffer (no allocation): mantissa digits and a decimal exponent.
    let mut buf = [0u8; 64];
    let len = {
        let mut cur = std::io::Cursor::new(&mut buf[..]);
        let r = if p == 0 {
            std::io::Write::write_fmt(&mut cur, format_args!("{x:e}"))
        } else {
            std::io::Write::write_fmt(&mut cur, format_args!("{:.*e}", p - 1, x))
        };
        if r.is_err() {
            let _ = write!(out, "{x}");
            return;
        }
        cur.position() as usize
    };
    let text = &buf[..len];
    let epos = text.iter().position(|&c| c == b'e').unwrap_or(len);
    let exp: i32 = std::str::from_utf8(&text[(epos + 1).min(len)..])
        .ok()
        .and_then(|t| t.parse().ok())
        .unwrap_or(0);
    let mant = &text[..epos];
    let (neg, mant) = match mant.first() {
        Some(b'-') => (true, &mant[1..]),
        _ => (false, mant),
    };
    let mut digits = [0u8; 64];
    let mut nd = 0;
    for &c in mant {
        if c != b'.' {
            digits[nd] = c;
            nd += 1;
        }
    }
    while nd > 1 && digits[nd - 1] == b'0' {
        nd -= 1;
    }
    let digits = std::str::from_utf8(&digits[..nd]).unwrap_or("0");
    let prec = if p == 0 { digits.len().max(6) } else { p } as i32;
    if neg {
        out.push('-');
    }
    if exp < -4 || exp >= prec {
        out.push_str(&digits[..1]);
        if digits.len() > 1 {
            out.push('.');
            out.push_str(&digits[1..]);
        }
        out.push('e');
        out.push(if exp < 0 { '-' } else { '+' });
        let ea = exp.unsigned_abs();
        if ea < 10 {
            out.push('0');
        }
        let _ = write!(out, "{ea}");
    } else if exp < 0 {
        out.push_str("0.");
        for _ in 0..(-exp - 1) {
            out.push('0');
        }
        out.push_str(digits);
    } else {
        let int_len = exp as usize + 1;
        if digits.len() <= int_len {
            out.push_str(digits);
            for _ in digits.len()..int_len {
                out.push('0');
            }
        } else {
            out.push_str(&digits[..int_len]);
            out.push('.');
            out.push_str(&digits[int_len..]);
        }
    }
}

fn word_needs_quotes(w: &str) -> bool {
    w.is_empty()
        || w.bytes().any(super::lex::is_delim)
        || super::lex::classify_number(w.as_bytes()).is_some()
        || super::lex::word_len(w.as_bytes()) != w.len()
        || w.starts_with(['$', '#', '(', ')'])
}

struct W<'o> {
    out: Vec<u8>,
    s: String,
    opts: &'o WriteOptions,
    arch: Arch,
    top: (Option<Elem>, Option<Elem>),
}

impl W<'_> {
    fn flush(&mut self) {
        self.out.extend_from_slice(self.s.as_bytes());
        self.s.clear();
    }

    fn indent(&mut self, level: usize) {
        // Capped, so that a deeply nested file does not write a quadratic amount of indentation.
        for _ in 0..level.min(MAX_INDENT) {
            self.s.push_str("    ");
        }
    }

    fn num(&mut self, x: f64) {
        fmt_scalar(x, self.opts.precision, &mut self.s);
    }

    fn label(&mut self, v: i64) {
        use std::fmt::Write as _;
        let _ = write!(self.s, "{v}");
    }

    fn key(&mut self, k: &Key) {
        match k {
            Key::Pattern(p) => {
                self.s.push('"');
                self.s.push_str(&p.replace('"', "\\\""));
                self.s.push('"');
            }
            Key::Word(w) if word_needs_quotes(w) && !w.starts_with('#') => {
                self.s.push('"');
                self.s.push_str(w);
                self.s.push('"');
            }
            Key::Word(w) => self.s.push_str(w),
        }
    }

    fn dict_body(&mut self, d: &Dict, level: usize, top: bool) {
        for (i, e) in d.entries.iter().enumerate() {
            if top && i > 0 {
                self.s.push('\n');
            }
            self.entry(e, level, 16);
        }
    }

    fn entry(&mut self, e: &Entry, level: usize, width: usize) {
        self.indent(level);
        let start = self.s.len();
        self.key(&e.key);
        match &e.value {
            Value::Dict(d) => {
                self.s.push('\n');
                self.indent(level);
                self.s.push_str("{\n");
                self.dict_body(d, level + 1, false);
                self.indent(level);
                self.s.push_str("}\n");
            }
            Value::Stream(items) => {
                if e.key.as_str().starts_with("#include") {
                    for it in items {
                        self.s.push(' ');
                        if let Item::Word(w) = it {
                            self.s.push_str(w);
                        }
                    }
                    self.s.push('\n');
                    return;
                }
                if !items.is_empty() {
                    let klen = self.s.len() - start;
                    let pad = if klen < width - 1 { width - klen } else { 1 };
                    for _ in 0..pad {
                        self.s.push(' ');
                    }
                }
                self.stream(items, level);
                self.s.push_str(";\n");
            }
        }
    }

    fn stream(&mut self, items: &[Item], level: usize) {
        let mut prev_elem: Option<Option<Elem>> = None;
        for (i, it) in items.iter().enumerate() {
            if i > 0 {
                self.s.push(' ');
            }
            match (it, prev_elem) {
                (Item::List(l), Some(elem)) => self.list(l, level, true, elem, None),
                // A word list first in a value is written with its size, as OpenFOAM writes
                // wordLists (`inGroups 1(wall);`); the parser reads it back the same.
                (Item::List(List::Items(v)), None)
                    if i == 0
                        && !v.is_empty()
                        && v.len() <= SHORT_LIST
                        && v.iter().all(|x| matches!(x, Item::Word(_))) =>
                {
                    self.label(v.len() as i64);
                    self.item(it, level);
                }
                // An integral scalar first in a stream and followed by a list would read back as
                // that list's count (`3 (a b c)`): write it so that it reads as a scalar (`3.0`).
                (Item::Scalar(x), None)
                    if i == 0 && matches!(items.get(1), Some(Item::List(_))) =>
                {
                    let at = self.s.len();
                    self.num(*x);
                    let text = &self.s[at..];
                    if text.bytes().all(|b| b.is_ascii_digit() || b == b'-') {
                        self.s.push_str(".0");
                    }
                }
                // A list first in a stream is written without a count unless it must be counted.
                _ => self.item(it, level),
            }
            prev_elem = match it {
                Item::Word(w) => w
                    .strip_prefix("List<")
                    .and_then(|r| r.strip_suffix('>'))
                    .map(Elem::from_type_name),
                _ => None,
            };
        }
    }

    fn item(&mut self, it: &Item, level: usize) {
        match it {
            Item::Word(w) => self.s.push_str(w),
            Item::Str(t) => {
                self.s.push('"');
                self.s.push_str(&t.replace('"', "\\\""));
                self.s.push('"');
            }
            Item::Label(v) => self.label(*v),
            Item::Scalar(x) => {
                self.num(*x);
                // A scalar must read back as a scalar only where it matters; numbers compare by value.
            }
            Item::Dims(Dims::Numeric(v)) => {
                self.s.push('[');
                for (k, x) in v.iter().enumerate() {
                    if k > 0 {
                        self.s.push(' ');
                    }
                    fmt_scalar(*x, 0, &mut self.s);
                }
                self.s.push(']');
            }
            Item::Dims(Dims::Symbolic(t)) => {
                self.s.push('[');
                self.s.push_str(t);
                self.s.push(']');
            }
            Item::List(l) => self.list(l, level, false, None, None),
            Item::Dict(d) => {
                self.s.push('\n');
                self.indent(level);
                self.s.push_str("{\n");
                self.dict_body(d, level + 1, false);
                self.indent(level);
                self.s.push('}');
            }
            Item::Verbatim(t) => {
                self.s.push_str("#{");
                self.s.push_str(t);
                self.s.push_str("#}");
            }
            Item::Punct(c) => self.s.push(*c),
        }
    }

    /// Writes a list; `counted`: a context where the parser reads `N(`; `elem`: its contiguous type
    /// there (binary when the format is binary); `inner`: type of counted sublists.
    fn list(
        &mut self,
        l: &List,
        level: usize,
        counted: bool,
        elem: Option<Elem>,
        inner: Option<Elem>,
    ) {
        let n = l.len();
        if let List::Uniform { count, value } = l {
            self.label(*count as i64);
            self.s.push('{');
            self.item(value, level);
            self.s.push('}');
            return;
        }
        let binary = self.opts.format == Format::Binary && counted;
        if binary
            && let Some(e) = elem
            && self.binary_list(l, e)
        {
            return;
        }
        let simple = matches!(l, List::Labels(_) | List::Scalars(_))
            || matches!(l, List::Items(v) if v.iter().all(|i| !matches!(i, Item::List(_) | Item::Dict(_))));
        let has_dict = matches!(l, List::Items(v) if v.iter().any(|i| matches!(i, Item::Dict(_))));
        let long = n > SHORT_LIST || has_dict || (!simple && n > 1 && counted);
        if counted {
            self.label(super::parse::logical_len(l) as i64);
        }
        if !long {
            self.s.push('(');
            self.elements(l, level, " ", counted, inner);
            self.s.push(')');
            return;
        }
        while self.s.ends_with(' ') {
            self.s.pop();
        }
        self.s.push('\n');
        self.indent(level);
        self.s.push_str("(\n");
        if has_dict {
            if let List::Items(v) = l {
                for it in v {
                    match it {
                        Item::Dict(d) => {
                            self.s.push('\n');
                            self.indent(level + 1);
                            self.s.push_str("{\n");
                            self.dict_body(d, level + 2, false);
                            self.indent(level + 1);
                            self.s.push_str("}\n");
                        }
                        other => {
                            self.indent(level + 1);
                            self.item(other, level + 1);
                        }
                    }
                }
                if !matches!(v.last(), Some(Item::Dict(_))) {
                    self.s.push('\n');
                }
            }
        } else {
            self.elements(l, level, "\n", counted, inner);
            self.s.push('\n');
        }
        self.indent(level);
        self.s.push(')');
    }

    fn elements(&mut self, l: &List, level: usize, sep: &str, counted: bool, inner: Option<Elem>) {
        match l {
            List::Labels(v) => {
                for (k, x) in v.iter().enumerate() {
                    if k > 0 {
                        self.s.push_str(sep);
                    }
                    self.label(*x);
                }
            }
            List::Scalars(v) => {
                for (k, x) in v.iter().enumerate() {
                    if k > 0 {
                        self.s.push_str(sep);
                    }
                    self.num(*x);
                }
            }
            List::Tuples { width, data } => {
                for (k, t) in data.chunks(*width).enumerate() {
                    if k > 0 {
                        self.s.push_str(sep);
                    }
                    self.s.push('(');
                    for (j, x) in t.iter().enumerate() {
                        if j > 0 {
                            self.s.push(' ');
                        }
                        self.num(*x);
                    }
                    self.s.push(')');
                    if self.s.len() > 1 << 16 {
                        self.flush();
                    }
                }
            }
            List::Ragged { offsets, data } => {
                for k in 0..offsets.len().saturating_sub(1) {
                    if k > 0 {
                        self.s.push_str(sep);
                    }
                    let sub = List::Labels(data[offsets[k]..offsets[k + 1]].to_vec());
                    if counted && inner.is_some() && self.opts.format == Format::Binary {
                        self.list(&sub, level + 1, true, inner, None);
                    } else {
                        if counted && inner.is_some() {
                            self.label(sub.len() as i64);
                        }
                        self.s.push('(');
                        self.elements(&sub, level, " ", false, None);
                        self.s.push(')');
                    }
                    if self.s.len() > 1 << 16 {
                        self.flush();
                    }
                }
            }
            List::Items(v) => {
                for (k, it) in v.iter().enumerate() {
                    if k > 0 {
                        self.s.push_str(sep);
                    }
                    match it {
                        Item::List(sub) if counted && inner.is_some() => {
                            self.list(sub, level + 1, true, inner, None)
                        }
                        _ => self.item(it, level + 1),
                    }
                }
            }
            List::Uniform { .. } => {}
        }
    }

    /// The parcel records of a `Cloud<...>` file, one per line (raw `(bytes)` in binary).
    fn cloud_list(&mut self, v: &[Item], rec: super::parse::CloudRecord) {
        let k = rec.items();
        let n = v.len() / k;
        self.label(n as i64);
        self.s.push_str("\n(\n");
        for r in v.chunks(k) {
            if self.opts.format == Format::Binary {
                let mut bytes = Vec::with_capacity(8 * k + 8);
                if let Some(Item::List(l)) = r.first() {
                    for x in l.to_scalars().unwrap_or_default() {
                        bytes.extend_from_slice(&x.to_le_bytes());
                    }
                }
                for it in &r[1..] {
                    bytes.extend_from_slice(&(it.as_i64().unwrap_or(0) as i32).to_le_bytes());
                }
                self.s.push('(');
                self.flush();
                self.out.extend_from_slice(&bytes);
                self.s.push_str(")\n");
            } else {
                for (j, it) in r.iter().enumerate() {
                    if j > 0 {
                        self.s.push(' ');
                    }
                    self.item(it, 0);
                }
                self.s.push('\n');
            }
            if self.s.len() > 1 << 16 {
                self.flush();
            }
        }
        self.s.push(')');
    }

    /// Writes `(` raw bytes `)`; false if the list does not hold that element type.
    fn binary_list(&mut self, l: &List, e: Elem) -> bool {
        let data: Vec<u8> = match (e, l) {
            (Elem::Label, _) => match l.to_labels() {
                Some(v) => v.iter().flat_map(|&x| (x as i32).to_le_bytes()).collect(),
                None => return false,
            },
            (Elem::Scalar, _) => match l.to_scalars() {
                Some(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
                None => return false,
            },
            (Elem::Tuple(w), _) => match l.to_tuples(w) {
                Some(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
                None => return false,
            },
        };
        let _ = self.arch;
        self.label(l.len() as i64);
        self.s.push('(');
        self.flush();
        self.out.extend_from_slice(&data);
        self.s.push(')');
        true
    }
}

/// Indentation levels written (deeper levels are written at this one).
const MAX_INDENT: usize = 32;

/// The file's bytes, rendered on a stack deep enough for any nesting the parser accepts.
fn render(file: &FoamFile, opts: &WriteOptions) -> Vec<u8> {
    super::parse::on_deep_stack(|_| render_here(file, opts))
}

fn render_here(file: &FoamFile, opts: &WriteOptions) -> Vec<u8> {
    let mut w = W {
        out: Vec::new(),
        s: String::new(),
        opts,
        arch: Arch::default(),
        top: (None, None),
    };
    if let Some(h) = &file.header {
        w.s.push_str(BANNER);
        let mut h = h.clone();
        let binary = opts.format == Format::Binary;
        set_word(&mut h, "format", if binary { "binary" } else { "ascii" });
        if binary && h.get_exact("arch").is_none() {
            let at = h
                .entries
                .iter()
                .position(|e| e.key.as_str() == "format")
                .map_or(0, |i| i + 1);
            h.entries.insert(
                at,
                Entry {
                    key: Key::Word("arch".into()),
                    value: Value::Stream(vec![Item::Str("LSB;label=32;scalar=64".into())]),
                    pos: Default::default(),
                },
            );
        }
        if let Ok(class) = h.word("class") {
            w.top = Elem::from_class(class);
        }
        if let Some(e) = h.get_exact_mut("version") {
            e.value = Value::Stream(vec![Item::Word("2.0".into())]);
        }
        w.s.push_str("FoamFile\n{\n");
        for e in &h.entries {
            w.entry(e, 1, 12);
        }
        w.s.push_str("}\n");
        w.s.push_str(SEPARATOR);
        w.s.push('\n');
    }
    w.dict_body(&file.body, 0, true);
    let (elem, inner) = w.top;
    let cloud = file
        .header
        .as_ref()
        .filter(|h| h.word("class").is_ok_and(|c| c.starts_with("Cloud<")))
        .and_then(|h| h.word("object").ok())
        .and_then(super::parse::CloudRecord::for_object);
    // OpenFOAM leaves two blank lines around a top-level list of values, one around a list of
    // dictionaries (the boundary file).
    let dict_list = file.items.iter().any(
        |i| matches!(i, Item::List(List::Items(v)) if v.iter().any(|x| matches!(x, Item::Dict(_)))),
    );
    for (k, it) in file.items.iter().enumerate() {
        if k > 0 || !file.body.entries.is_empty() || !dict_list {
            w.s.push('\n');
        }
        match (it, cloud) {
            (Item::List(List::Items(v)), Some(rec)) => w.cloud_list(v, rec),
            (Item::List(l), _) => {
                w.list(l, 0, true, elem, inner);
            }
            (other, _) => w.item(other, 0),
        }
        w.s.push('\n');
    }
    if file.header.is_some() {
        w.s.push('\n');
        if !dict_list {
            w.s.push('\n');
        }
        w.s.push_str(FOOTER);
    }
    w.flush();
    w.out
}

fn set_word(d: &mut Dict, key: &str, value: &str) {
    let v = Value::Stream(vec![Item::Word(value.into())]);
    match d.get_exact_mut(key) {
        Some(e) => e.value = v,
        None => d.entries.push(Entry {
            key: Key::Word(key.into()),
            value: v,
            pos: Default::default(),
        }),
    }
}

/// The file as text (binary lists, if any, are written as text).
pub fn to_string(file: &FoamFile, opts: &WriteOptions) -> String {
    let o = WriteOptions {
        format: Format::Ascii,
        ..*opts
    };
    String::from_utf8_lossy(&render(file, &o)).into_owned()
}

/// The file as bytes in the chosen format (not compressed).
pub fn to_bytes(file: &FoamFile, opts: &WriteOptions) -> Vec<u8> {
    render(file, opts)
}

/// True if `path` lies inside a time directory being written (`.<time>.partial`, see
/// `case::time::TimeDir`), which becomes visible as a whole when it is committed.
fn inside_partial_dir(path: &Path) -> bool {
    path.ancestors().skip(1).any(|a| {
        a.file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.starts_with('.') && n.ends_with(".partial"))
    })
}

/// Writes bytes to `path` through a temporary sibling, flushed to disk, and a rename, so a reader
/// never sees a half-written file. Inside a partial time directory the file is written directly: the
/// directory is the atomic unit there, and its commit flushes all its files at once.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> FoamResult<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)
        .map_err(|e| FoamError::file(dir, format!("cannot create directory: {e}")))?;
    if inside_partial_dir(path) {
        return std::fs::write(path, bytes)
            .map_err(|e| FoamError::file(path, format!("cannot write: {e}")));
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let res = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    res.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        FoamError::file(path, format!("cannot write: {e}"))
    })
}

/// Writes `file` to `path` (plus `.gz` when compressing) atomically. Returns the path written.
pub fn write_file(path: &Path, file: &FoamFile, opts: &WriteOptions) -> FoamResult<PathBuf> {
    let bytes = render(file, opts);
    if opts.compress {
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
        gz.write_all(&bytes)
            .and_then(|_| gz.try_finish())
            .map_err(|e| FoamError::file(path, format!("gzip failed: {e}")))?;
        let data = gz
            .finish()
            .map_err(|e| FoamError::file(path, format!("gzip failed: {e}")))?;
        let mut p = path.as_os_str().to_os_string();
        p.push(".gz");
        let p = PathBuf::from(p);
        write_atomic(&p, &data)?;
        Ok(p)
    } else {
        write_atomic(path, &bytes)?;
        Ok(path.to_path_buf())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn g(x: f64, p: usize) -> String {
        let mut s = String::new();
        fmt_scalar(x, p, &mut s);
        s
    }

    #[test]
    fn scalars_like_printf_g() {
        assert_eq!(g(1e-5, 6), "1e-05");
        assert_eq!(g(0.001, 6), "0.001");
        assert_eq!(g(1234567.0, 6), "1.23457e+06");
        assert_eq!(g(123456.0, 6), "123456");
        assert_eq!(g(0.1, 6), "0.1");
        assert_eq!(g(-2.5, 6), "-2.5");
        assert_eq!(g(1.0, 6), "1");
        assert_eq!(g(100.0, 6), "100");
        assert_eq!(g(0.000123456789, 6), "0.000123457");
        assert_eq!(g(0.1 + 0.2, 0), "0.30000000000000004");
        assert_eq!(g(1e20, 0), "1e+20");
        assert_eq!(g(1e-300, 0), "1e-300");
        assert_eq!(g(2e-5, 0), "2e-05");
    }
}
