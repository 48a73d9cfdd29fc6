//! The value tree of an OpenFOAM file: dictionaries of entries whose values are token streams.
//!
//! OpenFOAM itself does not type a primitive entry until code asks for it (`Gauss linear corrected` is
//! three words, `uniform (0 0 0)` a word and a list). The tree keeps that shape, with one concession to
//! speed: a list whose elements are all numbers, or all equal-width numeric tuples, or all label lists, is
//! stored as a flat array ([`List::Labels`], [`List::Scalars`], [`List::Tuples`], [`List::Ragged`]), so a
//! million-point mesh is three vectors, not a million nodes.

use super::error::FoamError;
use super::pos::Pos;

/// A dimension set `[kg m s K mol A cd]`, as numbers or as the symbolic text between the brackets.
#[derive(Clone, Debug)]
pub enum Dims {
    /// Five or seven exponents.
    Numeric(Vec<f64>),
    /// `[m^2 s^-1]`: kept as written (whitespace-normalised).
    Symbolic(String),
}

/// One token or structured value inside a primitive entry.
#[derive(Clone, Debug)]
pub enum Item {
    /// A bare word: `Gauss`, `div(phi,U)`, `uniform`, `List<scalar>`, `yes`, `$var` after failed expansion.
    Word(String),
    /// A double-quoted string, without the quotes (escapes kept as written).
    Str(String),
    /// An integer literal.
    Label(i64),
    /// A floating-point literal (also `nan`, `inf`).
    Scalar(f64),
    /// A dimension set.
    Dims(Dims),
    /// A list, `( ... )`, `N( ... )` or `N{ ... }`.
    List(List),
    /// A dictionary inside a stream or list (e.g. the patches of a `boundary` file).
    Dict(Dict),
    /// A verbatim block `#{ ... #}` (text between the markers).
    Verbatim(String),
    /// A punctuation token that OpenFOAM keeps as a token (`-` on its own, `*`, `/` ...).
    Punct(char),
}

/// A list value.
#[derive(Clone, Debug)]
pub enum List {
    /// All elements integers.
    Labels(Vec<i64>),
    /// All elements numbers, at least one not an integer.
    Scalars(Vec<f64>),
    /// All elements lists of `width` numbers, at least one of them not an integer: vectors (3),
    /// symmTensors (6), tensors (9). `data.len() == width * n`.
    Tuples {
        /// Numbers per element.
        width: usize,
        /// Row-major data.
        data: Vec<f64>,
    },
    /// All elements lists of integers (faces, cells, cell counts). Element `i` is
    /// `data[offsets[i]..offsets[i + 1]]`; `offsets.len() == n + 1`.
    Ragged {
        /// Start of each element in `data`, plus the end.
        offsets: Vec<usize>,
        /// Concatenated elements.
        data: Vec<i64>,
    },
    /// Anything else.
    Items(Vec<Item>),
    /// `N{value}`: `count` copies of `value`.
    Uniform {
        /// Number of copies.
        count: usize,
        /// The repeated value.
        value: Box<Item>,
    },
}

impl List {
    /// Number of elements.
    pub fn len(&self) -> usize {
        match self {
            List::Labels(v) => v.len(),
            List::Scalars(v) => v.len(),
            List::Tuples { width, data } => data.len().checked_div(*width).unwrap_or(0),
            List::Ragged { offsets, .. } => offsets.len().saturating_sub(1),
            List::Items(v) => v.len(),
            List::Uniform { count, .. } => *count,
        }
    }

    /// True if the list has no element.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The list as numbers, if every element is a number.
    pub fn to_scalars(&self) -> Option<Vec<f64>> {
        match self {
            List::Labels(v) => Some(v.iter().map(|&x| x as f64).collect()),
            List::Scalars(v) => Some(v.clone()),
            List::Items(v) if v.is_empty() => Some(Vec::new()),
            List::Items(v) => v.iter().map(Item::as_f64).collect(),
            List::Uniform { count, value } => value.as_f64().map(|x| vec![x; *count]),
            _ => None,
        }
    }

