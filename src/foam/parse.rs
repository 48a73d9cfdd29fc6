//! The parser: entries, dictionaries, token streams, lists (ASCII and binary), directives and macros.
//!
//! Counted lists `N( ... )` are recognised where OpenFOAM's typed readers expect them, because
//! a label before a list is otherwise ambiguous (`arc 0 3 (1 0 0)` is two labels and a point, not a
//! three-element list): after a `List<T>` word, at the top level of a file (the `points`, `faces`,
//! `owner` and `boundary` layouts), inside a counted list, and as the first token of an entry's value
//! when the count matches (`inGroups 1(wall);`). Elsewhere a label and a list stay two items.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::error::{FoamError, FoamResult};
use super::file::FoamFile;
use super::lex::{self, Tok};
use super::pos::Pos;
use super::value::{Dict, Dims, Entry, Item, Key, List, Value, value_bytes};

/// Element type of a contiguous binary list.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Elem {
    /// Integer labels.
    Label,
    /// Scalars.
    Scalar,
    /// Tuples of `n` scalars (vector 3, symmTensor 6, tensor 9, vector2D 2, sphericalTensor 1).
    Tuple(usize),
}

impl Elem {
    /// The element type of `List<T>`'s `T`, if it is contiguous.
    pub fn from_type_name(t: &str) -> Option<Elem> {
        Some(match t {
            "label" | "int" | "int32" | "int64" | "bool" => Elem::Label,
            "scalar" | "double" | "float" => Elem::Scalar,
            "vector" | "point" => Elem::Tuple(3),
            "vector2D" => Elem::Tuple(2),
            "symmTensor" => Elem::Tuple(6),
            "tensor" => Elem::Tuple(9),
            "sphericalTensor" => Elem::Tuple(1),
            _ => return None,
        })
    }

    /// Element type of a file's top-level list from its header class, and of the lists inside it.
    pub fn from_class(class: &str) -> (Option<Elem>, Option<Elem>) {
        match class {
            "labelList" | "labelField" | "faceCompactList" | "cellCompactList" => {
                (Some(Elem::Label), None)
            }
            "scalarField" | "scalarList" => (Some(Elem::Scalar), None),
            "vectorField" | "pointField" | "vectorList" => (Some(Elem::Tuple(3)), None),
            "symmTensorField" => (Some(Elem::Tuple(6)), None),
            "tensorField" => (Some(Elem::Tuple(9)), None),
            "faceList" | "cellList" | "labelListList" => (None, Some(Elem::Label)),
            _ => (None, None),
        }
    }
}

/// Binary layout of a file (`arch "LSB;label=32;scalar=64"`).
#[derive(Clone, Copy, Debug)]
pub struct Arch {
    /// Bytes per label (4 or 8).
    pub label: usize,
    /// Bytes per scalar (4 or 8).
    pub scalar: usize,
    /// Big-endian data.
    pub msb: bool,
}

impl Default for Arch {
    fn default() -> Self {
        Arch {
            label: 4,
            scalar: 8,
            msb: false,
        }
    }
}

impl Arch {
    /// Reads an `arch` string.
    pub fn parse(s: &str) -> Option<Arch> {
        let mut a = Arch::default();
        for part in s.split(';') {
            let part = part.trim();
            match part {
                "LSB" => a.msb = false,
                "MSB" => a.msb = true,
                "label=32" => a.label = 4,
                "label=64" => a.label = 8,
                "scalar=32" => a.scalar = 4,
                "scalar=64" => a.scalar = 8,
                "" => {}
                _ if part.starts_with("scalar=") || part.starts_with("label=") => return None,
                _ => {}
            }
        }
        Some(a)
    }

    fn elem_bytes(&self, e: Elem) -> usize {
        match e {
            Elem::Label => self.label,
            Elem::Scalar => self.scalar,
            Elem::Tuple(n) => n * self.scalar,
        }
    }
}

/// How a list is expected to look.
#[derive(Clone, Copy, Debug, Default)]
struct ListCtx {
    /// Counted lists inside are real counted lists (`4(0 1 2 3)`).
    counted_inside: bool,
    /// Contiguous element type of this list (binary payload when the file is binary).
    elem: Option<Elem>,
    /// Element type of counted lists inside this one.
    inner: Option<Elem>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum InputMode {
    Merge,
    Overwrite,
    Protect,
    Error,
}

/// State shared across included files: the stack of dictionaries being built, for macro lookup, and
/// the budgets that keep a hostile file from exhausting the stack, the memory or the time.
struct Ctx {
    scopes: Vec<Dict>,
    depth: usize,
    mode: InputMode,
    case_root: Option<PathBuf>,
    /// Dictionaries and lists open now (across included files).
    nesting: usize,
    /// The nesting limit was hit: a speculative parse must not retry another reading.
    too_deep: bool,
    /// Bytes copied by macro expansions so far.
    expanded: usize,
    /// Files included so far.
    includes: usize,
    /// Canonical paths of the files being read, outermost first (include cycles).
    reading: Vec<PathBuf>,
    /// Canonical folders whose files may be quoted in errors: the case and OpenFOAM's etc.
    trusted: Vec<PathBuf>,
}

impl Ctx {
    fn is_trusted(&self, canonical: &Path) -> bool {
        self.trusted.iter().any(|r| canonical.starts_with(r))
    }
}

/// One source text being parsed.
struct Parser<'a> {
    src: &'a [u8],
    pos: usize,
    file: Option<Arc<PathBuf>>,
    line_starts: Vec<usize>,
    /// Characters before each [`CHAR_BLOCK`]-byte block of the source.
    char_blocks: Vec<usize>,
    binary: bool,
    arch: Arch,
    top_ctx: ListCtx,
    /// A `Cloud<...>` file: its top-level list counts parcel records, not tokens.
    cloud: Option<Option<CloudRecord>>,
    /// The file is outside the case and OpenFOAM's etc: errors give place and reason only.
    foreign: bool,
}

/// The binary record of a parcel in a `Cloud<...>` file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CloudRecord {
    /// Scalars first, as one list: the position (3) or barycentric coordinates (4).
    pub scalars: usize,
    /// Then labels: `celli` (1) or `celli tetFacei tetPti` (3).
    pub labels: usize,
}

impl CloudRecord {
    /// The record layout of a lagrangian `positions` or `coordinates` file, from its object name.
    pub fn for_object(object: &str) -> Option<CloudRecord> {
        match object {
            "positions" => Some(CloudRecord {
                scalars: 3,
                labels: 1,
            }),
            "coordinates" => Some(CloudRecord {
                scalars: 4,
                labels: 3,
            }),
            _ => None,
        }
    }

    /// Tokens per record in the value tree (one list, then the labels).
    pub fn items(&self) -> usize {
        1 + self.labels
    }
}

const MAX_INCLUDE_DEPTH: usize = 32;

/// Dictionaries and lists nested inside each other (OpenFOAM v1912's foamDictionary reads 8878
/// nested dictionaries on an 8 MiB stack, and untyped lists of any depth as flat token streams).
pub const MAX_NESTING: usize = 100_000;

/// Bytes that the macro expansions (`$var`) of one file and its includes may copy: a few `$a $a`
/// lines can otherwise double a value dozens of times.
pub const MAX_EXPANDED_BYTES: usize = 256 << 20;

/// Files one file may include, directly or not (an include fan-out re-reads files exponentially).
pub const MAX_INCLUDES: usize = 10_000;

/// Longest `$variable` name (a dotted scope path is searched at every dot).
const MAX_MACRO_NAME: usize = 4096;

