//! What the function objects write under `postProcessing/`, as v1912 writes it: the files of its
//! `writeFile` class (`postProcessing/<name>/<startTime>/<file>.dat`, a second run from the same
//! start time writing `<file>_<startTime>.dat`), the C++ stream formats of their columns, and the
//! iteration order of v1912's `wordHashSet`, which orders some of their rows.
//!
//! A `writeFile` stream is `scientific` at the object's `writePrecision` (controlDict's by
//! default); its text columns are padded to `writePrecision + 8` characters, left-aligned once the
//! first header line has set `left` on the stream (v1912's manipulators are sticky).

use std::io::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use crate::case::{TimeFormat, time_name};
use crate::foam::{Dict, FoamError, FoamResult};

/// v1912's `writeFile::addChars`: a column is `writePrecision + 8` characters wide.
const ADD_CHARS: usize = 8;

/// A number as a C++ stream writes it in `scientific` at precision `p`: `1.234560e-01`.
pub fn sci(x: f64, p: usize) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let s = format!("{x:.p$e}");
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    let e: i32 = e.parse().unwrap_or(0);
    format!("{m}e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs())
}

/// A vector as OpenFOAM writes it on a `scientific` stream: `(1.000000e+00 0.000000e+00 ...)`.
pub fn sci_vec(v: &Vector3<f64>, p: usize) -> String {
    format!("({} {} {})", sci(v.x, p), sci(v.y, p), sci(v.z, p))
}

/// A number as a C++ stream writes it in its default format at precision `p` (`%g`).
pub fn general(x: f64, p: usize) -> String {
    crate::linalg::fmt_g_prec(x, p)
}

/// A vector in the default format at precision `p`: `(0.05 0.05 0.005)`.
pub fn gen_vec(v: &Vector3<f64>, p: usize) -> String {
    format!(
        "({} {} {})",
        general(v.x, p),
        general(v.y, p),
        general(v.z, p)
    )
}

/// A vector as a log line shows it (`Info`, at the log precision).
pub fn log_vec(v: &Vector3<f64>) -> String {
    use crate::linalg::fmt_log;
    format!("({} {} {})", fmt_log(v.x), fmt_log(v.y), fmt_log(v.z))
}

/// `s` right-aligned in `w` characters (`std::setw`, the stream's default alignment).
pub fn right(s: &str, w: usize) -> String {
    format!("{s:>w$}")
}

/// `s` left-aligned in `w` characters (`std::setw` after `setf(ios_base::left)`).
pub fn left(s: &str, w: usize) -> String {
    format!("{s:<w$}")
}

/// How a function object writes: `writePrecision` (object's, else controlDict's) and the time
/// names of its rows and directories.
#[derive(Clone, Copy, Debug)]
pub struct Style {
    /// Digits of the numbers.
    pub precision: usize,
    /// controlDict's `timeFormat`.
    pub time_format: TimeFormat,
    /// controlDict's `timePrecision`.
    pub time_precision: usize,
}

impl Style {
    /// The style of function object `dict` (its own `writePrecision`, if given).
    pub fn read(dict: &Dict, base: Style) -> FoamResult<Style> {
        let p = dict.label_or("writePrecision", base.precision as i64)?;
        if p < 0 {
            return Err(FoamError::at(
                &dict.require("writePrecision")?.pos,
                format!("writePrecision {p}: must be 0 or more"),
            ));
        }
        Ok(Style {
            precision: p as usize,
            ..base
        })
    }

    /// The width of a column (`writeFile::charWidth`).
    pub fn width(&self) -> usize {
        self.precision + ADD_CHARS
    }

    /// The name of time `t` (`Time::timeName`).
    pub fn time_name(&self, t: f64) -> String {
        time_name(t, self.time_format, self.time_precision)
    }

    /// `writeCommented`: `# ` and `text` padded to the column width less two.
    pub fn commented(&self, text: &str) -> String {
        if text.is_empty() {
            "#".into()
        } else {
            format!("# {}", left(text, self.width().saturating_sub(2)))
        }
    }