    /// The list as integers, if every element is an integer.
    pub fn to_labels(&self) -> Option<Vec<i64>> {
        match self {
            List::Labels(v) => Some(v.clone()),
            List::Items(v) if v.is_empty() => Some(Vec::new()),
            List::Scalars(v) if v.is_empty() => Some(Vec::new()),
            List::Items(v) => v.iter().map(Item::as_i64).collect(),
            List::Uniform { count, value } => value.as_i64().map(|x| vec![x; *count]),
            _ => None,
        }
    }

    /// The list as fixed-width numeric tuples (row-major), if every element is a list of `width` numbers.
    pub fn to_tuples(&self, width: usize) -> Option<Vec<f64>> {
        match self {
            List::Tuples { width: w, data } if *w == width => Some(data.clone()),
            List::Ragged { offsets, data } => {
                if offsets.windows(2).all(|w| w[1] - w[0] == width) {
                    Some(data.iter().map(|&x| x as f64).collect())
                } else {
                    None
                }
            }
            List::Items(v) => {
                let mut out = Vec::with_capacity(v.len() * width);
                for it in v {
                    let Item::List(l) = it else { return None };
                    let s = l.to_scalars()?;
                    if s.len() != width {
                        return None;
                    }
                    out.extend(s);
                }
                Some(out)
            }
            List::Uniform { count, value } => {
                let Item::List(l) = value.as_ref() else {
                    return None;
                };
                let s = l.to_scalars()?;
                if s.len() != width {
                    return None;
                }
                let mut out = Vec::with_capacity(count * width);
                for _ in 0..*count {
                    out.extend_from_slice(&s);
                }
                Some(out)
            }
            List::Labels(v) if v.is_empty() => Some(Vec::new()),
            List::Scalars(v) if v.is_empty() => Some(Vec::new()),
            _ => None,
        }
    }

    /// The list as lists of integers (offsets, data), if every element is a list of integers.
    pub fn to_ragged(&self) -> Option<(Vec<usize>, Vec<i64>)> {
        match self {
            List::Ragged { offsets, data } => Some((offsets.clone(), data.clone())),
            List::Items(v) => {
                let mut offsets = Vec::with_capacity(v.len() + 1);
                offsets.push(0);
                let mut data = Vec::new();
                for it in v {
                    let Item::List(l) = it else { return None };
                    data.extend(l.to_labels()?);
                    offsets.push(data.len());
                }
                Some((offsets, data))
            }
            List::Labels(v) if v.is_empty() => Some((vec![0], Vec::new())),
            List::Scalars(v) if v.is_empty() => Some((vec![0], Vec::new())),
            List::Uniform { count, value } => {
                let Item::List(l) = value.as_ref() else {
                    return None;
                };
                let one = l.to_labels()?;
                let mut offsets = Vec::with_capacity(count + 1);
                let mut data = Vec::with_capacity(count * one.len());
                offsets.push(0);
                for _ in 0..*count {
                    data.extend_from_slice(&one);
                    offsets.push(data.len());
                }
                Some((offsets, data))
            }
            _ => None,
        }
    }

    /// Element `i` as an owned [`Item`] (slow for flat lists; for inspection and generic code).
    pub fn item(&self, i: usize) -> Option<Item> {
        if i >= self.len() {
            return None;
        }
        Some(match self {
            List::Labels(v) => Item::Label(v[i]),
            List::Scalars(v) => Item::Scalar(v[i]),
            List::Tuples { width, data } => {
                Item::List(List::Scalars(data[i * width..(i + 1) * width].to_vec()))
            }
            List::Ragged { offsets, data } => {
                Item::List(List::Labels(data[offsets[i]..offsets[i + 1]].to_vec()))
            }
            List::Items(v) => v[i].clone(),
            List::Uniform { value, .. } => value.as_ref().clone(),
        })
    }