/// Stack for the parser's thread: enough for [`MAX_NESTING`] levels of its recursion (about 2 KiB a
/// level in a release build, measured; unoptimised builds use several times more). Only the pages
/// used are ever touched.
const PARSE_STACK_BYTES: usize = if cfg!(debug_assertions) {
    4 << 30
} else {
    512 << 20
};

/// Constructs that are refused with an "unsupported" error.
const UNSUPPORTED: &[&str] = &[
    "codeStream",
    "calc",
    "eval",
    "if",
    "ifeq",
    "ifdef",
    "ifndef",
    "else",
    "elif",
    "endif",
    "negEntry",
];

/// Bytes of a source line shown either side of an error.
const SOURCE_WINDOW: usize = 80;

/// Characters in UTF-8 bytes (invalid bytes count one each, as the lossy decoding shows them).
fn utf8_chars(b: &[u8]) -> usize {
    b.iter().filter(|&&c| c & 0xC0 != 0x80).count()
}

/// Block size of the character prefix counts.
const CHAR_BLOCK: usize = 4096;

/// Characters before each block of [`CHAR_BLOCK`] bytes.
fn char_blocks(src: &[u8]) -> Vec<usize> {
    let mut v = Vec::with_capacity(src.len() / CHAR_BLOCK + 1);
    let mut n = 0;
    v.push(0);
    for b in src.chunks(CHAR_BLOCK) {
        n += utf8_chars(b);
        v.push(n);
    }
    v
}

fn line_starts(src: &[u8]) -> Vec<usize> {
    let mut v = Vec::with_capacity(src.len() / 40 + 1);
    v.push(0);
    v.extend(memchr::memchr_iter(b'\n', src).map(|i| i + 1));
    v
}

impl<'a> Parser<'a> {
    fn new(src: &'a [u8], file: Option<Arc<PathBuf>>) -> Self {
        Parser {
            src,
            pos: 0,
            file,
            line_starts: line_starts(src),
            char_blocks: char_blocks(src),
            binary: false,
            arch: Arch::default(),
            top_ctx: ListCtx::default(),
            cloud: None,
            foreign: false,
        }
    }

    /// Characters before byte `off`.
    fn chars_before(&self, off: usize) -> usize {
        let k = off / CHAR_BLOCK;
        self.char_blocks[k] + utf8_chars(&self.src[k * CHAR_BLOCK..off])
    }

    /// Enters a dictionary or list opened at `open`; refused beyond [`MAX_NESTING`].
    fn enter(&self, ctx: &mut Ctx, open: usize) -> FoamResult<()> {
        if ctx.nesting >= MAX_NESTING {
            ctx.too_deep = true;
            return Err(self.err_at(
                open,
                format!("dictionaries and lists nested deeper than {MAX_NESTING} levels"),
            ));
        }
        ctx.nesting += 1;
        Ok(())
    }

    /// Bytes of the source after `off`.
    fn left(&self, off: usize) -> usize {
        self.src.len().saturating_sub(off)
    }

    fn pos_at(&self, off: usize) -> Pos {
        let line = match self.line_starts.binary_search(&off) {
            Ok(i) => i,
            Err(i) => i - 1,
        };
        let start = self.line_starts[line];
        let end = off.min(self.src.len());
        // Columns count characters, from per-block prefix counts, so that an error or entry on a
        // long line costs at most a block, not the line (a one-line file would be quadratic).
        let col = self.chars_before(end) - self.chars_before(start) + 1;
        let mut p = Pos::new(self.file.clone(), line as u32 + 1, col as u32);
        p.foreign = self.foreign;
        p
    }

    /// The line around `off` (at most [`SOURCE_WINDOW`] bytes either side) and the column of `off`
    /// in it.
    fn source_line(&self, off: usize) -> (String, usize) {
        let line = match self.line_starts.binary_search(&off) {
            Ok(i) => i,
            Err(i) => i - 1,
        };
        let off = off.min(self.src.len());
        let start = self.line_starts[line].max(off.saturating_sub(SOURCE_WINDOW));
        let end = self
            .line_starts
            .get(line + 1)
            .copied()
            .unwrap_or(self.src.len())
            .min(off + SOURCE_WINDOW);
        let text = String::from_utf8_lossy(&self.src[start..end])
            .trim_end()
            .to_string();
        (text, utf8_chars(&self.src[start..off]) + 1)
    }

    fn err_at(&self, off: usize, msg: impl Into<String>) -> FoamError {
        let (text, col) = self.source_line(off);
        FoamError::at(&self.pos_at(off), msg).with_source_line(text, col)
    }

    fn skip_ws(&mut self) -> FoamResult<()> {
        match lex::skip_ws(&self.src[self.pos..]) {
            Ok(rest) => {
                self.pos = self.src.len() - rest.len();
                Ok(())
            }
            Err(k) => Err(self.err_at(self.pos + k, "unterminated comment: '/*' without '*/'")),
        }
    }

    /// The next token and its start offset, without consuming it.
    fn peek(&mut self) -> FoamResult<(Tok<'a>, usize, usize)> {
        self.skip_ws()?;
        let start = self.pos;
        let src: &'a [u8] = self.src;
        match lex::token(&src[start..]) {
            Ok((t, n)) => Ok((t, start, n)),
            Err(m) => Err(self.err_at(start, m)),
        }
    }

    fn next(&mut self) -> FoamResult<(Tok<'a>, usize)> {
        let (t, start, n) = self.peek()?;
        self.pos = start + n;
        Ok((t, start))
    }

    // ---------------------------------------------------------------- dictionaries

    /// Parses entries into the innermost scope until `}` (when `closing` is the brace's offset) or EOF.
    /// At the top level of a file, returns the top-level items that are not entries.
    fn entries(
        &mut self,
        ctx: &mut Ctx,
        closing: Option<usize>,
        top: bool,
    ) -> FoamResult<Vec<Item>> {
        loop {
            let (tok, start, len) = self.peek()?;
            match tok {
                Tok::Eof => {
                    if let Some(open) = closing {
                        return Err(self.err_at(
                            open,
                            "unclosed '{': end of file reached before the matching '}'",
                        ));
                    }
                    return Ok(Vec::new());
                }
                Tok::Punct(b'}') => {
                    if closing.is_some() {
                        self.pos = start + len;
                        return Ok(Vec::new());
                    }
                    return Err(self.err_at(start, "unexpected '}' without a matching '{'"));
                }
                Tok::Punct(b';') => {
                    self.pos = start + len;
                }
                Tok::Punct(b'{') => {
                    // A stray anonymous block: OpenFOAM skips it.
                    self.pos = start + len;
                    self.sub_dict(ctx, start)?;
                }
                Tok::Directive(name) => {
                    self.pos = start + len;
                    self.directive(ctx, name, start)?;
                }
                Tok::Macro(name) => {
                    self.pos = start + len;
                    self.dict_level_macro(ctx, name, start)?;
                }
                Tok::Word(w) => {
                    self.pos = start + len;
                    let key = Key::Word(w.to_string());
                    self.entry(ctx, key, start)?;
                    if top && w == "FoamFile" {
                        self.apply_header(ctx)?;
                    }
                }
                Tok::Str(s) => {
                    self.pos = start + len;
                    let key = if s.chars().any(|c| "()|*+?[]^$\\{}".contains(c)) {
                        Key::Pattern(s)
                    } else {
                        Key::Word(s)
                    };
                    self.entry(ctx, key, start)?;
                }
                Tok::Label(_) | Tok::Scalar(_) | Tok::Punct(b'(') if top => {
                    return self.top_items(ctx);
                }
                Tok::VerbatimOpen => {
                    return Err(self.err_at(start, "a verbatim block '#{' cannot be a keyword"));
                }
                _ => {
                    let what = String::from_utf8_lossy(&self.src[start..start + len.max(1)]);
                    return Err(self.err_at(start, format!("expected a keyword, found '{what}'")));
                }
            }
        }
    }

