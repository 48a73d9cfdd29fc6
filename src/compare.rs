//! Comparing two cases' results (ours against MPPICFoam's): parcels matched by `origId`, fields cell
//! by cell, with differences relative to the field's scale.

use std::collections::HashMap;
use std::path::Path;

use crate::foam::{self, FoamError, FoamResult, Item};

/// Differences of one cloud at one time.
#[derive(Clone, Debug)]
pub struct CloudDiff {
    /// Time directory name.
    pub time: String,
    /// Parcels in the first case.
    pub n_a: usize,
    /// Parcels in the second case.
    pub n_b: usize,
    /// Parcels present in both (by `origId`).
    pub matched: usize,
    /// Largest position difference over the extent of the first cloud's positions.
    pub max_dx_rel: f64,
    /// Largest velocity difference over the largest speed of the first cloud.
    pub max_du_rel: f64,
    /// Per component (x, y, z): the largest position difference over the cloud's extent and the
    /// largest velocity difference over its largest speed (to leave out a direction the mesh does
    /// not resolve, where both codes carry amplified round-off).
    pub max_axis_rel: [(f64, f64); 3],
    /// Largest diameter difference over the largest diameter of the first cloud (`None` when a
    /// case has no `d` file).
    pub max_dd_rel: Option<f64>,
    /// `origId` of the parcel with the largest position difference.
    pub worst: i64,
}

/// Position (m), velocity (m/s) and diameter (m, NaN when the case has no `d` file) of a parcel.
type State = ([f64; 3], [f64; 3], f64);

/// A cloud's parcels by `origId`.
fn read_cloud(dir: &Path) -> FoamResult<HashMap<i64, State>> {
    let pos = foam::read_file(&dir.join("positions"))?;
    let bad = |what: &str| FoamError::file(&dir.join("positions"), what.to_string());
    let recs = pos
        .items
        .iter()
        .find_map(Item::as_list)
        .ok_or_else(|| bad("expected a list of parcels"))?
        .items();
    let x: Vec<[f64; 3]> = recs
        .chunks(2)
        .map(|r| {
            r[0].as_list()
                .and_then(|l| l.to_scalars())
                .filter(|v| v.len() == 3)
                .map(|v| [v[0], v[1], v[2]])
                .ok_or_else(|| bad("expected (x y z) celli"))
        })
        .collect::<FoamResult<_>>()?;
    let list = |name: &str| -> FoamResult<foam::List> {
        let f = foam::read_file(&dir.join(name))?;
        f.items
            .iter()
            .find_map(Item::as_list)
            .cloned()
            .ok_or_else(|| FoamError::file(&dir.join(name), "expected a list"))
    };
    let u = list("U")?
        .to_tuples(3)
        .ok_or_else(|| FoamError::file(&dir.join("U"), "expected vectors"))?;
    let ids = list("origId")?
        .to_labels()
        .ok_or_else(|| FoamError::file(&dir.join("origId"), "expected labels"))?;
    let d = if dir.join("d").exists() || dir.join("d.gz").exists() {
        list("d")?
            .to_scalars()
            .ok_or_else(|| FoamError::file(&dir.join("d"), "expected scalars"))?
    } else {
        vec![f64::NAN; x.len()]
    };
    if u.len() != 3 * x.len() || ids.len() != x.len() || d.len() != x.len() {
        return Err(FoamError::file(
            dir,
            "positions, U, d and origId have different lengths",
        ));
    }
    Ok(ids
        .iter()
        .enumerate()
        .map(|(i, &id)| (id, (x[i], [u[3 * i], u[3 * i + 1], u[3 * i + 2]], d[i])))
        .collect())
}