    /// `writeTabbed`: a tab and `text` padded to the column width.
    pub fn tabbed(&self, text: &str) -> String {
        format!("\t{}", left(text, self.width()))
    }

    /// `writeHeaderValue`: `# Faces       : 20`.
    pub fn header_value(&self, property: &str, value: &str) -> String {
        format!(
            "# {}: {value}\n",
            left(property, self.width().saturating_sub(2))
        )
    }

    /// `writeCurrentTime`: the time name padded to the column width.
    pub fn current_time(&self, t: f64) -> String {
        left(&self.time_name(t), self.width())
    }
}

/// `postProcessing/<name>/<start time name>`: where a function object started at `t0` writes.
pub fn output_dir(case_dir: &Path, name: &str, start_name: &str) -> PathBuf {
    case_dir.join("postProcessing").join(name).join(start_name)
}

/// One output file, appended to as the run goes (each write flushed, as v1912's `endl` does).
#[derive(Debug)]
pub struct OutFile {
    path: PathBuf,
    file: std::fs::File,
}

impl OutFile {
    /// Creates (truncates) `path` and its directory.
    pub fn create(path: PathBuf) -> FoamResult<OutFile> {
        if let Some(d) = path.parent() {
            std::fs::create_dir_all(d)
                .map_err(|e| FoamError::file(d, format!("cannot create directory: {e}")))?;
        }
        let file = std::fs::File::create(&path)
            .map_err(|e| FoamError::file(&path, format!("cannot create: {e}")))?;
        Ok(OutFile { path, file })
    }

    /// v1912's `writeFile::createFile`: `<dir>/<stem>.dat`, or `<dir>/<stem>_<start>.dat` if
    /// the first exists already (a second run from the same start time).
    pub fn create_dat(dir: &Path, stem: &str, start_name: &str) -> FoamResult<OutFile> {
        let mut path = dir.join(format!("{stem}.dat"));
        if path.exists() {
            path = dir.join(format!("{stem}_{start_name}.dat"));
        }
        OutFile::create(path)
    }

    /// Appends `text`.
    pub fn write(&mut self, text: &str) -> FoamResult<()> {
        self.file
            .write_all(text.as_bytes())
            .map_err(|e| FoamError::file(&self.path, format!("cannot write: {e}")))
    }
}

/// Bob Jenkins' lookup3 `hashlittle` (public domain), the hash of v1912's strings
/// (`string::hash`).
pub fn jenkins_hash(key: &[u8], seed: u32) -> u32 {
    let mut a: u32 = 0xdead_beef_u32
        .wrapping_add(key.len() as u32)
        .wrapping_add(seed);
    let (mut b, mut c) = (a, a);
    let word = |k: &[u8], i: usize| -> u32 {
        (0..4).fold(0u32, |w, j| {
            w | (k.get(i + j).copied().unwrap_or(0) as u32) << (8 * j)
        })
    };
    let mut k = key;
    while k.len() > 12 {
        a = a.wrapping_add(word(k, 0));
        b = b.wrapping_add(word(k, 4));
        c = c.wrapping_add(word(k, 8));
        mix(&mut a, &mut b, &mut c);
        k = &k[12..];
    }
    if k.is_empty() {
        return c;
    }
    // The last 1-12 bytes, zero-padded (the same sums as the byte-wise tail of hashlittle).
    a = a.wrapping_add(word(k, 0));
    b = b.wrapping_add(word(k, 4));
    c = c.wrapping_add(word(k, 8));
    final_mix(&mut a, &mut b, &mut c);
    c
}