    fn apply_header(&mut self, ctx: &mut Ctx) -> FoamResult<()> {
        let Some(scope) = ctx.scopes.last() else {
            return Ok(());
        };
        let Some(h) = scope.get_exact("FoamFile").and_then(Entry::as_dict) else {
            return Ok(());
        };
        if let Ok(fmt) = h.word("format") {
            self.binary = fmt == "binary";
        }
        if let Some(e) = h.get_exact("arch")
            && let Ok([Item::Str(a) | Item::Word(a)]) = e.stream()
        {
            self.arch = Arch::parse(a).ok_or_else(|| {
                FoamError::at(
                    &e.pos,
                    format!("unsupported arch \"{a}\"; accepted: LSB|MSB;label=32|64;scalar=32|64"),
                )
            })?;
        }
        if let Ok(class) = h.word("class") {
            if class.starts_with("Cloud<") {
                self.cloud = Some(h.word("object").ok().and_then(CloudRecord::for_object));
            }
            let (elem, inner) = Elem::from_class(class);
            self.top_ctx = ListCtx {
                counted_inside: inner.is_some(),
                elem,
                inner,
            };
        }
        Ok(())
    }

    fn top_items(&mut self, ctx: &mut Ctx) -> FoamResult<Vec<Item>> {
        let mut items = Vec::new();
        loop {
            let (tok, start, len) = self.peek()?;
            match tok {
                Tok::Eof => return Ok(items),
                Tok::Label(n) => {
                    self.pos = start + len;
                    let (t2, s2, _) = self.peek()?;
                    if t2 == Tok::Punct(b'(') && self.cloud.is_some() {
                        items.push(Item::List(self.cloud_list(ctx, n, start, s2)?));
                    } else if t2 == Tok::Punct(b'(') {
                        let c = self.top_ctx;
                        items.push(Item::List(self.counted_list(ctx, n, start, s2, c, true)?));
                    } else {
                        // `N{value}` or a plain label.
                        self.pos = start;
                        self.item(ctx, &mut items, false)?;
                    }
                }
                Tok::Punct(b'(') => {
                    self.pos = start + len;
                    let c = self.top_ctx;
                    items.push(Item::List(self.list_body(ctx, start, None, c)?));
                }
                Tok::Punct(b';') => self.pos = start + len,
                _ => {
                    let mut out = Vec::new();
                    self.item(ctx, &mut out, false)?;
                    items.extend(out);
                }
            }
        }
    }

    fn insert(&mut self, ctx: &mut Ctx, entry: Entry, start: usize) -> FoamResult<()> {
        let mode = ctx.mode;
        let Some(scope) = ctx.scopes.last_mut() else {
            return Err(self.err_at(start, "internal error: no dictionary scope"));
        };
        let exists = scope.get_exact(entry.key.as_str()).is_some();
        match mode {
            InputMode::Merge => scope.merge_entry(entry),
            InputMode::Overwrite => scope.set_entry(entry),
            InputMode::Protect => {
                if !exists {
                    scope.entries.push(entry)
                }
            }
            InputMode::Error => {
                if exists {
                    return Err(self.err_at(
                        start,
                        format!(
                            "keyword '{}' is already defined (#inputMode error)",
                            entry.key.as_str()
                        ),
                    ));
                }
                scope.entries.push(entry)
            }
        }
        Ok(())
    }

    fn entry(&mut self, ctx: &mut Ctx, key: Key, start: usize) -> FoamResult<()> {
        let pos = self.pos_at(start);
        let (tok, s, len) = self.peek()?;
        if tok == Tok::Punct(b'{') {
            self.pos = s + len;
            let d = self.sub_dict(ctx, s)?;
            return self.insert(
                ctx,
                Entry {
                    key,
                    value: Value::Dict(d),
                    pos,
                },
                start,
            );
        }
        let mut stream = Vec::new();
        let mut first = true;
        loop {
            let (tok, s, len) = self.peek()?;
            match tok {
                Tok::Punct(b';') => {
                    self.pos = s + len;
                    break;
                }
                Tok::Eof | Tok::Punct(b'}') => {
                    return Err(self.err_at(
                        s,
                        format!(
                            "missing ';' after the value of keyword '{}' (started at line {})",
                            key.as_str(),
                            pos.line
                        ),
                    ));
                }
                _ => self.item(ctx, &mut stream, first)?,
            }
            first = false;
        }
        // `key $dict;` copies the dictionary.
        if let [Item::Dict(_)] = stream.as_slice()
            && let Some(Item::Dict(d)) = stream.pop()
        {
            return self.insert(
                ctx,
                Entry {
                    key,
                    value: Value::Dict(d),
                    pos,
                },
                start,
            );
        }
        self.insert(
            ctx,
            Entry {
                key,
                value: Value::Stream(stream),
                pos,
            },
            start,
        )
    }

    fn sub_dict(&mut self, ctx: &mut Ctx, open: usize) -> FoamResult<Dict> {
        self.enter(ctx, open)?;
        let saved_mode = ctx.mode;
        ctx.scopes.push(Dict::new(self.pos_at(open)));
        let r = self.entries(ctx, Some(open), false);
        let d = ctx.scopes.pop().unwrap_or_default();
        ctx.mode = saved_mode;
        ctx.nesting -= 1;
        r?;
        Ok(d)
    }

    // ---------------------------------------------------------------- streams and lists

