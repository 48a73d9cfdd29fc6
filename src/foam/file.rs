//! A parsed OpenFOAM file as a value: header, entries and top-level items.

use std::path::PathBuf;

use super::pos::Pos;
use super::value::{Dict, Entry, Item, Key, Value};

/// A parsed OpenFOAM file: its `FoamFile` header, its entries, and any top-level tokens that are not
/// entries (the list of a `points` or `boundary` file, the two lists of a `faceCompactList`).
#[derive(Clone, Debug, Default)]
pub struct FoamFile {
    /// The `FoamFile { ... }` header, if the file has one.
    pub header: Option<Dict>,
    /// Entries after the header.
    pub body: Dict,
    /// Top-level tokens that are not entries, in order.
    pub items: Vec<Item>,
    /// The file read (after `.gz` resolution), if any.
    pub path: Option<PathBuf>,
}

impl FoamFile {
    /// A new file with a header of the given class and object name (`location` optional).
    pub fn new(class: &str, object: &str, location: Option<&str>) -> Self {
        let mut h = Dict::default();
        let mut put = |k: &str, v: Item| {
            h.entries.push(Entry {
                key: Key::Word(k.to_string()),
                value: Value::Stream(vec![v]),
                pos: Pos::default(),
            })
        };
        put("version", Item::Word("2.0".into()));
        put("format", Item::Word("ascii".into()));
        put("class", Item::Word(class.into()));
        if let Some(l) = location {
            put("location", Item::Str(l.into()));
        }
        put("object", Item::Word(object.into()));
        FoamFile {
            header: Some(h),
            ..Default::default()
        }
    }

    /// The header's `class`, if any.
    pub fn class(&self) -> Option<&str> {
        self.header.as_ref().and_then(|h| h.word("class").ok())
    }
}