    /// All elements as owned items (slow for flat lists).
    pub fn items(&self) -> Vec<Item> {
        (0..self.len()).filter_map(|i| self.item(i)).collect()
    }
}

impl Item {
    /// The number, if this is a number.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Item::Label(i) => Some(*i as f64),
            Item::Scalar(x) => Some(*x),
            _ => None,
        }
    }

    /// The integer, if this is an integer (or a scalar with an integral value).
    pub fn as_i64(&self) -> Option<i64> {
        match self {
            Item::Label(i) => Some(*i),
            Item::Scalar(x) if x.fract() == 0.0 && x.abs() < 9.0e15 => Some(*x as i64),
            _ => None,
        }
    }

    /// The text of a word or string.
    pub fn as_word(&self) -> Option<&str> {
        match self {
            Item::Word(w) | Item::Str(w) => Some(w),
            _ => None,
        }
    }

    /// The list, if this is a list.
    pub fn as_list(&self) -> Option<&List> {
        match self {
            Item::List(l) => Some(l),
            _ => None,
        }
    }

    /// The dictionary, if this is a dictionary.
    pub fn as_dict(&self) -> Option<&Dict> {
        match self {
            Item::Dict(d) => Some(d),
            _ => None,
        }
    }

    /// A short description of the kind of item, for error messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Item::Word(_) => "word",
            Item::Str(_) => "string",
            Item::Label(_) => "integer",
            Item::Scalar(_) => "number",
            Item::Dims(_) => "dimension set",
            Item::List(_) => "list",
            Item::Dict(_) => "dictionary",
            Item::Verbatim(_) => "verbatim block",
            Item::Punct(_) => "punctuation",
        }
    }
}

/// A dictionary key: a word, or a quoted key that OpenFOAM treats as a regular expression.
#[derive(Clone, Debug)]
pub enum Key {
    /// A plain key (also a quoted key without regex characters).
    Word(String),
    /// A quoted key such as `"(U|k)Final"`; the pattern must match a whole looked-up name.
    Pattern(String),
}

impl Key {
    /// The key text as written (without quotes).
    pub fn as_str(&self) -> &str {
        match self {
            Key::Word(s) | Key::Pattern(s) => s,
        }
    }
}

/// What an entry holds.
#[derive(Clone, Debug)]
pub enum Value {
    /// `key { ... }`
    Dict(Dict),
    /// `key tokens... ;` (possibly empty: `key;`)
    Stream(Vec<Item>),
}

/// One `key value;` or `key { }` entry.
#[derive(Clone, Debug)]
pub struct Entry {
    /// The key.
    pub key: Key,
    /// The value.
    pub value: Value,
    /// Where the key was read.
    pub pos: Pos,
}

/// An ordered dictionary. Later duplicates replace earlier entries in place, as OpenFOAM's default
/// `#inputMode merge` does (dictionaries merge, primitive entries are overwritten).
#[derive(Clone, Debug, Default)]
pub struct Dict {
    /// Entries in file order.
    pub entries: Vec<Entry>,
    /// Where the opening brace (or the file) was.
    pub pos: Pos,
}

/// True if `name` equals `pattern` or matches it as an OpenFOAM key regex (anchored at both ends).
pub fn pattern_matches(pattern: &str, name: &str) -> bool {
    if pattern == name {
        return true;
    }
    match regex::Regex::new(&format!("^(?:{pattern})$")) {
        Ok(re) => re.is_match(name),
        Err(_) => pattern == name,
    }
}

impl Dict {
    /// An empty dictionary at `pos`.
    pub fn new(pos: Pos) -> Self {
        Dict {
            entries: Vec::new(),
            pos,
        }
    }

    /// Looks up `name`: an exact key first, then patterns from last to first (OpenFOAM's order).
    pub fn get(&self, name: &str) -> Option<&Entry> {
        if let Some(e) = self.entries.iter().rev().find(|e| e.key.as_str() == name) {
            return Some(e);
        }
        self.entries
            .iter()
            .rev()
            .find(|e| matches!(&e.key, Key::Pattern(p) if pattern_matches(p, name)))
    }