    /// Parses one item (or a macro's expansion) onto `out`.
    fn item(&mut self, ctx: &mut Ctx, out: &mut Vec<Item>, stream_first: bool) -> FoamResult<()> {
        let (tok, start) = self.next()?;
        match tok {
            Tok::Word(w) => out.push(Item::Word(w.to_string())),
            Tok::Str(s) => out.push(Item::Str(s)),
            Tok::Scalar(x) => out.push(Item::Scalar(x)),
            Tok::Label(n) => {
                let (t2, s2, l2) = self.peek()?;
                let prev_type = match out.last() {
                    Some(Item::Word(w)) => list_type_elem(w),
                    _ => None,
                };
                match t2 {
                    Tok::Punct(b'(') if prev_type.is_some() => {
                        let c = ListCtx {
                            counted_inside: false,
                            elem: prev_type.flatten(),
                            inner: None,
                        };
                        out.push(Item::List(self.counted_list(ctx, n, start, s2, c, true)?));
                    }
                    Tok::Punct(b'(') if stream_first && n >= 0 => {
                        let save = self.pos;
                        let c = ListCtx {
                            counted_inside: true,
                            ..Default::default()
                        };
                        match self.counted_list(ctx, n, start, s2, c, false) {
                            Ok(l) => out.push(Item::List(l)),
                            Err(e) if ctx.too_deep => return Err(e),
                            Err(_) => {
                                self.pos = save;
                                out.push(Item::Label(n));
                            }
                        }
                    }
                    Tok::Punct(b'{') if n >= 0 => {
                        let save = self.pos;
                        self.pos = s2 + l2;
                        match self.uniform_list(ctx, n as usize) {
                            Ok(Some(l)) => out.push(Item::List(l)),
                            Err(e) if ctx.too_deep => return Err(e),
                            Ok(None) | Err(_) => {
                                self.pos = save;
                                out.push(Item::Label(n));
                            }
                        }
                    }
                    _ => out.push(Item::Label(n)),
                }
            }
            Tok::Punct(b'(') => {
                let l = self.list_body(ctx, start, None, ListCtx::default())?;
                out.push(Item::List(l));
            }
            Tok::Punct(b'[') => out.push(Item::Dims(self.dims(start)?)),
            Tok::Punct(b'{') => {
                let d = self.sub_dict(ctx, start)?;
                out.push(Item::Dict(d));
            }
            Tok::Punct(c) => {
                return Err(self.err_at(start, format!("unexpected '{}'", c as char)));
            }
            Tok::VerbatimOpen => {
                let body = &self.src[self.pos..];
                let Some(end) = memchr::memmem::find(body, b"#}") else {
                    return Err(
                        self.err_at(start, "unterminated verbatim block: '#{' without '#}'")
                    );
                };
                out.push(Item::Verbatim(
                    String::from_utf8_lossy(&body[..end]).into_owned(),
                ));
                self.pos += end + 2;
            }
            Tok::Macro(name) => {
                let name = &self.expand_name(ctx, name, start)?;
                let found = self.expand(ctx, name, start)?;
                match found {
                    Some(Value::Stream(s)) => out.extend(s),
                    Some(Value::Dict(d)) => out.push(Item::Dict(d)),
                    None => {
                        return Err(self.err_at(
                            start,
                            format!("undefined variable '${name}': no keyword '{name}' in this or an enclosing dictionary"),
                        ));
                    }
                }
            }
            Tok::Directive(
                name @ ("include"
                | "includeIfPresent"
                | "sinclude"
                | "includeEtc"
                | "includeEtcIfPresent"),
            ) => {
                self.include(ctx, name, |sub, ctx| sub.items_to_eof(ctx, out))?;
            }
            Tok::Directive(name) => {
                if UNSUPPORTED.contains(&name) {
                    return Err(self.unsupported(name, start));
                }
                return Err(self.err_at(
                    start,
                    format!("directive '#{name}' is not allowed inside a value"),
                ));
            }
            Tok::Eof => {
                return Err(self.err_at(start, "unexpected end of file"));
            }
        }
        Ok(())
    }

    /// Every item of this source (an included file inside a value).
    fn items_to_eof(&mut self, ctx: &mut Ctx, out: &mut Vec<Item>) -> FoamResult<()> {
        loop {
            let (tok, _, _) = self.peek()?;
            if tok == Tok::Eof {
                return Ok(());
            }
            self.item(ctx, out, false)?;
        }
    }

    fn unsupported(&self, name: &str, start: usize) -> FoamError {
        self.err_at(
            start,
            format!(
                "unsupported: '#{name}' (coarsefoam does not evaluate #codeStream, #calc, #eval or #if; write the value out)"
            ),
        )
    }

    fn dims(&mut self, open: usize) -> FoamResult<Dims> {
        let body = &self.src[self.pos..];
        let Some(end) = memchr::memchr(b']', body) else {
            return Err(self.err_at(open, "unclosed '[': a dimension set needs ']'"));
        };
        let text = String::from_utf8_lossy(&body[..end]).into_owned();
        self.pos += end + 1;
        let nums: Option<Vec<f64>> = text
            .split_whitespace()
            .map(|t| match lex::classify_number(t.as_bytes()) {
                Some(Tok::Label(n)) => Some(n as f64),
                Some(Tok::Scalar(x)) => Some(x),
                _ => None,
            })
            .collect();
        match nums {
            Some(v) if !v.is_empty() => Ok(Dims::Numeric(v)),
            _ => Ok(Dims::Symbolic(
                text.split_whitespace().collect::<Vec<_>>().join(" "),
            )),
        }
    }

    fn uniform_list(&mut self, ctx: &mut Ctx, count: usize) -> FoamResult<Option<List>> {
        let mut v = Vec::new();
        self.enter(ctx, self.pos)?;
        let r = self.item(ctx, &mut v, false);
        ctx.nesting -= 1;
        r?;
        let (t, s, l) = self.peek()?;
        if t != Tok::Punct(b'}') || v.len() != 1 {
            return Ok(None);
        }
        self.pos = s + l;
        let value = v
            .pop()
            .map(Box::new)
            .ok_or_else(|| self.err_at(s, "empty uniform list"))?;
        Ok(Some(List::Uniform { count, value }))
    }

    /// A list introduced by a count: `N(`, with `open` the offset of `(` (not consumed yet).
    fn counted_list(
        &mut self,
        ctx: &mut Ctx,
        n: i64,
        count_at: usize,
        open: usize,
        c: ListCtx,
        strict: bool,
    ) -> FoamResult<List> {
        if n < 0 {
            return Err(self.err_at(count_at, format!("negative list size {n}")));
        }
        self.pos = open + 1;
        let n = n as usize;
        if self.binary
            && let Some(e) = c.elem
        {
            return self.binary_list(n, e, open);
        }
        let l = self.list_body(ctx, open, Some(n), c)?;
        let len = logical_len(&l);
        if len != n {
            let msg =
                format!("list size mismatch: the count says {n} but the list has {len} elements");
            return Err(if strict {
                self.err_at(count_at, msg)
            } else {
                FoamError::msg(msg)
            });
        }
        Ok(l)
    }

    /// The parcel list of a `Cloud<...>` file: `n` records, raw in binary files.
    fn cloud_list(
        &mut self,
        ctx: &mut Ctx,
        n: i64,
        count_at: usize,
        open: usize,
    ) -> FoamResult<List> {
        if n < 0 {
            return Err(self.err_at(count_at, format!("negative list size {n}")));
        }
        let n = n as usize;
        self.pos = open + 1;
        if !self.binary {
            let l = self.list_body(ctx, open, None, ListCtx::default())?;
            let len = l.len();
            if (n == 0 && len != 0) || (n > 0 && len % n != 0) {
                return Err(self.err_at(
                    count_at,
                    format!("parcel list size mismatch: the count says {n} parcels but the list has {len} tokens"),
                ));
            }
            return Ok(l);
        }
        let Some(Some(rec)) = self.cloud else {
            return Err(self.err_at(
                open,
                "unsupported: binary Cloud file other than 'positions' or 'coordinates'",
            ));
        };
        let (sb, lb) = (self.arch.scalar, self.arch.label);
        let size = rec.scalars * sb + rec.labels * lb;
        // Checked against the bytes left before anything is allocated: each record is `(` size `)`.
        let need = n.checked_mul(size + 2);
        if need.is_none_or(|b| b > self.left(self.pos)) {
            return Err(self.err_at(
                count_at,
                format!(
                    "truncated binary parcel list: {n} records of {} bytes need {} bytes, the file has {} left",
                    size + 2,
                    need.map_or("more than 2^64".to_string(), |b| b.to_string()),
                    self.left(self.pos)
                ),
            ));
        }
        let mut items = Vec::with_capacity(n * rec.items());
        for k in 0..n {
            self.skip_ws()?;
            let at = self.pos;
            if self.src.get(at) != Some(&b'(') || self.src.get(at + 1 + size) != Some(&b')') {
                return Err(self.err_at(
                    at,
                    format!("binary parcel record {k} of {n}: expected '(' {size} bytes ')' (truncated file or wrong arch?)"),
                ));
            }
            let bytes = &self.src[at + 1..at + 1 + size];
            self.pos = at + 2 + size;
            let sc = Arch { ..self.arch };
            let scalars: Vec<f64> = bytes[..rec.scalars * sb]
                .chunks_exact(sb)
                .map(|b| read_scalar(&sc, b))
                .collect();
            items.push(Item::List(List::Scalars(scalars)));
            for b in bytes[rec.scalars * sb..].chunks_exact(lb) {
                items.push(Item::Label(read_label(&sc, b)));
            }
        }
        self.skip_ws()?;
        if self.src.get(self.pos) != Some(&b')') {
            return Err(self.err_at(self.pos, "expected ')' after the parcel records"));
        }
        self.pos += 1;
        Ok(List::Items(items))
    }