/// Compares `a/<time>/lagrangian/<cloud>` with `b/<time>/lagrangian/<cloud>`.
pub fn compare_cloud(a: &Path, b: &Path, cloud: &str, time: &str) -> FoamResult<CloudDiff> {
    let da = read_cloud(&a.join(time).join("lagrangian").join(cloud))?;
    let db = read_cloud(&b.join(time).join("lagrangian").join(cloud))?;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut umax: f64 = 0.0;
    let mut dmax: f64 = 0.0;
    for (x, u, dia) in da.values() {
        dmax = dmax.max(*dia);
        for k in 0..3 {
            lo[k] = lo[k].min(x[k]);
            hi[k] = hi[k].max(x[k]);
        }
        umax = umax.max((u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt());
    }
    let extent = (0..3)
        .map(|k| hi[k] - lo[k])
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let umax = umax.max(f64::MIN_POSITIVE);
    let mut d = CloudDiff {
        time: time.to_string(),
        n_a: da.len(),
        n_b: db.len(),
        matched: 0,
        max_dx_rel: 0.0,
        max_du_rel: 0.0,
        max_axis_rel: [(0.0, 0.0); 3],
        max_dd_rel: Some(0.0),
        worst: -1,
    };
    let mut ids: Vec<&i64> = da.keys().collect();
    ids.sort();
    for id in ids {
        let (Some((xa, ua, dia)), Some((xb, ub, dib))) = (da.get(id), db.get(id)) else {
            continue;
        };
        d.matched += 1;
        let dx = ((0..3).map(|k| (xa[k] - xb[k]).powi(2)).sum::<f64>()).sqrt() / extent;
        let du = ((0..3).map(|k| (ua[k] - ub[k]).powi(2)).sum::<f64>()).sqrt() / umax;
        if dx > d.max_dx_rel {
            d.max_dx_rel = dx;
            d.worst = *id;
        }
        d.max_du_rel = d.max_du_rel.max(du);
        for (k, m) in d.max_axis_rel.iter_mut().enumerate() {
            m.0 = m.0.max((xa[k] - xb[k]).abs() / extent);
            m.1 = m.1.max((ua[k] - ub[k]).abs() / umax);
        }
        if dia.is_nan() || dib.is_nan() {
            d.max_dd_rel = None;
        } else if let Some(m) = d.max_dd_rel.as_mut() {
            *m = m.max((dia - dib).abs() / dmax.max(f64::MIN_POSITIVE));
        }
    }
    Ok(d)
}

/// Differences of one field at one time: internal values and patch `value` entries.
#[derive(Clone, Debug)]
pub struct FieldDiff {
    /// Field (file) name.
    pub name: String,
    /// Time directory name.
    pub time: String,
    /// Components per value (1 scalar, 3 vector, 6 symmTensor, 9 tensor).
    pub width: usize,
    /// Values compared (internal plus boundary).
    pub n_values: usize,
    /// Largest |a| over the first case's values (norm over components): the scale of the differences.
    pub scale: f64,
    /// Largest |a - b| over the internal values, divided by `scale`.
    pub max_internal_rel: f64,
    /// Largest |a - b| over the patch values present in both files, divided by `scale`.
    pub max_boundary_rel: f64,
    /// Index of the internal value (cell or face) with the largest difference.
    pub worst: usize,
}

/// A field's values as written: `uniform v` (one value) or `nonuniform List<T> n (...)`.
enum Values {
    Uniform(Vec<f64>),
    List(Vec<f64>),
}

impl Values {
    /// The `i`-th value (`width` components).
    fn at(&self, i: usize, width: usize) -> &[f64] {
        match self {
            Values::Uniform(v) => v,
            Values::List(v) => &v[i * width..(i + 1) * width],
        }
    }
    /// Number of values, `None` for a uniform one.
    fn count(&self, width: usize) -> Option<usize> {
        match self {
            Values::Uniform(_) => None,
            Values::List(v) => Some(v.len() / width),
        }
    }
}

/// Components of one value of a field class.
fn class_width(class: &str) -> Option<usize> {
    // `volVectorField::Internal` (v1912's UTrans, UCoeff): the values under `value`, no patches.
    let class = class.strip_suffix("::Internal").unwrap_or(class);
    let base = class
        .strip_prefix("vol")
        .or_else(|| class.strip_prefix("surface"))
        .or_else(|| class.strip_prefix("point"))?;
    match base {
        "ScalarField" => Some(1),
        "VectorField" => Some(3),
        "SymmTensorField" => Some(6),
        "TensorField" => Some(9),
        _ => None,
    }
}

/// Parses a `uniform v` / `nonuniform List<T> n (...)` entry of `width` components.
fn read_values(entry: &foam::Entry, width: usize, what: &str) -> FoamResult<Values> {
    let items = entry.stream()?;
    let bad = |msg: &str| {
        FoamError::at(
            &entry.pos,
            format!("{what}: {msg}; expected `uniform <value>` or `nonuniform List<...> N (...)`"),
        )
    };
    let one = |it: &Item| -> Option<Vec<f64>> {
        if width == 1 {
            it.as_f64().map(|x| vec![x])
        } else {
            it.as_list()
                .and_then(|l| l.to_scalars())
                .filter(|v| v.len() == width)
        }
    };
    match items.first().and_then(Item::as_word) {
        Some("uniform") => items
            .get(1)
            .and_then(one)
            .map(Values::Uniform)
            .ok_or_else(|| bad("the uniform value has the wrong shape")),
        Some("nonuniform") => {
            let list = items
                .iter()
                .rev()
                .find_map(Item::as_list)
                .ok_or_else(|| bad("no list after `nonuniform`"))?;
            let v = if width == 1 {
                list.to_scalars()
            } else {
                list.to_tuples(width)
            };
            v.map(Values::List)
                .ok_or_else(|| bad("the list has values of the wrong shape"))
        }
        _ => Err(bad("neither `uniform` nor `nonuniform`")),
    }
}

/// Euclidean norm of one value.
fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Compares the field file `a/<time>/<name>` with `b/<time>/<name>` (any vol/surface/point field class):
/// internal values and the `value` entries of the patches both files have.
pub fn compare_field(a: &Path, b: &Path, time: &str, name: &str) -> FoamResult<FieldDiff> {
    let pa = a.join(time).join(name);
    let pb = b.join(time).join(name);
    let fa = foam::read_file(&pa)?;
    let fb = foam::read_file(&pb)?;
    let class = fa.class().unwrap_or("");
    let width = class_width(class).ok_or_else(|| {
        FoamError::file(
            &pa,
            format!("class `{class}` is not a field class (vol/surface/point Scalar/Vector/Tensor Field)"),
        )
    })?;
    let read_parts = |f: &foam::FoamFile| -> FoamResult<(Values, Vec<(String, Values)>)> {
        let key = if f.body.contains("internalField") {
            "internalField"
        } else {
            "value"
        };
        let internal = read_values(f.body.require(key)?, width, key)?;
        let mut patches = Vec::new();
        if let Some(bf) = f.body.opt_dict("boundaryField")? {
            for e in &bf.entries {
                if let Some(d) = e.as_dict()
                    && let Some(v) = d.get("value")
                {
                    let key = e.key.as_str().to_string();
                    patches.push((key.clone(), read_values(v, width, &key)?));
                }
            }
        }
        Ok((internal, patches))
    };
    let (ia, pa_parts) = read_parts(&fa)?;
    let (ib, pb_parts) = read_parts(&fb)?;
    let n = match (ia.count(width), ib.count(width)) {
        (Some(x), Some(y)) if x != y => {
            return Err(FoamError::file(
                &pb,
                format!(
                    "internalField has {y} values, the reference {} has {x}",
                    pa.display()
                ),
            ));
        }
        (Some(x), _) | (None, Some(x)) => x,
        (None, None) => 1,
    };
    let mut d = FieldDiff {
        name: name.to_string(),
        time: time.to_string(),
        width,
        n_values: n,
        scale: 0.0,
        max_internal_rel: 0.0,
        max_boundary_rel: 0.0,
        worst: 0,
    };
    let diff =
        |x: &[f64], y: &[f64]| norm(&x.iter().zip(y).map(|(p, q)| p - q).collect::<Vec<_>>());
    let mut worst_abs: f64 = 0.0;
    for i in 0..n {
        d.scale = d.scale.max(norm(ia.at(i, width)));
        let e = diff(ia.at(i, width), ib.at(i, width));
        if e > worst_abs {
            worst_abs = e;
            d.worst = i;
        }
    }
    let mut worst_b: f64 = 0.0;
    for (key, va) in &pa_parts {
        let Some((_, vb)) = pb_parts.iter().find(|(k, _)| k == key) else {
            continue;
        };
        let m = match (va.count(width), vb.count(width)) {
            (Some(x), Some(y)) if x != y => {
                return Err(FoamError::file(
                    &pb,
                    format!("patch {key} has {y} values, the reference has {x}"),
                ));
            }
            (Some(x), _) | (None, Some(x)) => x,
            (None, None) => 1,
        };
        for i in 0..m {
            d.scale = d.scale.max(norm(va.at(i, width)));
            worst_b = worst_b.max(diff(va.at(i, width), vb.at(i, width)));
            d.n_values += 1;
        }
    }
    let s = d.scale.max(f64::MIN_POSITIVE);
    d.max_internal_rel = worst_abs / s;
    d.max_boundary_rel = worst_b / s;
    Ok(d)
}

/// One line of the cloud summary (e.g. `Current mass in system`) compared over every step.
#[derive(Clone, Debug)]
pub struct LogLine {
    /// The line's label with its section (`Injector model1: - parcels added`).
    pub label: String,
    /// Steps where both logs have the line.
    pub lines: usize,
    /// Steps where the line is the same text in both logs (equal to every printed digit).
    pub equal: usize,
    /// Largest difference of a number on the line: a vector's relative to its largest component,
    /// other numbers (a fate's `number, mass`) each relative to itself.
    pub max_rel: f64,
    /// The first step (1-based) where the text differs.
    pub first_diff: Option<usize>,
}

/// The cloud summaries of two logs compared step by step.
#[derive(Clone, Debug)]
pub struct LogDiff {
    /// Summaries in the first log.
    pub steps_a: usize,
    /// Summaries in the second log.
    pub steps_b: usize,
    /// The lines, in the order they first appear.
    pub lines: Vec<LogLine>,
    /// Lines present in one log's summary but not the other's, as `(step, text)`.
    pub unmatched: Vec<(usize, String)>,
}

impl LogDiff {
    /// The worst relative difference over all lines (infinite when the logs do not line up).
    pub fn worst(&self) -> f64 {
        if self.steps_a != self.steps_b || !self.unmatched.is_empty() {
            return f64::INFINITY;
        }
        self.lines.iter().map(|l| l.max_rel).fold(0.0, f64::max)
    }
}

/// The cloud summary blocks of a log as MPPICFoam prints them once per step: the lines after
/// `Cloud: <cloud>` (not the injector lines `Cloud: <cloud> injector: ...`) up to the next blank line.
pub fn cloud_blocks(log: &str, cloud: &str) -> Vec<Vec<String>> {
    let head = format!("Cloud: {cloud}");
    let mut out = Vec::new();
    let mut cur: Option<Vec<String>> = None;
    for line in log.lines() {
        if let Some(b) = cur.as_mut() {
            if line.trim().is_empty() || line.starts_with("PIMPLE") || line.starts_with("Time =") {
                out.extend(cur.take());
            } else {
                b.push(line.trim_end().to_string());
            }
        } else if line.trim_end() == head {
            cur = Some(Vec::new());
        }
    }
    out.extend(cur);
    out
}

/// The numbers after a line's `=` (vectors' components included); words are skipped.
fn log_numbers(line: &str) -> Vec<f64> {
    line.split_once('=')
        .map(|(_, v)| {
            v.split(|c: char| c == '(' || c == ')' || c == ',' || c.is_whitespace())
                .filter_map(|t| t.parse::<f64>().ok())
                .collect()
        })
        .unwrap_or_default()
}

/// Keys a block's lines by section and label, so that an injector's `- parcels added` and a patch's
/// `- escape` lines are told apart.
fn keyed(block: &[String]) -> Vec<(String, &str)> {
    // (header text, its indentation): lines indented deeper than the header belong to it.
    let mut section: Option<(String, usize)> = None;
    block
        .iter()
        .map(|l| {
            let t = l.trim();
            let indent = l.len() - l.trim_start().len();
            if section.as_ref().is_some_and(|(_, i)| indent <= *i) {
                section = None;
            }
            match t.split_once('=') {
                Some((label, _)) => match &section {
                    Some((h, _)) => (format!("{h} {}", label.trim()), l.as_str()),
                    None => (label.trim().to_string(), l.as_str()),
                },
                None => {
                    section = Some((t.to_string(), indent));
                    (t.to_string(), l.as_str())
                }
            }
        })
        .collect()
}

/// Compares the cloud summaries of two logs (e.g. MPPICFoam's and ours) step by step.
pub fn compare_logs(a: &str, b: &str, cloud: &str) -> LogDiff {
    let (ba, bb) = (cloud_blocks(a, cloud), cloud_blocks(b, cloud));
    let mut lines: Vec<LogLine> = Vec::new();
    let mut index: HashMap<String, usize> = HashMap::new();
    let mut unmatched = Vec::new();
    for (step, (xa, xb)) in ba.iter().zip(&bb).enumerate() {
        let (ka, kb) = (keyed(xa), keyed(xb));
        let other: HashMap<&str, &str> = kb.iter().map(|(k, l)| (k.as_str(), *l)).collect();
        for (k, la) in &ka {
            let Some(lb) = other.get(k.as_str()) else {
                unmatched.push((step + 1, la.to_string()));
                continue;
            };
            let i = *index.entry(k.clone()).or_insert_with(|| {
                lines.push(LogLine {
                    label: k.clone(),
                    lines: 0,
                    equal: 0,
                    max_rel: 0.0,
                    first_diff: None,
                });
                lines.len() - 1
            });
            let line = &mut lines[i];
            line.lines += 1;
            if la == lb {
                line.equal += 1;
                continue;
            }
            line.first_diff.get_or_insert(step + 1);
            let (va, vb) = (log_numbers(la), log_numbers(lb));
            if va.len() != vb.len() {
                line.max_rel = f64::INFINITY;
                continue;
            }
            // A vector's components are relative to its largest one; the numbers of a list such as
            // a fate's `number, mass` each to itself.
            let vector = la.split_once('=').is_some_and(|(_, v)| v.contains('('));
            let line_scale = va.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (x, y) in va.iter().zip(&vb) {
                let scale = if vector { line_scale } else { x.abs() };
                let d = (x - y).abs();
                let rel = if scale > 0.0 {
                    d / scale
                } else if d > 0.0 {
                    f64::INFINITY
                } else {
                    0.0
                };
                line.max_rel = line.max_rel.max(rel);
            }
        }
        let mine: std::collections::HashSet<&str> = ka.iter().map(|(k, _)| k.as_str()).collect();
        for (k, lb) in &kb {
            if !mine.contains(k.as_str()) {
                unmatched.push((step + 1, lb.to_string()));
            }
        }
    }
    LogDiff {
        steps_a: ba.len(),
        steps_b: bb.len(),
        lines,
        unmatched,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, body: &str) {
        std::fs::create_dir_all(dir.join("1")).unwrap();
        let text = format!(
            "FoamFile {{ version 2.0; format ascii; class volVectorField; object U; }}\n\
             dimensions [0 1 -1 0 0 0 0];\n{body}"
        );
        std::fs::write(dir.join("1").join("U"), text).unwrap();
    }

    #[test]
    fn field_differences_are_relative_to_the_largest_value() {
        let root = std::env::temp_dir().join(format!("cf-compare-{}", std::process::id()));
        let (a, b) = (root.join("a"), root.join("b"));
        write(
            &a,
            "internalField nonuniform List<vector> 2((1 0 0)(0 2 0));\n\
             boundaryField { in { type fixedValue; value uniform (4 0 0); } out { type zeroGradient; } }",
        );
        write(
            &b,
            "internalField nonuniform List<vector> 2((1 0 0)(0 2 1));\n\
             boundaryField { in { type fixedValue; value nonuniform List<vector> 1((4 0 2)); } \
             out { type zeroGradient; } }",
        );
        let d = compare_field(&a, &b, "1", "U").unwrap();
        std::fs::remove_dir_all(&root).unwrap();
        assert_eq!(d.width, 3);
        assert_eq!(d.n_values, 3);
        assert_eq!(d.scale, 4.0);
        assert_eq!(d.max_internal_rel, 0.25);
        assert_eq!(d.worst, 1);
        assert_eq!(d.max_boundary_rel, 0.5);
    }

    const LOG_A: &str = "Time = 1\n\nCloud: kinematicCloud injector: model1\n    Added 3 new parcels\n\n\
Cloud: kinematicCloud\n    Current number of parcels       = 3\n    Current mass in system          = 1.5e-05\n\
    Linear momentum                 = (1 -2 0)\n    Injector model1:\n      - parcels added               = 3\n\
    Parcel fate: patch walls (number, mass)\n      - escape                      = 0, 0\n\
    Min cell volume fraction        = 0\n\nPIMPLE: iteration 1\n";

    #[test]
    fn log_summaries_are_compared_by_section_and_label() {
        let b = LOG_A
            .replace("(1 -2 0)", "(1 -2.5 0)")
            .replace(
                "escape                      = 0, 0",
                "escape                      = 1, 2e-6",
            )
            .replace("= 1.5e-05", "= 1.6e-05");
        let d = compare_logs(LOG_A, &b, "kinematicCloud");
        assert_eq!((d.steps_a, d.steps_b), (1, 1));
        assert!(d.unmatched.is_empty(), "{:?}", d.unmatched);
        let get = |l: &str| d.lines.iter().find(|x| x.label == l).unwrap();
        let mass = get("Current mass in system");
        assert_eq!(mass.equal, 0);
        assert!((mass.max_rel - 0.1 / 1.5).abs() < 1e-12, "{}", mass.max_rel);
        assert_eq!(get("Injector model1: - parcels added").equal, 1);
        assert_eq!(get("Min cell volume fraction").equal, 1);
        let m = get("Linear momentum");
        assert_eq!((m.equal, m.first_diff), (0, Some(1)));
        assert_eq!(m.max_rel, 0.25);
        assert_eq!(
            get("Parcel fate: patch walls (number, mass) - escape").max_rel,
            f64::INFINITY
        );
        assert_eq!(d.worst(), f64::INFINITY);
        let same = compare_logs(LOG_A, LOG_A, "kinematicCloud");
        assert_eq!(same.worst(), 0.0);
        assert_eq!(
            compare_logs(LOG_A, "", "kinematicCloud").worst(),
            f64::INFINITY
        );
    }
}