    /// Exact-key lookup only (no patterns).
    pub fn get_exact(&self, name: &str) -> Option<&Entry> {
        self.entries.iter().rev().find(|e| e.key.as_str() == name)
    }

    /// Mutable exact-key lookup.
    pub fn get_exact_mut(&mut self, name: &str) -> Option<&mut Entry> {
        self.entries
            .iter_mut()
            .rev()
            .find(|e| e.key.as_str() == name)
    }

    /// True if `name` is found (exactly or by pattern).
    pub fn contains(&self, name: &str) -> bool {
        self.get(name).is_some()
    }

    /// Inserts an entry with OpenFOAM's merge semantics: a dict onto an existing dict merges recursively,
    /// anything else replaces the earlier entry in place.
    pub fn merge_entry(&mut self, entry: Entry) {
        let name = entry.key.as_str().to_string();
        if let Some(old) = self.get_exact_mut(&name) {
            match (&mut old.value, entry.value) {
                (Value::Dict(od), Value::Dict(mut nd)) => {
                    for e in std::mem::take(&mut nd.entries) {
                        od.merge_entry(e);
                    }
                }
                (ov, nv) => {
                    *ov = nv;
                    old.pos = entry.pos;
                    old.key = entry.key;
                }
            }
        } else {
            self.entries.push(entry);
        }
    }

    /// Inserts or replaces an entry without merging (`#inputMode overwrite`).
    pub fn set_entry(&mut self, entry: Entry) {
        let name = entry.key.as_str().to_string();
        if let Some(old) = self.get_exact_mut(&name) {
            *old = entry;
        } else {
            self.entries.push(entry);
        }
    }

    /// Removes every entry whose key equals `name` or matches it as a pattern (`#remove`).
    pub fn remove(&mut self, name: &str) {
        self.entries.retain(|e| {
            if e.key.as_str() == name {
                return false;
            }
            !pattern_matches(name, e.key.as_str())
        });
    }

    /// Keys in order.
    pub fn keys(&self) -> impl Iterator<Item = &str> {
        self.entries.iter().map(|e| e.key.as_str())
    }

    /// The error for a missing keyword, naming this dictionary's position.
    pub fn missing(&self, name: &str) -> FoamError {
        FoamError::at(
            &self.pos,
            format!("keyword '{name}' is undefined in this dictionary"),
        )
    }

    /// The entry `name` or an error naming the dictionary.
    pub fn require(&self, name: &str) -> Result<&Entry, FoamError> {
        self.get(name).ok_or_else(|| self.missing(name))
    }

    /// The sub-dictionary `name`.
    pub fn dict(&self, name: &str) -> Result<&Dict, FoamError> {
        let e = self.require(name)?;
        match &e.value {
            Value::Dict(d) => Ok(d),
            Value::Stream(_) => Err(FoamError::at(
                &e.pos,
                format!("keyword '{name}' must be a dictionary {{ ... }}"),
            )),
        }
    }

    /// The sub-dictionary `name`, if present.
    pub fn opt_dict(&self, name: &str) -> Result<Option<&Dict>, FoamError> {
        match self.get(name) {
            None => Ok(None),
            Some(_) => self.dict(name).map(Some),
        }
    }

    /// The token stream of `name`.
    pub fn stream(&self, name: &str) -> Result<&[Item], FoamError> {
        let e = self.require(name)?;
        e.stream()
    }

    /// A single-token entry's token.
    pub fn single(&self, name: &str) -> Result<(&Item, &Pos), FoamError> {
        let e = self.require(name)?;
        let s = e.stream()?;
        match s {
            [one] => Ok((one, &e.pos)),
            // `key [dims] value` and `key name [dims] value` (dimensioned): take the last token.
            [.., Item::Dims(_), last] => Ok((last, &e.pos)),
            _ => Err(FoamError::at(
                &e.pos,
                format!(
                    "keyword '{name}' must have a single value, found {} tokens",
                    s.len()
                ),
            )),
        }
    }