    fn binary_list(&mut self, n: usize, e: Elem, open: usize) -> FoamResult<List> {
        let size = self.arch.elem_bytes(e);
        let nbytes = n
            .checked_mul(size)
            .ok_or_else(|| self.err_at(open, "list too large"))?;
        if n == 0 {
            // OpenFOAM writes an empty binary list as `0()`.
            self.skip_ws()?;
        }
        let start = self.pos;
        let end = start.saturating_add(nbytes);
        if end >= self.src.len() + usize::from(n == 0)
            && !(n == 0 && self.src.get(start) == Some(&b')'))
        {
            return Err(self.err_at(
                open,
                format!(
                    "truncated binary list: {n} elements of {size} bytes need {nbytes} bytes, the file has {} left",
                    self.src.len().saturating_sub(start)
                ),
            ));
        }
        if self.src.get(end) != Some(&b')') {
            return Err(self.err_at(
                open,
                format!("binary list of {n} elements is not closed by ')' after {nbytes} bytes (wrong count, arch or truncated file)"),
            ));
        }
        let bytes = &self.src[start..end];
        self.pos = end + 1;
        let arch = self.arch;
        let read_label = |b: &[u8]| read_label(&arch, b);
        let read_scalar = |b: &[u8]| read_scalar(&arch, b);
        Ok(match e {
            Elem::Label => List::Labels(bytes.chunks_exact(arch.label).map(read_label).collect()),
            Elem::Scalar => {
                List::Scalars(bytes.chunks_exact(arch.scalar).map(read_scalar).collect())
            }
            Elem::Tuple(w) => List::Tuples {
                width: w,
                data: bytes.chunks_exact(arch.scalar).map(read_scalar).collect(),
            },
        })
    }

    /// The body of a list after its `(`, up to and including `)`.
    fn list_body(
        &mut self,
        ctx: &mut Ctx,
        open: usize,
        count: Option<usize>,
        c: ListCtx,
    ) -> FoamResult<List> {
        self.enter(ctx, open)?;
        let r = self.list_items(ctx, open, count, c);
        ctx.nesting -= 1;
        r
    }

    fn list_items(
        &mut self,
        ctx: &mut Ctx,
        open: usize,
        count: Option<usize>,
        c: ListCtx,
    ) -> FoamResult<List> {
        // Fast path: numbers, or lists of numbers, up to `)` (not over binary sublists).
        if !(self.binary && c.inner.is_some())
            && let Some(l) = self.fast_list(count, c)
        {
            return Ok(l);
        }
        // A count is only believed as far as the bytes left can hold elements (two bytes each).
        let cap = count.unwrap_or(4).min(self.left(self.pos) / 2 + 1);
        let mut items = Vec::with_capacity(cap.min(1 << 20));
        loop {
            let (tok, s, len) = self.peek()?;
            match tok {
                Tok::Punct(b')') => {
                    self.pos = s + len;
                    break;
                }
                Tok::Eof => {
                    return Err(self.err_at(
                        open,
                        "unclosed '(': end of file reached before the matching ')'",
                    ));
                }
                Tok::Punct(b';') => {
                    return Err(self.err_at(s, "unexpected ';' inside a list (a ')' is missing?)"));
                }
                Tok::Punct(b'}') => {
                    return Err(self.err_at(s, "unexpected '}' inside a list (a ')' is missing?)"));
                }
                Tok::Label(n) if c.counted_inside => {
                    self.pos = s + len;
                    let (t2, s2, _) = self.peek()?;
                    if t2 == Tok::Punct(b'(') {
                        let inner = ListCtx {
                            counted_inside: true,
                            elem: c.inner,
                            inner: None,
                        };
                        items.push(Item::List(self.counted_list(ctx, n, s, s2, inner, true)?));
                    } else {
                        self.pos = s;
                        self.item(ctx, &mut items, false)?;
                    }
                }
                Tok::Punct(b'(') if c.counted_inside || c.inner.is_some() => {
                    self.pos = s + len;
                    let inner = ListCtx {
                        counted_inside: true,
                        elem: None,
                        inner: None,
                    };
                    items.push(Item::List(self.list_body(ctx, s, None, inner)?));
                }
                _ => self.item(ctx, &mut items, false)?,
            }
        }
        Ok(canonical(items))
    }

    /// Numbers, or `(a b c)` / `N(a b c)` tuples of numbers, up to `)`; `None` (position unchanged)
    /// when anything else appears.
    fn fast_list(&mut self, count: Option<usize>, c: ListCtx) -> Option<List> {
        let src = self.src;
        let mut i = self.pos;
        let mut buf = Vec::with_capacity(count.unwrap_or(8).min(self.left(i) / 2 + 1));
        // Peek the first significant byte.
        let mut j = i;
        while j < src.len() && src[j].is_ascii_whitespace() {
            j += 1;
        }
        let first = *src.get(j)?;
        if first == b')' {
            self.pos = j + 1;
            return Some(List::Labels(Vec::new()));
        }
        if first != b'('
            && !(first.is_ascii_digit() || first == b'-' || first == b'+' || first == b'.')
        {
            return None;
        }
        // A label followed by '(' means counted sublists: only where counted lists are expected.
        let tuples = first == b'(' || {
            let n = lex::number_len(&src[j..]);
            let mut k = j + n;
            while k < src.len() && src[k].is_ascii_whitespace() {
                k += 1;
            }
            src.get(k) == Some(&b'(')
        };
        if !tuples {
            let (all_int, n) = lex::scan_numbers(&src[i..], &mut buf)?;
            self.pos = i + n + 1;
            return Some(if all_int {
                List::Labels(buf.into_iter().map(|x| x as i64).collect())
            } else {
                List::Scalars(buf)
            });
        }
        let mut offsets = vec![0usize];
        let mut all_int = true;
        loop {
            while i < src.len() && src[i].is_ascii_whitespace() {
                i += 1;
            }
            let b = *src.get(i)?;
            if b == b')' {
                i += 1;
                break;
            }
            let mut expect = None;
            if b != b'(' {
                if !c.counted_inside {
                    return None;
                }
                let n = lex::number_len(&src[i..]);
                let s = std::str::from_utf8(&src[i..i + n]).ok()?;
                expect = Some(s.parse::<usize>().ok()?);
                i += n;
                while i < src.len() && src[i].is_ascii_whitespace() {
                    i += 1;
                }
                if src.get(i) != Some(&b'(') {
                    return None;
                }
            }
            i += 1;
            let before = buf.len();
            let (ints, n) = lex::scan_numbers(&src[i..], &mut buf)?;
            if let Some(e) = expect
                && buf.len() - before != e
            {
                return None; // the slow path reports the mismatch with its position
            }
            all_int &= ints;
            i += n + 1;
            offsets.push(buf.len());
        }
        self.pos = i;
        let width = offsets[1..].first().copied().unwrap_or(0);
        let equal = offsets.windows(2).all(|w| w[1] - w[0] == width);
        if all_int {
            Some(List::Ragged {
                offsets,
                data: buf.into_iter().map(|x| x as i64).collect(),
            })
        } else if equal && width > 0 {
            Some(List::Tuples { width, data: buf })
        } else {
            let items = offsets
                .windows(2)
                .map(|w| Item::List(List::Scalars(buf[w[0]..w[1]].to_vec())))
                .collect();
            Some(List::Items(items))
        }
    }

