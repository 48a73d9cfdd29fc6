//! Functions of one variable (time, s) as OpenFOAM's `Function1` reads them from a keyword of a
//! patch dictionary: `constant` and `table` with linear interpolation.
//!
//! | form                                   | meaning                                        |
//! |----------------------------------------|------------------------------------------------|
//! | `key 1.5;` or `key (1 0 0);`           | a constant                                     |
//! | `key constant 1.5;`                    | a constant                                     |
//! | `key table ((0 0) (1 2.5));`           | piecewise linear in the first column           |
//!
//! A table reads `outOfBounds` (`clamp`, the default; `error`; `warn`, which clamps; `repeat`) and
//! `interpolationScheme` (only `linear`) from the dictionary that holds the keyword (or from its
//! `<key>Coeffs` sub-dictionary), as OpenFOAM v1912 does.

use super::value::FieldValue;
use crate::foam::Pos;
use crate::foam::write::fmt_scalar;
use crate::foam::{Dict, FoamError, FoamResult, Item, List};

/// What a table does outside its first and last abscissa.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutOfBounds {
    /// The end value (OpenFOAM's default).
    Clamp,
    /// An error naming the abscissa.
    Error,
    /// The end value (OpenFOAM also prints a warning).
    Warn,
    /// Periodic in the table's range.
    Repeat,
}

/// A function of time, `constant` or `table`.
#[derive(Clone, Debug, PartialEq)]
pub enum Function1<T> {
    /// The same value at every time.
    Constant(T),
    /// Linear interpolation between (time, value) rows with increasing times.
    Table {
        /// The rows (s, value).
        rows: Vec<(f64, T)>,
        /// Behaviour outside the rows' range.
        bounds: OutOfBounds,
    },
}

const SUPPORTED: &str = "a value, 'constant <value>', 'table ((t0 v0) (t1 v1) ...)'";

impl<T: FieldValue> Function1<T> {
    /// Reads keyword `key` of `d`.
    pub fn read(d: &Dict, key: &str) -> FoamResult<Function1<T>> {
        let e = d.require(key)?;
        let bad = |what: &str| {
            FoamError::at(
                &e.pos,
                format!(
                    "keyword '{key}': {what}; a {} Function1 is one of: {SUPPORTED}",
                    T::TYPE
                ),
            )
        };
        let s = e.stream()?;
        match s {
            [v] if T::from_item(v).is_some() => Ok(Function1::Constant(
                T::from_item(v).ok_or_else(|| bad("not a value"))?,
            )),
            [Item::Word(w), v] if w == "constant" => T::from_item(v)
                .map(Function1::Constant)
                .ok_or_else(|| bad(&format!("'constant' needs a {}", T::TYPE))),
            // OpenFOAM writes the row count before the list.
            [Item::Word(w), Item::List(l)] | [Item::Word(w), Item::Label(_), Item::List(l)]
                if w == "table" =>
            {
                if let [_, Item::Label(n), _] = s
                    && *n != l.len() as i64
                {
                    return Err(bad(&format!("the table has {} rows, not {n}", l.len())));
                }
                let coeffs = d.opt_dict(&format!("{key}Coeffs"))?.unwrap_or(d);
                let rows = table_rows::<T>(l, &e.pos, key)?;
                let bounds = match coeffs.word_or("outOfBounds", "clamp")? {
                    "clamp" => OutOfBounds::Clamp,
                    "error" => OutOfBounds::Error,
                    "warn" => OutOfBounds::Warn,
                    "repeat" => OutOfBounds::Repeat,
                    other => {
                        return Err(bad(&format!(
                            "outOfBounds '{other}' is not one of clamp, error, warn, repeat"
                        )));
                    }
                };
                let scheme = coeffs.word_or("interpolationScheme", "linear")?;
                if scheme != "linear" {
                    return Err(bad(&format!(
                        "interpolationScheme '{scheme}': only linear is supported"
                    )));
                }
                Ok(Function1::Table { rows, bounds })
            }
            [Item::Word(w), ..] if w == "table" || w == "constant" => {
                Err(bad(&format!("malformed '{w}' entry")))
            }
            [Item::Word(w), ..] => Err(bad(&format!("unsupported Function1 type '{w}'"))),
            _ => Err(bad("unrecognised value")),
        }
    }