    /// A number.
    pub fn scalar(&self, name: &str) -> Result<f64, FoamError> {
        let (it, pos) = self.single(name)?;
        it.as_f64().ok_or_else(|| {
            FoamError::at(
                pos,
                format!("keyword '{name}' must be a number, found a {}", it.kind()),
            )
        })
    }

    /// A number, or `default` if absent.
    pub fn scalar_or(&self, name: &str, default: f64) -> Result<f64, FoamError> {
        if self.contains(name) {
            self.scalar(name)
        } else {
            Ok(default)
        }
    }

    /// An integer.
    pub fn label(&self, name: &str) -> Result<i64, FoamError> {
        let (it, pos) = self.single(name)?;
        it.as_i64().ok_or_else(|| {
            FoamError::at(
                pos,
                format!("keyword '{name}' must be an integer, found a {}", it.kind()),
            )
        })
    }

    /// An integer, or `default` if absent.
    pub fn label_or(&self, name: &str, default: i64) -> Result<i64, FoamError> {
        if self.contains(name) {
            self.label(name)
        } else {
            Ok(default)
        }
    }

    /// A word (or string).
    pub fn word(&self, name: &str) -> Result<&str, FoamError> {
        let (it, pos) = self.single(name)?;
        it.as_word().ok_or_else(|| {
            FoamError::at(
                pos,
                format!("keyword '{name}' must be a word, found a {}", it.kind()),
            )
        })
    }

    /// A word, or `default` if absent.
    pub fn word_or<'a>(&'a self, name: &str, default: &'a str) -> Result<&'a str, FoamError> {
        if self.contains(name) {
            self.word(name)
        } else {
            Ok(default)
        }
    }

    /// A switch: `yes/no/on/off/true/false/y/n/t/f/none` as OpenFOAM's Switch reads them, or 0/1.
    pub fn switch(&self, name: &str) -> Result<bool, FoamError> {
        let (it, pos) = self.single(name)?;
        let v = match it {
            Item::Word(w) => parse_switch(w),
            Item::Label(0) => Some(false),
            Item::Label(1) => Some(true),
            _ => None,
        };
        v.ok_or_else(|| {
            FoamError::at(
                pos,
                format!(
                    "keyword '{name}' must be a switch; accepted: yes no on off true false y n t f none"
                ),
            )
        })
    }

    /// A switch, or `default` if absent.
    pub fn switch_or(&self, name: &str, default: bool) -> Result<bool, FoamError> {
        if self.contains(name) {
            self.switch(name)
        } else {
            Ok(default)
        }
    }

    /// A 3-vector `(x y z)`.
    pub fn vector(&self, name: &str) -> Result<[f64; 3], FoamError> {
        let (it, pos) = self.single(name)?;
        item_vector(it)
            .ok_or_else(|| FoamError::at(pos, format!("keyword '{name}' must be a vector (x y z)")))
    }
}

/// Reads an OpenFOAM Switch word.
pub fn parse_switch(w: &str) -> Option<bool> {
    match w {
        "yes" | "on" | "true" | "y" | "t" => Some(true),
        "no" | "off" | "false" | "n" | "f" | "none" => Some(false),
        _ => None,
    }
}

/// `(x y z)` as an array.
pub fn item_vector(it: &Item) -> Option<[f64; 3]> {
    let l = it.as_list()?;
    let s = l.to_scalars()?;
    if s.len() == 3 {
        Some([s[0], s[1], s[2]])
    } else {
        None
    }
}

impl Entry {
    /// The token stream, or an error if this is a dictionary.
    pub fn stream(&self) -> Result<&[Item], FoamError> {
        match &self.value {
            Value::Stream(s) => Ok(s),
            Value::Dict(_) => Err(FoamError::at(
                &self.pos,
                format!(
                    "keyword '{}' is a dictionary where a value was expected",
                    self.key.as_str()
                ),
            )),
        }
    }