/// lookup3's `mix`: six steps `x -= z; x ^= rot(z, r); z += y` over the rotations of (a, b, c).
fn mix(a: &mut u32, b: &mut u32, c: &mut u32) {
    for (i, r) in [4, 6, 8, 16, 19, 4].into_iter().enumerate() {
        // Steps cycle (a, c, b), (b, a, c), (c, b, a).
        let (x, z, y) = match i % 3 {
            0 => (&mut *a, &mut *c, &mut *b),
            1 => (&mut *b, &mut *a, &mut *c),
            _ => (&mut *c, &mut *b, &mut *a),
        };
        *x = x.wrapping_sub(*z);
        *x ^= z.rotate_left(r);
        *z = z.wrapping_add(*y);
    }
}

/// lookup3's `final`: seven steps `z ^= y; z -= rot(y, r)` over (c, b), (a, c), (b, a), ...
fn final_mix(a: &mut u32, b: &mut u32, c: &mut u32) {
    for (i, r) in [14, 11, 25, 16, 4, 14, 24].into_iter().enumerate() {
        let (z, y) = match i % 3 {
            0 => (&mut *c, &*b),
            1 => (&mut *a, &*c),
            _ => (&mut *b, &*a),
        };
        *z ^= *y;
        *z = z.wrapping_sub(y.rotate_left(r));
    }
}

/// The order in which v1912 iterates a `wordHashSet` built by inserting `names` in this order:
/// 128 buckets to start (doubled when more than 0.8 full), a bucket's newest entry first,
/// buckets in index order; a repeated name is kept once, where it was first inserted.
pub fn hash_set_order(names: &[String]) -> Vec<String> {
    let mut capacity = 128usize;
    let mut table: Vec<Vec<String>> = vec![Vec::new(); capacity];
    let index = |s: &str, cap: usize| jenkins_hash(s.as_bytes(), 0) as usize & (cap - 1);
    let mut size = 0usize;
    for n in names {
        let i = index(n, capacity);
        if table[i].iter().any(|x| x == n) {
            continue;
        }
        table[i].insert(0, n.clone());
        size += 1;
        if size as f64 / capacity as f64 > 0.8 {
            let new_cap = 2 * capacity;
            let mut new_table: Vec<Vec<String>> = vec![Vec::new(); new_cap];
            for bucket in &table {
                for s in bucket {
                    new_table[index(s, new_cap)].insert(0, s.clone());
                }
            }
            table = new_table;
            capacity = new_cap;
        }
    }
    table.into_iter().flatten().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpp_stream_formats() {
        assert_eq!(sci(0.001, 6), "1.000000e-03");
        assert_eq!(sci(-5.149569, 6), "-5.149569e+00");
        assert_eq!(sci(0.0, 6), "0.000000e+00");
        assert_eq!(sci(1e300, 2), "1.00e+300");
        assert_eq!(general(-1e300, 6), "-1e+300");
        assert_eq!(general(0.645768, 6), "0.645768");
        let s = Style {
            precision: 6,
            time_format: TimeFormat::General,
            time_precision: 6,
        };
        assert_eq!(s.commented("Time"), "# Time        ");
        assert_eq!(s.tabbed("field"), "\tfield         ");
        assert_eq!(s.header_value("Faces", "20"), "# Faces       : 20\n");
        assert_eq!(
            s.header_value("Scale factor", "1.000000e+00"),
            "# Scale factor: 1.000000e+00\n"
        );
        assert_eq!(s.current_time(0.005), "0.005         ");
    }

    /// lookup3's published check values (Bob Jenkins' driver5: hashlittle("", 0) = 0xdeadbeef,
    /// "Four score and seven years ago" with seeds 0 and 1).
    #[test]
    fn jenkins_hash_check_values() {
        assert_eq!(jenkins_hash(b"", 0), 0xdead_beef);
        assert_eq!(jenkins_hash(b"", 0xdead_beef), 0xbd5b_7dde);
        assert_eq!(
            jenkins_hash(b"Four score and seven years ago", 0),
            0x1777_0551
        );
        assert_eq!(
            jenkins_hash(b"Four score and seven years ago", 1),
            0xcd62_8161
        );
    }
}