    /// The value at time `t` (s); an error only for a table with `outOfBounds error` outside its
    /// range.
    pub fn value(&self, t: f64) -> FoamResult<T> {
        match self {
            Function1::Constant(v) => Ok(*v),
            Function1::Table { rows, bounds } => {
                let (t0, v0) = rows[0];
                let (t1, v1) = rows[rows.len() - 1];
                let mut x = t;
                if x < t0 || x > t1 {
                    match bounds {
                        OutOfBounds::Error => {
                            return Err(FoamError::msg(format!(
                                "table: time {x} is outside the table's range [{t0}, {t1}] \
                                 (outOfBounds error)"
                            )));
                        }
                        OutOfBounds::Clamp | OutOfBounds::Warn => {
                            return Ok(if x < t0 { v0 } else { v1 });
                        }
                        OutOfBounds::Repeat => {
                            let span = t1 - t0;
                            if span > 0.0 {
                                x = t0 + (x - t0).rem_euclid(span);
                            } else {
                                return Ok(v0);
                            }
                        }
                    }
                }
                // The last row at or below x; x inside [t0, t1] here.
                let i = rows.partition_point(|r| r.0 <= x).saturating_sub(1);
                if i + 1 >= rows.len() {
                    return Ok(rows[rows.len() - 1].1);
                }
                let (xa, ya) = rows[i];
                let (xb, yb) = rows[i + 1];
                let w = (x - xa) / (xb - xa);
                Ok(ya * (1.0 - w) + yb * w)
            }
        }
    }

    /// The entry's text after the keyword, as it is written back (`constant 1`, `table (...)`).
    pub fn text(&self, precision: usize) -> String {
        let mut s = String::new();
        let push = |v: &T, s: &mut String| {
            if T::N == 1 {
                fmt_scalar(v.cmpt(0), precision, s);
            } else {
                s.push('(');
                for d in 0..T::N {
                    if d > 0 {
                        s.push(' ');
                    }
                    fmt_scalar(v.cmpt(d), precision, s);
                }
                s.push(')');
            }
        };
        match self {
            Function1::Constant(v) => {
                s.push_str("constant ");
                push(v, &mut s);
            }
            Function1::Table { rows, .. } => {
                s.push_str("table\n");
                s.push_str(&format!("{}\n(\n", rows.len()));
                for (t, v) in rows {
                    s.push('(');
                    fmt_scalar(*t, precision, &mut s);
                    s.push(' ');
                    push(v, &mut s);
                    s.push_str(")\n");
                }
                s.push(')');
            }
        }
        s
    }

    /// The entry as items (the generic and binary writers).
    pub fn to_items(&self) -> Vec<Item> {
        match self {
            Function1::Constant(v) => vec![Item::Word("constant".into()), v.to_item()],
            Function1::Table { rows, .. } => vec![
                Item::Word("table".into()),
                Item::List(List::Items(
                    rows.iter()
                        .map(|(t, v)| Item::List(List::Items(vec![Item::Scalar(*t), v.to_item()])))
                        .collect(),
                )),
            ],
        }
    }

    /// The non-default table keywords to write beside the entry (`outOfBounds`).
    pub fn bounds_word(&self) -> Option<&'static str> {
        match self {
            Function1::Table { bounds, .. } => match bounds {
                OutOfBounds::Clamp => None,
                OutOfBounds::Error => Some("error"),
                OutOfBounds::Warn => Some("warn"),
                OutOfBounds::Repeat => Some("repeat"),
            },
            Function1::Constant(_) => None,
        }
    }
}