    /// The dictionary, if the entry is one.
    pub fn as_dict(&self) -> Option<&Dict> {
        match &self.value {
            Value::Dict(d) => Some(d),
            Value::Stream(_) => None,
        }
    }
}

// ---- structural equality (positions ignored, numbers compared by value) ----

fn num_eq(a: f64, b: f64) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

/// True if two items are the same value (integers equal to scalars of the same value).
pub fn items_same(a: &Item, b: &Item) -> bool {
    match (a, b) {
        (Item::List(x), Item::List(y)) => lists_same(x, y),
        (Item::Dict(x), Item::Dict(y)) => dicts_same(x, y),
        (Item::Word(x), Item::Word(y)) => x == y,
        (Item::Str(x), Item::Str(y)) => x == y,
        (Item::Verbatim(x), Item::Verbatim(y)) => x.trim() == y.trim(),
        (Item::Punct(x), Item::Punct(y)) => x == y,
        (Item::Dims(Dims::Numeric(x)), Item::Dims(Dims::Numeric(y))) => {
            x.len() == y.len() && x.iter().zip(y).all(|(a, b)| num_eq(*a, *b))
        }
        (Item::Dims(Dims::Symbolic(x)), Item::Dims(Dims::Symbolic(y))) => x == y,
        _ => match (a.as_f64(), b.as_f64()) {
            (Some(x), Some(y)) => num_eq(x, y),
            _ => false,
        },
    }
}

/// True if two lists hold the same elements, whatever their storage.
pub fn lists_same(a: &List, b: &List) -> bool {
    if a.len() != b.len() {
        return false;
    }
    match (a, b) {
        (List::Labels(x), List::Labels(y)) => x == y,
        (
            List::Ragged {
                offsets: o1,
                data: d1,
            },
            List::Ragged {
                offsets: o2,
                data: d2,
            },
        ) => o1 == o2 && d1 == d2,
        (
            List::Tuples {
                width: w1,
                data: d1,
            },
            List::Tuples {
                width: w2,
                data: d2,
            },
        ) => w1 == w2 && d1.iter().zip(d2).all(|(a, b)| num_eq(*a, *b)),
        (
            List::Uniform {
                count: c1,
                value: v1,
            },
            List::Uniform {
                count: c2,
                value: v2,
            },
        ) => c1 == c2 && items_same(v1, v2),
        _ => {
            if let (Some(x), Some(y)) = (a.to_scalars(), b.to_scalars()) {
                return x.iter().zip(&y).all(|(a, b)| num_eq(*a, *b));
            }
            (0..a.len()).all(|i| match (a.item(i), b.item(i)) {
                (Some(x), Some(y)) => items_same(&x, &y),
                _ => false,
            })
        }
    }
}

/// True if two dictionaries have the same keys in the same order with the same values.
pub fn dicts_same(a: &Dict, b: &Dict) -> bool {
    a.entries.len() == b.entries.len()
        && a.entries.iter().zip(&b.entries).all(|(x, y)| {
            x.key.as_str() == y.key.as_str()
                && matches!(
                    (&x.key, &y.key),
                    (Key::Word(_), Key::Word(_)) | (Key::Pattern(_), Key::Pattern(_))
                )
                && match (&x.value, &y.value) {
                    (Value::Dict(p), Value::Dict(q)) => dicts_same(p, q),
                    (Value::Stream(p), Value::Stream(q)) => {
                        p.len() == q.len() && p.iter().zip(q).all(|(a, b)| items_same(a, b))
                    }
                    _ => false,
                }
        })
}

/// Takes a value tree apart without recursion, so that a file nested as deeply as the parser accepts
/// (parse.rs's `MAX_NESTING` levels) is freed on any thread's stack: children are moved onto
/// heap stacks before their (now shallow) parents are dropped.
#[derive(Default)]
struct Teardown {
    items: Vec<Item>,
    entries: Vec<Entry>,
}

