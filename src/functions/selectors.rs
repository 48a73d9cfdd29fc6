//! The `fields` of a function object: names and regular expressions, matched against the fields
//! there are.

use crate::foam::{self, Dict, FoamResult};

/// One entry of a `fields` list: a name, or (quoted) a regular expression.
#[derive(Clone, Debug, PartialEq)]
pub enum Selector {
    /// A field name.
    Name(String),
    /// A regular expression over the field names (anchored at both ends).
    Pattern(String),
}

/// The entries of list `key` of `dict` (`fields (p U "alpha.*");`).
pub fn read_selectors(dict: &Dict, key: &str) -> FoamResult<Vec<Selector>> {
    let e = dict.require(key)?;
    let bad = || {
        foam::FoamError::at(
            &e.pos,
            format!("{key}: expected a list of field names, such as `{key} (p U);`"),
        )
    };
    let items = match dict.stream(key)? {
        [foam::Item::List(l)] => l.items(),
        _ => return Err(bad()),
    };
    items
        .iter()
        .map(|it| match it {
            foam::Item::Word(w) => Ok(Selector::Name(w.clone())),
            foam::Item::Str(p) => Ok(Selector::Pattern(p.clone())),
            _ => Err(bad()),
        })
        .collect()
}

/// The field names `selectors` give: each name (available or not), the available names each
/// pattern matches; in the order given, each once.
pub fn select(selectors: &[Selector], available: &[String]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for s in selectors {
        match s {
            Selector::Name(w) => {
                if !out.contains(w) {
                    out.push(w.clone());
                }
            }
            Selector::Pattern(p) => {
                for n in available {
                    if crate::foam::value::pattern_matches(p, n) && !out.contains(n) {
                        out.push(n.clone());
                    }
                }
            }
        }
    }
    out
}