    // ---------------------------------------------------------------- directives and macros

    fn dict_level_macro(&mut self, ctx: &mut Ctx, name: &str, start: usize) -> FoamResult<()> {
        let name = &self.expand_name(ctx, name, start)?;
        let found = self.expand(ctx, name, start)?;
        match found {
            Some(Value::Dict(mut d)) => {
                for e in std::mem::take(&mut d.entries) {
                    self.insert(ctx, e, start)?;
                }
                let (t, s, l) = self.peek()?;
                if t == Tok::Punct(b';') {
                    self.pos = s + l;
                }
                Ok(())
            }
            Some(Value::Stream(_)) => Err(self.err_at(
                start,
                format!("'${name}' names a value, not a dictionary; it cannot stand where a keyword is expected"),
            )),
            // OpenFOAM ignores an undefined variable where a keyword is expected.
            None => {
                let (t, s, l) = self.peek()?;
                if t == Tok::Punct(b';') {
                    self.pos = s + l;
                }
                Ok(())
            }
        }
    }

    /// The value of `$name`, copied, within the file's expansion budget ([`MAX_EXPANDED_BYTES`]).
    fn expand(&self, ctx: &mut Ctx, name: &str, start: usize) -> FoamResult<Option<Value>> {
        let found = lookup(ctx, name);
        let Some(e) = found else {
            return Ok(None);
        };
        let total = ctx.expanded.saturating_add(value_bytes(&e.value));
        if total > MAX_EXPANDED_BYTES {
            return Err(self.err_at(
                start,
                format!(
                    "macro expansions of this file would copy more than {} MiB (at '${name}'; a self-multiplying '$' chain?)",
                    MAX_EXPANDED_BYTES >> 20
                ),
            ));
        }
        let v = e.value.clone();
        ctx.expanded = total;
        Ok(Some(v))
    }

    /// Expands `$x` / `${x}` inside a macro name (`${:$LESModel}Coeffs`): environment variables first,
    /// then single-word keywords.
    fn expand_name(&self, ctx: &Ctx, name: &str, start: usize) -> FoamResult<String> {
        if name.len() > MAX_MACRO_NAME {
            return Err(self.err_at(
                start,
                format!("variable name longer than {MAX_MACRO_NAME} characters"),
            ));
        }
        if !name.contains('$') {
            return Ok(name.to_string());
        }
        let mut out = String::new();
        let mut rest = name;
        while let Some(k) = rest.find('$') {
            out.push_str(&rest[..k]);
            let after = &rest[k + 1..];
            let (var, tail) = if let Some(b) = after.strip_prefix('{') {
                let e = b.find('}').unwrap_or(b.len());
                (&b[..e], b.get(e + 1..).unwrap_or(""))
            } else {
                let e = after
                    .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                    .unwrap_or(after.len());
                (&after[..e], &after[e..])
            };
            if var == "FOAM_EXECUTABLE" || var == "FOAM_APPLICATION" {
                return Err(self.err_at(
                    start,
                    format!("unsupported: '${var}' depends on the application that reads the file"),
                ));
            }
            let value = std::env::var(var).ok().or_else(|| {
                lookup(ctx, var).and_then(|e| match e.stream() {
                    Ok([it]) => it.as_word().map(str::to_string),
                    _ => None,
                })
            });
            match value {
                Some(v) => out.push_str(&v),
                None => {
                    return Err(self.err_at(
                        start,
                        format!("undefined variable '${var}' inside '${name}'"),
                    ));
                }
            }
            rest = tail;
        }
        out.push_str(rest);
        Ok(out)
    }

    fn directive(&mut self, ctx: &mut Ctx, name: &str, start: usize) -> FoamResult<()> {
        match name {
            "include" | "includeIfPresent" | "sinclude" | "includeEtc" | "includeEtcIfPresent" => {
                self.include(ctx, name, |sub, ctx| sub.entries(ctx, None, false).map(drop))
            }
            "includeFunc" | "includeFuncInFunctions" => {
                // Kept as an entry: the function-object name and arguments up to the end of the line.
                let rest = &self.src[self.pos..];
                let end = memchr::memchr(b'\n', rest).unwrap_or(rest.len());
                let text = String::from_utf8_lossy(&rest[..end]).trim().to_string();
                self.pos += end;
                let pos = self.pos_at(start);
                let Some(scope) = ctx.scopes.last_mut() else {
                    return Ok(());
                };
                scope.entries.push(Entry {
                    key: Key::Word(format!("#{name}")),
                    value: Value::Stream(vec![Item::Word(text)]),
                    pos,
                });
                Ok(())
            }
            "remove" => {
                let (tok, s) = self.next()?;
                let names: Vec<String> = match tok {
                    Tok::Word(w) => vec![w.to_string()],
                    Tok::Str(w) => vec![w],
                    Tok::Punct(b'(') => {
                        let l = self.list_body(ctx, s, None, ListCtx::default())?;
                        l.items()
                            .iter()
                            .filter_map(|i| i.as_word().map(str::to_string))
                            .collect()
                    }
                    _ => return Err(self.err_at(s, "#remove needs a keyword or a list of keywords")),
                };
                if let Some(scope) = ctx.scopes.last_mut() {
                    for n in names {
                        scope.remove(&n);
                    }
                }
                Ok(())
            }
            "inputMode" => {
                let (tok, s) = self.next()?;
                ctx.mode = match tok {
                    Tok::Word("merge") | Tok::Word("default") => InputMode::Merge,
                    Tok::Word("overwrite") => InputMode::Overwrite,
                    Tok::Word("protect") => InputMode::Protect,
                    Tok::Word("error") | Tok::Word("warn") => InputMode::Error,
                    _ => {
                        return Err(self.err_at(
                            s,
                            "#inputMode accepts: merge overwrite protect warn error default",
                        ));
                    }
                };
                Ok(())
            }
            "default" | "overwrite" | "warn" | "error" => {
                let saved = ctx.mode;
                ctx.mode = match name {
                    "default" => InputMode::Protect,
                    "overwrite" => InputMode::Overwrite,
                    _ => InputMode::Error,
                };
                let (tok, s, len) = self.peek()?;
                self.pos = s + len;
                let key = match tok {
                    Tok::Word(w) => Key::Word(w.to_string()),
                    Tok::Str(w) => Key::Word(w),
                    _ => return Err(self.err_at(s, format!("#{name} needs a keyword"))),
                };
                let r = self.entry(ctx, key, s);
                ctx.mode = saved;
                r
            }
            _ if UNSUPPORTED.contains(&name) => Err(self.unsupported(name, start)),
            _ => Err(self.err_at(
                start,
                format!("unknown directive '#{name}'; accepted: #include #includeIfPresent #sinclude #includeEtc #includeFunc #remove #inputMode #default #overwrite"),
            )),
        }
    }