impl Teardown {
    fn run(&mut self) {
        loop {
            if let Some(mut e) = self.entries.pop() {
                match &mut e.value {
                    Value::Dict(d) => self.entries.append(&mut d.entries),
                    Value::Stream(v) => self.items.append(v),
                }
            } else if let Some(mut it) = self.items.pop() {
                match &mut it {
                    Item::List(l) => self.take_list(l),
                    Item::Dict(d) => self.entries.append(&mut d.entries),
                    _ => {}
                }
            } else {
                return;
            }
        }
    }

    fn take_list(&mut self, l: &mut List) {
        match l {
            List::Items(v) => self.items.append(v),
            List::Uniform { value, .. } => self
                .items
                .push(std::mem::replace(value.as_mut(), Item::Label(0))),
            _ => {}
        }
    }
}

impl Item {
    /// True if the item holds a dictionary or a list of items (something whose drop may recurse);
    /// constant time, since it is asked at every level of a teardown.
    fn nests(&self) -> bool {
        match self {
            Item::Dict(_) => true,
            Item::List(List::Items(v)) => !v.is_empty(),
            Item::List(List::Uniform { value, .. }) => {
                matches!(**value, Item::List(_) | Item::Dict(_))
            }
            _ => false,
        }
    }
}

impl Entry {
    fn nests(&self) -> bool {
        match &self.value {
            Value::Dict(d) => !d.entries.is_empty(),
            Value::Stream(v) => v.iter().any(Item::nests),
        }
    }
}

impl Drop for Dict {
    fn drop(&mut self) {
        if self.entries.iter().any(Entry::nests) {
            let mut t = Teardown::default();
            t.entries.append(&mut self.entries);
            t.run();
        }
    }
}

impl Drop for List {
    fn drop(&mut self) {
        let deep = match self {
            List::Items(v) => v.iter().any(Item::nests),
            List::Uniform { value, .. } => matches!(**value, Item::List(_) | Item::Dict(_)),
            _ => false,
        };
        if deep {
            let mut t = Teardown::default();
            t.take_list(self);
            t.run();
        }
    }
}

/// Approximate heap and inline size of a value in bytes (what a macro expansion copies), computed
/// without recursion.
pub fn value_bytes(v: &Value) -> usize {
    let mut total = std::mem::size_of::<Value>();
    let mut items: Vec<&Item> = Vec::new();
    let mut dicts: Vec<&Dict> = Vec::new();
    match v {
        Value::Dict(d) => dicts.push(d),
        Value::Stream(s) => items.extend(s.iter()),
    }
    loop {
        if let Some(d) = dicts.pop() {
            for e in &d.entries {
                total += std::mem::size_of::<Entry>() + e.key.as_str().len();
                match &e.value {
                    Value::Dict(d) => dicts.push(d),
                    Value::Stream(s) => items.extend(s.iter()),
                }
            }
        } else if let Some(it) = items.pop() {
            total += std::mem::size_of::<Item>();
            match it {
                Item::Word(s) | Item::Str(s) | Item::Verbatim(s) => total += s.len(),
                Item::Dims(Dims::Numeric(v)) => total += 8 * v.len(),
                Item::Dims(Dims::Symbolic(s)) => total += s.len(),
                Item::Dict(d) => dicts.push(d),
                Item::List(l) => match l {
                    List::Labels(v) => total += 8 * v.len(),
                    List::Scalars(v) => total += 8 * v.len(),
                    List::Tuples { data, .. } => total += 8 * data.len(),
                    List::Ragged { offsets, data } => total += 8 * (offsets.len() + data.len()),
                    List::Items(v) => items.extend(v.iter()),
                    List::Uniform { value, .. } => items.push(value),
                },
                _ => {}
            }
        } else {
            return total;
        }
    }
}