fn table_rows<T: FieldValue>(l: &List, pos: &Pos, key: &str) -> FoamResult<Vec<(f64, T)>> {
    let bad = |what: String| {
        FoamError::at(
            pos,
            format!(
                "keyword '{key}': table {what}; expected rows '(time {t})' in increasing time, \
                 e.g. table ((0 {ex}) (1 {ex}))",
                t = T::TYPE,
                ex = if T::N == 1 { "0" } else { "(0 0 0)" }
            ),
        )
    };
    let mut rows: Vec<(f64, T)> = Vec::with_capacity(l.len());
    for (i, row) in l.items().iter().enumerate() {
        let cells = row
            .as_list()
            .map(List::items)
            .ok_or_else(|| bad(format!("row {i} is not a (time value) pair")))?;
        let [t, v] = cells.as_slice() else {
            return Err(bad(format!("row {i} has {} entries, not 2", cells.len())));
        };
        let t = t
            .as_f64()
            .ok_or_else(|| bad(format!("row {i}: the time is not a number")))?;
        let v = T::from_item(v).ok_or_else(|| bad(format!("row {i}: not a {}", T::TYPE)))?;
        if let Some((tp, _)) = rows.last()
            && t <= *tp
        {
            return Err(bad(format!(
                "row {i}: time {t} does not increase (after {tp})"
            )));
        }
        rows.push((t, v));
    }
    if rows.is_empty() {
        return Err(bad("is empty".into()));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn dict(text: &str) -> Dict {
        crate::foam::parse_str(text, None).unwrap().body
    }

    #[test]
    fn constant_forms() {
        let d = dict("a 2.5; b constant (1 2 3);");
        assert_eq!(
            Function1::<f64>::read(&d, "a").unwrap(),
            Function1::Constant(2.5)
        );
        let b = Function1::<Vector3<f64>>::read(&d, "b").unwrap();
        assert_eq!(b.value(7.0).unwrap(), Vector3::new(1.0, 2.0, 3.0));
    }

    #[test]
    fn table_interpolates_and_clamps() {
        let d = dict("q table ((0 0) (0.5 2) (1 3));");
        let f = Function1::<f64>::read(&d, "q").unwrap();
        assert_eq!(f.value(0.25).unwrap(), 1.0);
        assert_eq!(f.value(0.75).unwrap(), 2.5);
        assert_eq!(f.value(0.5).unwrap(), 2.0);
        assert_eq!(f.value(-1.0).unwrap(), 0.0);
        assert_eq!(f.value(4.0).unwrap(), 3.0);
        let d = dict("u table ((0 (0 0 0)) (2 (2 -4 0))); outOfBounds error;");
        let f = Function1::<Vector3<f64>>::read(&d, "u").unwrap();
        assert_eq!(f.value(0.5).unwrap(), Vector3::new(0.5, -1.0, 0.0));
        let e = f.value(2.5).unwrap_err().to_string();
        assert!(e.contains("outside"), "{e}");
        let d = dict("q table ((0 0) (1 2)); outOfBounds repeat;");
        let f = Function1::<f64>::read(&d, "q").unwrap();
        assert_eq!(f.value(1.25).unwrap(), 0.5);
    }

    #[test]
    fn bad_tables_and_types_are_named() {
        let d = dict("q table ((0 0) (0 1));\nr sine 1;\ns table ((0 (1 2 3)));");
        let e = Function1::<f64>::read(&d, "q").unwrap_err().to_string();
        assert!(e.contains("does not increase") && e.contains(":1:"), "{e}");
        let e = Function1::<f64>::read(&d, "r").unwrap_err().to_string();
        assert!(e.contains("'sine'") && e.contains("table"), "{e}");
        let e = Function1::<f64>::read(&d, "s").unwrap_err().to_string();
        assert!(e.contains("not a scalar"), "{e}");
    }
}