    /// Reads the file an `#include`-family directive names and parses it with `f` (at dictionary level
    /// or inside a value). Refused: include cycles, more than [`MAX_INCLUDES`] includes, files that are
    /// not regular files (`/dev/urandom` never ends). A file outside the case and OpenFOAM's etc is
    /// read, but errors in it give place and reason only.
    fn include(
        &mut self,
        ctx: &mut Ctx,
        name: &str,
        f: impl FnOnce(&mut Parser<'_>, &mut Ctx) -> FoamResult<()>,
    ) -> FoamResult<()> {
        let Some((path, canonical, bytes)) = self.include_target(ctx, name)? else {
            return Ok(());
        };
        let mut sub = Parser::new(&bytes, Some(Arc::new(path)));
        sub.foreign = !ctx.is_trusted(&canonical);
        ctx.depth += 1;
        ctx.reading.push(canonical);
        let r = f(&mut sub, ctx);
        ctx.reading.pop();
        ctx.depth -= 1;
        r
    }

    /// Reads the file name after an `#include`-family directive, then the file's canonical path and
    /// bytes: `None` when an optional include (`IfPresent`, `#sinclude`) finds nothing.
    #[allow(clippy::type_complexity)]
    fn include_target(
        &mut self,
        ctx: &mut Ctx,
        name: &str,
    ) -> FoamResult<Option<(PathBuf, PathBuf, Vec<u8>)>> {
        let (tok, s) = self.next()?;
        let raw = match tok {
            Tok::Str(p) => p,
            Tok::Word(p) => p.to_string(),
            _ => return Err(self.err_at(s, format!("#{name} needs a file name in quotes"))),
        };
        let optional = name.contains("IfPresent") || name == "sinclude";
        let path = if name.starts_with("includeEtc") {
            match find_etc(&raw) {
                Some(p) => p,
                None if optional => return Ok(None),
                None => {
                    return Err(self.err_at(
                        s,
                        format!("#includeEtc \"{raw}\": not found in OpenFOAM's etc folder (set FOAM_ETC, or install Debian's openfoam: /usr/share/openfoam/etc)"),
                    ));
                }
            }
        } else {
            self.resolve_include(ctx, &raw)
        };
        if optional && !exists_or_gz(&path) {
            return Ok(None);
        }
        if ctx.depth >= MAX_INCLUDE_DEPTH {
            return Err(self.err_at(
                s,
                format!("#include nested deeper than {MAX_INCLUDE_DEPTH} files"),
            ));
        }
        ctx.includes += 1;
        if ctx.includes > MAX_INCLUDES {
            return Err(self.err_at(
                s,
                format!("more than {MAX_INCLUDES} files included (an include fan-out?)"),
            ));
        }
        let fail = |e: FoamError| self.err_at(s, format!("#{name} \"{raw}\": {}", e.message));
        let (real, _) = real_file(&path).map_err(fail)?;
        let canonical = real.canonicalize().unwrap_or_else(|_| real.clone());
        if ctx.reading.contains(&canonical) {
            return Err(self.err_at(
                s,
                format!(
                    "#{name} \"{raw}\": include cycle (the file is already being read, {} files up); refused",
                    ctx.reading.len() - ctx.reading.iter().position(|p| p == &canonical).unwrap_or(0)
                ),
            ));
        }
        let bytes = read_bytes(&path).map_err(fail)?;
        Ok(Some((path, canonical, bytes)))
    }

    fn resolve_include(&self, ctx: &Ctx, raw: &str) -> PathBuf {
        let case = ctx.case_root.clone().unwrap_or_else(|| PathBuf::from("."));
        let mut s = raw.to_string();
        for (tag, sub) in [
            ("<case>", ""),
            ("<system>", "system"),
            ("<constant>", "constant"),
        ] {
            if let Some(rest) = s.strip_prefix(tag) {
                let rest = rest.trim_start_matches('/');
                return case.join(sub).join(rest);
            }
        }
        for var in ["$FOAM_CASE", "${FOAM_CASE}"] {
            if s.contains(var) {
                s = s.replace(var, &case.display().to_string());
            }
        }
        let p = PathBuf::from(&s);
        if p.is_absolute() {
            return p;
        }
        match self.file.as_deref().and_then(|f| f.parent()) {
            Some(dir) => dir.join(p),
            None => p,
        }
    }
}

fn read_label(arch: &Arch, b: &[u8]) -> i64 {
    match (arch.label, arch.msb) {
        (4, false) => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as i64,
        (4, true) => i32::from_be_bytes([b[0], b[1], b[2], b[3]]) as i64,
        (_, false) => i64::from_le_bytes(b[..8].try_into().unwrap_or([0; 8])),
        (_, true) => i64::from_be_bytes(b[..8].try_into().unwrap_or([0; 8])),
    }
}

fn read_scalar(arch: &Arch, b: &[u8]) -> f64 {
    match (arch.scalar, arch.msb) {
        (4, false) => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
        (4, true) => f32::from_be_bytes([b[0], b[1], b[2], b[3]]) as f64,
        (_, false) => f64::from_le_bytes(b[..8].try_into().unwrap_or([0; 8])),
        (_, true) => f64::from_be_bytes(b[..8].try_into().unwrap_or([0; 8])),
    }
}

/// `List<T>` (and `List<T>` for non-contiguous T): `Some(Some(elem))` for contiguous types,
/// `Some(None)` for others, `None` if the word is not a list type.
fn list_type_elem(w: &str) -> Option<Option<Elem>> {
    let inner = w.strip_prefix("List<")?.strip_suffix('>')?;
    Some(Elem::from_type_name(inner))
}

/// Number of elements as OpenFOAM counts them: a `name { ... }` pair (a boundary patch) is one.
pub fn logical_len(l: &List) -> usize {
    match l {
        List::Items(v) => {
            let pairs = v
                .windows(2)
                .filter(|w| matches!(w, [Item::Word(_) | Item::Str(_), Item::Dict(_)]))
                .count();
            v.len() - pairs
        }
        _ => l.len(),
    }
}

/// Turns parsed items into the flat storage when they allow it (same rules as the fast path).
fn canonical(items: Vec<Item>) -> List {
    if items.is_empty() {
        return List::Labels(Vec::new());
    }
    if items.iter().all(|i| matches!(i, Item::Label(_))) {
        return List::Labels(items.iter().filter_map(Item::as_i64).collect());
    }
    if items
        .iter()
        .all(|i| matches!(i, Item::Label(_) | Item::Scalar(_)))
    {
        return List::Scalars(items.iter().filter_map(Item::as_f64).collect());
    }
    let sub: Option<Vec<&List>> = items.iter().map(Item::as_list).collect();
    if let Some(sub) = sub {
        if sub.iter().all(|l| matches!(l, List::Labels(_))) {
            let mut offsets = vec![0];
            let mut data = Vec::new();
            for l in &sub {
                if let List::Labels(v) = l {
                    data.extend_from_slice(v);
                }
                offsets.push(data.len());
            }
            return List::Ragged { offsets, data };
        }
        if sub.iter().all(|l| {
            matches!(
                l,
                List::Labels(_) | List::Scalars(_) | List::Tuples { width: 1, .. }
            )
        }) {
            let width = sub[0].len();
            if width > 0 && sub.iter().all(|l| l.len() == width) {
                let mut data = Vec::with_capacity(width * sub.len());
                for l in &sub {
                    data.extend(l.to_scalars().unwrap_or_default());
                }
                return List::Tuples { width, data };
            }
        }
    }
    List::Items(items)
}

/// Looks a macro name up through the scopes: `$a` searches this dictionary then its parents (patterns
/// included), `$a.b` a sub-keyword, `$:a.b` from the top, `$..a` from the parent, `$/a` as `$:a`.
fn lookup<'c>(ctx: &'c Ctx, name: &str) -> Option<&'c Entry> {
    let n = ctx.scopes.len();
    if n == 0 {
        return None;
    }
    if let Some(rest) = name.strip_prefix(':').or_else(|| name.strip_prefix('/')) {
        return scoped(&ctx.scopes[0], rest);
    }
    if name.starts_with('.') {
        let dots = name.chars().take_while(|&c| c == '.').count();
        let up = dots - 1;
        if up >= n {
            return None;
        }
        let rest = &name[dots..];
        return scoped(&ctx.scopes[n - 1 - up], rest);
    }
    for scope in ctx.scopes.iter().rev() {
        if let Some(e) = scope.get(name) {
            return Some(e);
        }
        if name.contains('.')
            && let Some(e) = scoped(scope, name)
        {
            return Some(e);
        }
    }
    None
}

fn scoped<'d>(d: &'d Dict, name: &str) -> Option<&'d Entry> {
    if let Some(e) = d.get(name) {
        return Some(e);
    }
    // Split at each dot in turn: the longest first part that names a sub-dictionary wins.
    for (k, _) in name
        .match_indices('.')
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
    {
        let (head, tail) = (&name[..k], &name[k + 1..]);
        if let Some(sub) = d.get(head).and_then(Entry::as_dict)
            && let Some(e) = scoped(sub, tail)
        {
            return Some(e);
        }
    }
    None
}

fn exists_or_gz(p: &Path) -> bool {
    p.exists() || gz_name(p).exists()
}

fn gz_name(p: &Path) -> PathBuf {
    let mut s = p.as_os_str().to_os_string();
    s.push(".gz");
    PathBuf::from(s)
}

/// Finds a file under OpenFOAM's etc folder: `$FOAM_ETC`, `$WM_PROJECT_DIR/etc`, then Debian's path.
pub fn find_etc(rel: &str) -> Option<PathBuf> {
    let mut dirs = Vec::new();
    if let Ok(d) = std::env::var("FOAM_ETC") {
        dirs.push(PathBuf::from(d));
    }
    if let Ok(d) = std::env::var("WM_PROJECT_DIR") {
        dirs.push(PathBuf::from(d).join("etc"));
    }
    dirs.push(PathBuf::from("/usr/share/openfoam/etc"));
    dirs.into_iter()
        .map(|d| d.join(rel))
        .find(|p| exists_or_gz(p))
}

/// The file that reading `path` opens: `path`, or `path.gz` when `path` is absent (and whether it is
/// compressed). Refused: anything but a regular file (a device, pipe, socket or directory).
fn real_file(path: &Path) -> FoamResult<(PathBuf, bool)> {
    let (real, gz) = if path.exists() {
        (
            path.to_path_buf(),
            path.extension().is_some_and(|e| e == "gz"),
        )
    } else if gz_name(path).exists() {
        (gz_name(path), true)
    } else {
        return Err(FoamError::file(path, "no such file (nor a .gz of it)"));
    };
    let meta = std::fs::metadata(&real)
        .map_err(|e| FoamError::file(&real, format!("cannot read: {e}")))?;
    if !meta.is_file() {
        return Err(FoamError::file(
            &real,
            "not a regular file (a device, pipe, socket or directory); refused",
        ));
    }
    Ok((real, gz))
}

/// Reads a file's bytes; reads `path.gz` when `path` is absent, and decompresses `.gz` files.
pub fn read_bytes(path: &Path) -> FoamResult<Vec<u8>> {
    use std::io::Read;
    let (real, gz) = real_file(path)?;
    let raw =
        std::fs::read(&real).map_err(|e| FoamError::file(&real, format!("cannot read: {e}")))?;
    if !gz {
        return Ok(raw);
    }
    let mut out = Vec::with_capacity(raw.len() * 4);
    flate2::read::MultiGzDecoder::new(&raw[..])
        .read_to_end(&mut out)
        .map_err(|e| FoamError::file(&real, format!("bad gzip data: {e}")))?;
    Ok(out)
}

/// The case directory a file belongs to: the nearest ancestor holding a `system` folder.
fn case_root_of(file: &Path) -> Option<PathBuf> {
    let mut d = file.parent();
    while let Some(dir) = d {
        if dir.join("system").is_dir() {
            return Some(dir.to_path_buf());
        }
        d = dir.parent();
    }
    None
}

/// Folders whose files errors may quote: the case (or, for a file outside any case, its own folder)
/// and OpenFOAM's etc folders.
fn trusted_roots(file: Option<&Path>, case_root: Option<&Path>) -> Vec<PathBuf> {
    let mut roots: Vec<PathBuf> = case_root
        .map(Path::to_path_buf)
        .or_else(|| file.and_then(Path::parent).map(Path::to_path_buf))
        .into_iter()
        .collect();
    roots.extend(std::env::var("FOAM_ETC").ok().map(PathBuf::from));
    roots.extend(
        std::env::var("WM_PROJECT_DIR")
            .ok()
            .map(|d| PathBuf::from(d).join("etc")),
    );
    roots.push(PathBuf::from("/usr/share/openfoam/etc"));
    roots
        .into_iter()
        .map(|r| {
            let r = if r.as_os_str().is_empty() {
                PathBuf::from(".")
            } else {
                r
            };
            r.canonicalize().unwrap_or(r)
        })
        .collect()
}

/// Parses a whole file's bytes, on a thread of its own with a stack deep enough for
/// [`MAX_NESTING`] levels (the parser recurses once per dictionary or list). Where no thread can be
/// started, parses on the caller's stack with a nesting limit of 1000.
pub fn parse_bytes(src: &[u8], file: Option<&Path>) -> FoamResult<FoamFile> {
    on_deep_stack(|deep| parse_here(src, file, if deep { MAX_NESTING } else { 1000 }))
}

/// Runs `f(true)` on a thread whose stack holds [`MAX_NESTING`] levels of the parser's or the
/// writer's recursion, or `f(false)` on the caller's thread where no thread can be started.
pub(crate) fn on_deep_stack<T: Send>(f: impl Fn(bool) -> T + Sync) -> T {
    let spawned = std::thread::scope(|scope| {
        std::thread::Builder::new()
            .name("foam-deep".into())
            .stack_size(PARSE_STACK_BYTES)
            .spawn_scoped(scope, || f(true))
            .map(|h| h.join())
    });
    match spawned {
        Ok(Ok(r)) => r,
        Ok(Err(panic)) => std::panic::resume_unwind(panic),
        Err(_) => f(false),
    }
}

/// Parses a whole file's bytes on this thread, refusing nesting deeper than `max_nesting`.
fn parse_here(src: &[u8], file: Option<&Path>, max_nesting: usize) -> FoamResult<FoamFile> {
    let arc = file.map(|f| Arc::new(f.to_path_buf()));
    let mut p = Parser::new(src, arc.clone());
    let case_root = file.and_then(case_root_of);
    let mut ctx = Ctx {
        scopes: vec![Dict::new(Pos::new(arc, 1, 1))],
        depth: 0,
        mode: InputMode::Merge,
        trusted: trusted_roots(file, case_root.as_deref()),
        case_root,
        nesting: MAX_NESTING - max_nesting,
        too_deep: false,
        expanded: 0,
        includes: 0,
        reading: file
            .map(|f| f.canonicalize().unwrap_or_else(|_| f.to_path_buf()))
            .into_iter()
            .collect(),
    };
    // Without a header (no class), counted lists inside a top-level counted list are counted:
    // a bare `6(4(0 3 2 1) ...)` face list reads as OpenFOAM reads it.
    p.top_ctx.counted_inside = true;
    let items = p.entries(&mut ctx, None, true)?;
    let mut body = ctx.scopes.pop().unwrap_or_default();
    let header = body
        .entries
        .iter()
        .position(|e| e.key.as_str() == "FoamFile" && matches!(e.value, Value::Dict(_)))
        .map(|i| body.entries.remove(i))
        .and_then(|e| match e.value {
            Value::Dict(d) => Some(d),
            Value::Stream(_) => None,
        });
    Ok(FoamFile {
        header,
        body,
        items,
        path: file.map(Path::to_path_buf),
    })
}
