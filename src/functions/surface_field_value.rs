//! v1912's `surfaceFieldValue` on a patch or a face zone: one operation over the faces' values of
//! each field, a row per write in `postProcessing/<name>/<startTime>/surfaceFieldValue.dat`.
//!
//! | keyword | default | meaning |
//! |---|---|---|
//! | `regionType` | required | `patch` or `faceZone` (zones of `constant/polyMesh/faceZones`, as topoSet writes them) |
//! | `name` | required | the patch or zone |
//! | `operation` | required | see below |
//! | `fields` | required | cell fields (`U`, `p`, `alpha.air` ...) and the face flux `phi` |
//! | `writeFields` | required | `no` (surface files are not written) |
//! | `weightField` | required for `weighted*` | a scalar or vector field, or `none` |
//! | `scaleFactor` | 1 | multiplies the values (not the weights) |
//! | `writeArea` | no | an `Area` column |
//! | `postOperation` | `none` | `none` or `sqrt` (of each component's magnitude) |
//!
//! Operations, as v1912 computes them (sums in face order, `A` the face area magnitudes, `w` the
//! weight, `|w|` for the `absWeighted` forms): `none`, `min`, `max` (per component), `sum`,
//! `sumMag` (per component), `average` (`sum / n`), `areaAverage` (`sum(A v) / sum(A)`),
//! `areaIntegrate` (`sum(A v)`), `CoV`, `areaNormalAverage` and `areaNormalIntegrate` (of `v . Sf`,
//! written as a scalar), `weightedSum` (`sum(w v)`), `weightedAverage`
//! (`sum(w v) / sum(w)`), `weightedAreaAverage` (`sum(w A v) / sum(w A)`),
//! `weightedAreaIntegrate` (`sum(w A v)`), and the `absWeighted` forms of the four. The flow rate
//! through a patch is `operation sum; fields (phi);`. On a face zone a face flux is taken with the
//! zone's orientation (`flipMap`); a cell field on a zone's internal faces is refused, as v1912
//! refuses it. `sumDirection`, `sumDirectionBalance` and the uniformity indices are refused by name.

use std::path::PathBuf;

use nalgebra::Vector3;

use super::output::{OutFile, Style, log_vec, output_dir, sci, sci_vec};
use super::{Constructed, FieldSource, FunctionObject, Setup, Step};
use crate::field::{FvMesh, SurfaceField, VolField};
use crate::foam::{Dict, FoamError, FoamResult, Item, List};
use crate::linalg::fmt_log;

/// v1912's `ROOTVSMALL`.
pub(super) const ROOTVSMALL: f64 = 1e-150;

/// The operations run (v1912's names).
pub const OPERATIONS: [&str; 19] = [
    "none",
    "min",
    "max",
    "sum",
    "sumMag",
    "average",
    "areaAverage",
    "areaIntegrate",
    "CoV",
    "areaNormalAverage",
    "areaNormalIntegrate",
    "weightedSum",
    "weightedAverage",
    "weightedAreaAverage",
    "weightedAreaIntegrate",
    "absWeightedSum",
    "absWeightedAverage",
    "absWeightedAreaAverage",
    "absWeightedAreaIntegrate",
];

/// The base operation (the weighted forms share it).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    None,
    Min,
    Max,
    Sum,
    SumMag,
    Average,
    AreaAverage,
    AreaIntegrate,
    CoV,
    AreaNormalAverage,
    AreaNormalIntegrate,
}

/// One face of the region: a patch face (patch, index in it) or an internal face, and whether the
/// zone flips it.
#[derive(Clone, Copy, Debug)]
struct Face {
    patch: Option<usize>,
    /// Index in the patch, or the internal face.
    i: usize,
    flip: bool,
}

/// A value the operations run on (also volFieldValue's).
pub(super) trait Value: Copy + std::fmt::Debug {
    const ZERO: Self;
    fn scale(self, s: f64) -> Self;
    fn add(self, o: Self) -> Self;
    fn div(self, s: f64) -> Self;
    fn map(self, f: impl Fn(f64) -> f64) -> Self;
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self;
    fn cmpt(self, d: usize) -> f64;
    fn set_cmpt(&mut self, d: usize, x: f64);
    const N: usize;
    /// `v . Sf` (scalars: none, v1912 leaves the result zero).
    fn dot(self, sf: &Vector3<f64>) -> Option<f64>;
    fn dat(&self, p: usize) -> String;
    fn log(&self) -> String;
}

impl Value for f64 {
    const ZERO: f64 = 0.0;
    const N: usize = 1;
    fn scale(self, s: f64) -> f64 {
        s * self
    }
    fn add(self, o: f64) -> f64 {
        self + o
    }
    fn div(self, s: f64) -> f64 {
        self / s
    }
    fn map(self, f: impl Fn(f64) -> f64) -> f64 {
        f(self)
    }
    fn zip(self, o: f64, f: impl Fn(f64, f64) -> f64) -> f64 {
        f(self, o)
    }
    fn cmpt(self, _d: usize) -> f64 {
        self
    }
    fn set_cmpt(&mut self, _d: usize, x: f64) {
        *self = x;
    }
    fn dot(self, _sf: &Vector3<f64>) -> Option<f64> {
        None
    }
    fn dat(&self, p: usize) -> String {
        sci(*self, p)
    }
    fn log(&self) -> String {
        fmt_log(*self)
    }
}

impl Value for Vector3<f64> {
    const ZERO: Vector3<f64> = Vector3::new(0.0, 0.0, 0.0);
    const N: usize = 3;
    fn scale(self, s: f64) -> Self {
        self.map(|x| s * x)
    }
    fn add(self, o: Self) -> Self {
        Vector3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
    fn div(self, s: f64) -> Self {
        self.map(|x| x / s)
    }
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Vector3::new(f(self.x), f(self.y), f(self.z))
    }
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Vector3::new(f(self.x, o.x), f(self.y, o.y), f(self.z, o.z))
    }
    fn cmpt(self, d: usize) -> f64 {
        self[d]
    }
    fn set_cmpt(&mut self, d: usize, x: f64) {
        self[d] = x;
    }
    fn dot(self, sf: &Vector3<f64>) -> Option<f64> {
        Some(self.x * sf.x + self.y * sf.y + self.z * sf.z)
    }
    fn dat(&self, p: usize) -> String {
        sci_vec(self, p)
    }
    fn log(&self) -> String {
        log_vec(self)
    }
}

/// The per-component minimum (v1912's `gMin`).
pub(super) fn gmin<T: Value>(v: &[T]) -> T {
    v.iter()
        .fold(T::ZERO.map(|_| f64::MAX), |a, b| a.zip(*b, f64::min))
}

/// The per-component maximum (v1912's `gMax`).
pub(super) fn gmax<T: Value>(v: &[T]) -> T {
    v.iter()
        .fold(T::ZERO.map(|_| -f64::MAX), |a, b| a.zip(*b, f64::max))
}

/// The sum in order (v1912's `gSum`, serial).
pub(super) fn sum<T: Value>(v: impl Iterator<Item = T>) -> T {
    v.fold(T::ZERO, T::add)
}

/// A `surfaceFieldValue` function object.
#[derive(Debug)]
pub struct SurfaceFieldValue {
    name: String,
    region_type: &'static str,
    region: String,
    op_name: String,
    op: Op,
    weighted: bool,
    absolute: bool,
    post_sqrt: bool,
    fields: Vec<String>,
    /// `weightField` (`None` for `none` or an unweighted operation).
    weight: Option<String>,
    scale: f64,
    write_area: bool,
    faces: Vec<Face>,
    /// The region's face area vectors (flipped with the zone) and magnitudes.
    sf: Vec<Vector3<f64>>,
    mag_sf: Vec<f64>,
    total_area: f64,
    style: Style,
    dir: PathBuf,
    start_name: String,
    file: Option<OutFile>,
    updated: bool,
}

impl SurfaceFieldValue {
    /// The constructor [`super::construct`] calls: the dictionary and the region's faces (an
    /// unknown patch or zone, or a region without faces, stops the run here).
    pub fn construct(name: &str, dict: &Dict, setup: &Setup) -> FoamResult<Constructed> {
        let here = |key: &str| dict.get(key).map(|e| e.pos.clone()).unwrap_or_default();
        let region_type = match dict.word("regionType")? {
            "patch" => "patch",
            "faceZone" => "faceZone",
            other @ ("sampledSurface" | "functionObjectSurface") => {
                return Err(FoamError::at(
                    &here("regionType"),
                    format!(
                        "surfaceFieldValue {name}: regionType {other} is not supported by \
                         coarsefoam; accepted: patch faceZone"
                    ),
                ));
            }
            other => {
                return Err(FoamError::at(
                    &here("regionType"),
                    format!(
                        "surfaceFieldValue {name}: regionType '{other}': unknown; accepted: \
                         faceZone patch functionObjectSurface sampledSurface"
                    ),
                ));
            }
        };
        let op_name = dict.word("operation")?.to_string();
        let (op, weighted, absolute) = parse_op(&op_name).ok_or_else(|| {
            let known = matches!(
                op_name.as_str(),
                "sumDirection"
                    | "sumDirectionBalance"
                    | "uniformity"
                    | "weightedUniformity"
                    | "absWeightedUniformity"
            );
            FoamError::at(
                &here("operation"),
                if known {
                    format!(
                        "surfaceFieldValue {name}: operation {op_name} is not supported by \
                         coarsefoam; accepted: {}",
                        OPERATIONS.join(" ")
                    )
                } else {
                    format!(
                        "surfaceFieldValue {name}: operation '{op_name}': unknown; accepted: {}",
                        OPERATIONS.join(" ")
                    )
                },
            )
        })?;
        let post_sqrt = match dict.word_or("postOperation", "none")? {
            "none" => false,
            "sqrt" => true,
            other => {
                return Err(FoamError::at(
                    &here("postOperation"),
                    format!(
                        "surfaceFieldValue {name}: postOperation '{other}': accepted: none sqrt"
                    ),
                ));
            }
        };
        let fields = word_list(dict, "fields")?;
        if dict.switch("writeFields")? {
            return Err(FoamError::at(
                &here("writeFields"),
                format!(
                    "surfaceFieldValue {name}: writeFields yes (surface files) is not supported \
                     by coarsefoam; use writeFields no"
                ),
            ));
        }
        let scale = dict.scalar_or("scaleFactor", 1.0)?;
        let write_area = dict.switch_or("writeArea", false)?;
        let region = dict.word("name")?.to_string();
        let mut log = vec![format!("surfaceFieldValue {name}:")];
        log.push(format!(
            "    operation     = {}",
            if post_sqrt {
                format!("sqrt({op_name})")
            } else {
                op_name.clone()
            }
        ));
        let mut weight = None;
        if weighted {
            let (w, word) = read_weight(dict, &format!("surfaceFieldValue {name}"), &op_name)?;
            log.push(format!("    weight field  = {word}"));
            weight = w;
        }
        log.push(String::new());
        log.push(String::new());
        let mesh = setup.mesh;
        let faces = match region_type {
            "patch" => patch_faces(mesh, name, &region, &here("name"))?,
            _ => zone_faces(setup, name, &region, &here("name"))?,
        };
        if faces.is_empty() {
            return Err(FoamError::at(
                &here("name"),
                format!("surfaceFieldValue {name}: {region_type}({region}): region has no faces"),
            ));
        }
        let global = |f: &Face| match f.patch {
            Some(p) => mesh.patches[p].start + f.i,
            None => f.i,
        };
        let sf: Vec<Vector3<f64>> = faces
            .iter()
            .map(|f| {
                let s = mesh.sf[global(f)];
                if f.flip { -s } else { s }
            })
            .collect();
        let mag_sf: Vec<f64> = faces.iter().map(|f| mesh.mag_sf[global(f)]).collect();
        let total_area = mag_sf.iter().sum();
        let style = Style::read(dict, setup.style)?;
        let s = SurfaceFieldValue {
            name: name.to_string(),
            region_type,
            region,
            op_name,
            op,
            weighted,
            absolute,
            post_sqrt,
            fields,
            weight,
            scale,
            write_area,
            faces,
            sf,
            mag_sf,
            total_area,
            style,
            dir: output_dir(setup.case_dir, name, &setup.start_name()),
            start_name: setup.start_name(),
            file: None,
            updated: false,
        };
        Ok((Box::new(s), log))
    }

    fn header(&self) -> String {
        let s = &self.style;
        let p = s.precision;
        let mut h = format!(
            "{}{} {}\n",
            s.commented("Region type : "),
            self.region_type,
            self.region
        );
        h.push_str(&s.header_value("Faces", &self.faces.len().to_string()));
        h.push_str(&s.header_value("Area", &sci(self.total_area, p)));
        h.push_str(&s.header_value("Scale factor", &sci(self.scale, p)));
        if self.weighted {
            let w = self.weight.clone().unwrap_or_else(|| "none".into());
            if w != "none" {
                h.push_str(&s.header_value("Weight field", &w));
            }
        }
        h.push_str(&s.commented("Time"));
        if self.write_area {
            h.push_str("\tArea");
        }
        for f in &self.fields {
            h.push_str(&format!("\t{}({f})", self.op_name));
        }
        h.push('\n');
        h
    }

    /// The values of a cell field on the region's faces (`None` for an internal face).
    fn vol_values<T: Value + crate::field::FieldValue>(&self, f: &VolField<T>) -> Option<Vec<T>> {
        self.faces
            .iter()
            .map(|face| face.patch.map(|p| f.patches[p].value[face.i]))
            .collect()
    }

    /// The values of a face field, flipped with the zone if it is a flux.
    fn surface_values(&self, f: &SurfaceField) -> Vec<f64> {
        self.faces
            .iter()
            .map(|face| {
                let v = match face.patch {
                    Some(p) => f.patches[p][face.i],
                    None => f.internal[face.i],
                };
                if f.oriented && face.flip { -v } else { v }
            })
            .collect()
    }

    /// The scalar values of field `n` (a cell or a face field), if it has them.
    fn scalar_values(&self, fields: &dyn FieldSource, n: &str) -> FoamResult<Option<Vec<f64>>> {
        if let Some(f) = fields.surface(n) {
            return Ok(Some(self.surface_values(f)));
        }
        match fields.scalar(n) {
            Some(f) => self.vol_values(f).map(Some).ok_or_else(|| self.internal(n)),
            None => Ok(None),
        }
    }

    fn internal(&self, n: &str) -> FoamError {
        FoamError::msg(format!(
            "surfaceFieldValue {}: {}({}): unable to process internal faces for volume field {n} \
             (v1912 neither; use a face field such as phi)",
            self.name, self.region_type, self.region
        ))
    }

    /// The weights of the weighted forms: per face, without (`area` false) or with the areas.
    fn weights(&self, w: &Weight, area: bool) -> Vec<f64> {
        let abs = self.absolute;
        match w {
            Weight::Scalar(w) => w
                .iter()
                .zip(&self.mag_sf)
                .map(|(w, a)| {
                    let x = if area { w * a } else { *w };
                    if abs { x.abs() } else { x }
                })
                .collect(),
            Weight::Vector(w) => w
                .iter()
                .zip(&self.sf)
                .map(|(w, s)| {
                    if area {
                        let x = w.x * s.x + w.y * s.y + w.z * s.z;
                        if abs { x.abs() } else { x }
                    } else {
                        (w.x * w.x + w.y * w.y + w.z * w.z).sqrt()
                    }
                })
                .collect(),
        }
    }

    /// v1912's `processValues` of `values` (already scaled) with weight `w`.
    fn process<T: Value>(&self, values: &[T], w: Option<&Weight>) -> T {
        let w = w.filter(|_| self.weighted);
        let n = values.len();
        match self.op {
            Op::None => T::ZERO,
            Op::Min => gmin(values),
            Op::Max => gmax(values),
            Op::SumMag => sum(values.iter().map(|v| v.map(f64::abs))),
            Op::Sum => match w {
                Some(w) => {
                    let f = self.weights(w, false);
                    sum(values.iter().zip(&f).map(|(v, f)| v.scale(*f)))
                }
                None => sum(values.iter().copied()),
            },
            Op::Average => match w {
                Some(w) => {
                    let f = self.weights(w, false);
                    let s = sum(values.iter().zip(&f).map(|(v, f)| v.scale(*f)));
                    s.div(f.iter().sum::<f64>() + ROOTVSMALL)
                }
                None => sum(values.iter().copied()).div(n as f64 + ROOTVSMALL),
            },
            Op::AreaAverage => match w {
                Some(w) => {
                    let f = self.weights(w, true);
                    let s = sum(values.iter().zip(&f).map(|(v, f)| v.scale(*f)));
                    s.div(f.iter().map(|f| f + ROOTVSMALL).sum::<f64>())
                }
                None => {
                    let s = sum(values.iter().zip(&self.mag_sf).map(|(v, f)| v.scale(*f)));
                    s.div(self.mag_sf.iter().sum::<f64>())
                }
            },
            Op::AreaIntegrate => {
                let f = match w {
                    Some(w) => self.weights(w, true),
                    None => self.mag_sf.clone(),
                };
                sum(values.iter().zip(&f).map(|(v, f)| v.scale(*f)))
            }
            Op::CoV => {
                let total: f64 = self.mag_sf.iter().sum();
                let mean =
                    sum(values.iter().zip(&self.mag_sf).map(|(v, a)| v.scale(*a))).div(total);
                let mut out = T::ZERO;
                for d in 0..T::N {
                    let m = mean.cmpt(d);
                    let s: f64 = values
                        .iter()
                        .zip(&self.mag_sf)
                        .map(|(v, a)| a * ((v.cmpt(d) - m) * (v.cmpt(d) - m)))
                        .sum();
                    out.set_cmpt(d, (s / total).sqrt() / (m + ROOTVSMALL));
                }
                out
            }
            Op::AreaNormalAverage | Op::AreaNormalIntegrate => {
                let dots: Option<Vec<f64>> =
                    values.iter().zip(&self.sf).map(|(v, s)| v.dot(s)).collect();
                let Some(dots) = dots else {
                    return T::ZERO;
                };
                let mut x: f64 = dots.iter().sum();
                if self.op == Op::AreaNormalAverage {
                    x /= self.mag_sf.iter().sum::<f64>();
                }
                let mut out = T::ZERO;
                out.set_cmpt(0, x);
                out
            }
        }
    }

    /// One field's result: the column and the log line.
    fn result<T: Value>(&self, n: &str, values: Vec<T>, w: Option<&Weight>) -> (String, String) {
        let values: Vec<T> = values.into_iter().map(|v| v.scale(self.scale)).collect();
        let mut r = self.process(&values, w);
        if self.post_sqrt {
            for d in 0..T::N {
                r.set_cmpt(d, r.cmpt(d).abs().sqrt());
            }
        }
        let (prefix, suffix) = if self.post_sqrt {
            (format!("sqrt({}(", self.op_name), "))")
        } else {
            (format!("{}(", self.op_name), ")")
        };
        let always_scalar = matches!(self.op, Op::AreaNormalAverage | Op::AreaNormalIntegrate);
        let p = self.style.precision;
        let (dat, log) = if always_scalar {
            (sci(r.cmpt(0), p), fmt_log(r.cmpt(0)))
        } else {
            (r.dat(p), r.log())
        };
        (
            format!("\t{dat}"),
            format!("    {prefix}{}{suffix} of {n} = {log}", self.region),
        )
    }
}

/// A weight field's values on the region.
enum Weight {
    Scalar(Vec<f64>),
    Vector(Vec<Vector3<f64>>),
}

/// `(operation, weighted, absolute)` of an operation name.
fn parse_op(name: &str) -> Option<(Op, bool, bool)> {
    let (base, weighted, absolute) = if let Some(b) = name.strip_prefix("absWeighted") {
        (b, true, true)
    } else if let Some(b) = name.strip_prefix("weighted") {
        (b, true, false)
    } else {
        (name, false, false)
    };
    let op = match (base, weighted) {
        ("none", false) => Op::None,
        ("min", false) => Op::Min,
        ("max", false) => Op::Max,
        ("sum", false) | ("Sum", true) => Op::Sum,
        ("sumMag", false) => Op::SumMag,
        ("average", false) | ("Average", true) => Op::Average,
        ("areaAverage", false) | ("AreaAverage", true) => Op::AreaAverage,
        ("areaIntegrate", false) | ("AreaIntegrate", true) => Op::AreaIntegrate,
        ("CoV", false) => Op::CoV,
        ("areaNormalAverage", false) => Op::AreaNormalAverage,
        ("areaNormalIntegrate", false) => Op::AreaNormalIntegrate,
        _ => return None,
    };
    Some((op, weighted, absolute))
}

/// `weightField` of weighted operation `op` of function object `what` (`surfaceFieldValue x`):
/// the field (`None` for `none`) and the word as read; missing, v1912's error.
pub(super) fn read_weight(
    dict: &Dict,
    what: &str,
    op: &str,
) -> FoamResult<(Option<String>, String)> {
    if dict.get("weightField").is_none() {
        return Err(FoamError::at(
            &dict.pos,
            format!(
                "{what}: the '{op}' operation is missing a weightField; either provide the \
                 weightField, use weightField 'none' to suppress weighting, or use a different \
                 operation"
            ),
        ));
    }
    let w = dict.word("weightField")?.to_string();
    Ok(((w != "none").then(|| w.clone()), w))
}

/// A list of words (`fields (p U);`).
pub(super) fn word_list(dict: &Dict, key: &str) -> FoamResult<Vec<String>> {
    let e = dict.require(key)?;
    let bad = || {
        FoamError::at(
            &e.pos,
            format!("{key}: expected a list of field names, such as `{key} (p U);`"),
        )
    };
    let [Item::List(l)] = dict.stream(key)? else {
        return Err(bad());
    };
    l.items()
        .iter()
        .map(|i| i.as_word().map(str::to_string).ok_or_else(bad))
        .collect()
}

/// The faces of patch `region` (none for an `empty` patch).
fn patch_faces(
    mesh: &FvMesh,
    name: &str,
    region: &str,
    pos: &crate::foam::Pos,
) -> FoamResult<Vec<Face>> {
    let Some(pi) = mesh.patches.iter().position(|p| p.name == region) else {
        let names: Vec<&str> = mesh.patches.iter().map(|p| p.name.as_str()).collect();
        return Err(FoamError::at(
            pos,
            format!(
                "surfaceFieldValue {name}: patch({region}): unknown patch name {region}; valid \
                 patch names are: {}",
                names.join(" ")
            ),
        ));
    };
    let p = &mesh.patches[pi];
    let n = if p.kind == "empty" { 0 } else { p.size };
    Ok((0..n)
        .map(|i| Face {
            patch: Some(pi),
            i,
            flip: false,
        })
        .collect())
}

/// The faces of face zone `region` of `constant/polyMesh/faceZones`: internal faces, faces of
/// ordinary patches, the owner side of a cyclic pair; not the faces of `empty` patches.
fn zone_faces(
    setup: &Setup,
    name: &str,
    region: &str,
    pos: &crate::foam::Pos,
) -> FoamResult<Vec<Face>> {
    let path = setup.case_dir.join("constant/polyMesh/faceZones");
    let zones = if path.exists() || path.with_extension("gz").exists() {
        read_face_zones(&path)?
    } else {
        Vec::new()
    };
    let Some((_, labels, flips)) = zones.iter().find(|z| z.0 == region) else {
        let names: Vec<&str> = zones.iter().map(|z| z.0.as_str()).collect();
        return Err(FoamError::at(
            pos,
            format!(
                "surfaceFieldValue {name}: faceZone({region}): unknown face zone name {region}; \
                 valid face zones are: ({}) (read from {})",
                names.join(" "),
                path.display()
            ),
        ));
    };
    let mesh = setup.mesh;
    let n_faces = mesh.sf.len();
    let mut out = Vec::with_capacity(labels.len());
    for (k, &f) in labels.iter().enumerate() {
        if f >= n_faces {
            return Err(FoamError::file(
                &path,
                format!("faceZone {region}: face {f} is not a face of the mesh ({n_faces} faces)"),
            ));
        }
        let flip = flips.get(k).copied().unwrap_or(false);
        if f < mesh.n_internal {
            out.push(Face {
                patch: None,
                i: f,
                flip,
            });
            continue;
        }
        let Some(pi) = mesh
            .patches
            .iter()
            .position(|p| f >= p.start && f < p.start + p.size.max(1))
        else {
            continue;
        };
        let p = &mesh.patches[pi];
        let keep = match (&p.kind[..], &p.coupling) {
            ("empty", _) => false,
            (_, Some(c)) => pi < c.nbr_patch,
            _ => true,
        };
        if keep && f - p.start < p.size {
            out.push(Face {
                patch: Some(pi),
                i: f - p.start,
                flip,
            });
        }
    }
    Ok(out)
}

/// The zones of a `faceZones` file: `(name, faceLabels, flipMap)`.
#[allow(clippy::type_complexity)]
fn read_face_zones(path: &std::path::Path) -> FoamResult<Vec<(String, Vec<usize>, Vec<bool>)>> {
    let f = crate::foam::read_file(path)?;
    let bad = |why: &str| FoamError::file(path, format!("faceZones: {why}"));
    let Some(list) = f.items.iter().find_map(Item::as_list) else {
        return Err(bad(
            "expected a list of zones `N ( name { faceLabels ...; flipMap ...; } )`",
        ));
    };
    let items = match list {
        List::Items(v) => v.clone(),
        l if l.is_empty() => Vec::new(),
        _ => return Err(bad("expected zones `name { ... }`")),
    };
    let mut out = Vec::new();
    for pair in items.chunks(2) {
        let (Some(n), Some(d)) = (pair[0].as_word(), pair.get(1).and_then(Item::as_dict)) else {
            return Err(bad("each zone is `name { ... }`"));
        };
        let labels_of = |key: &str| -> FoamResult<Vec<i64>> {
            match d.stream(key)?.last() {
                Some(Item::List(l)) => l
                    .to_labels()
                    .ok_or_else(|| bad(&format!("zone {n}: {key} is not a list of integers"))),
                _ => Err(bad(&format!("zone {n}: {key} is not a list"))),
            }
        };
        let labels = labels_of("faceLabels")?;
        if labels.iter().any(|&l| l < 0) {
            return Err(bad(&format!("zone {n}: a negative face label")));
        }
        let flips = if d.contains("flipMap") {
            labels_of("flipMap")?.iter().map(|&x| x != 0).collect()
        } else {
            vec![false; labels.len()]
        };
        out.push((
            n.to_string(),
            labels.iter().map(|&l| l as usize).collect(),
            flips,
        ));
    }
    Ok(out)
}

impl FunctionObject for SurfaceFieldValue {
    fn start(&mut self, fields: &dyn FieldSource, log: &mut Vec<String>) -> FoamResult<()> {
        self.file = Some(OutFile::create_dat(
            &self.dir,
            "surfaceFieldValue",
            &self.start_name,
        )?);
        let has_internal = self.faces.iter().any(|f| f.patch.is_none());
        for n in self.fields.iter().chain(self.weight.iter()) {
            let surface = fields.surface(n).is_some();
            let vol = fields.scalar(n).is_some() || fields.vector(n).is_some();
            if !surface && vol && has_internal {
                return Err(self.internal(n));
            }
            if !surface && !vol {
                if Some(n) == self.weight.as_ref() {
                    return Err(FoamError::msg(format!(
                        "surfaceFieldValue {}: weightField {n} not found or an unsupported type",
                        self.name
                    )));
                }
                log.push(format!(
                    "--> warning: surfaceFieldValue {}: requested field {n} not found and not \
                     processed (coarsefoam has the carrier's velocity, pressure, flux, volume \
                     fraction and turbulence fields)",
                    self.name
                ));
            }
        }
        Ok(())
    }

    fn write(&mut self, step: &Step, log: &mut Vec<String>) -> FoamResult<()> {
        let (fields, now) = (step.fields, step.now);
        let mut text = String::new();
        let active = self.op != Op::None;
        if !self.updated || active {
            log.push(format!("surfaceFieldValue {} write:", self.name));
        }
        if !self.updated {
            log.push(format!("    total faces   = {}", self.faces.len()));
            log.push(format!("    total area    = {}", fmt_log(self.total_area)));
            log.push(String::new());
            if active {
                text.push_str(&self.header());
            }
            self.updated = true;
        }
        if active {
            text.push_str(&self.style.current_time(now.t));
        }
        if self.write_area {
            log.push(format!("    total area = {}", fmt_log(self.total_area)));
            if active {
                text.push_str(&format!("\t{}", sci(self.total_area, self.style.precision)));
            }
        }
        let weight = match &self.weight {
            Some(w) => match self.scalar_values(fields, w)? {
                Some(v) => Some(Weight::Scalar(v)),
                None => fields
                    .vector(w)
                    .and_then(|f| self.vol_values(f))
                    .map(Weight::Vector),
            },
            None => None,
        };
        for n in &self.fields {
            let out = if let Some(v) = self.scalar_values(fields, n)? {
                Some(self.result(n, v, weight.as_ref()))
            } else if let Some(f) = fields.vector(n) {
                let v = self.vol_values(f).ok_or_else(|| self.internal(n))?;
                Some(self.result(n, v, weight.as_ref()))
            } else {
                None
            };
            if let Some((dat, line)) = out
                && active
            {
                text.push_str(&dat);
                log.push(line);
            }
        }
        if active {
            text.push('\n');
            log.push(String::new());
        }
        if let Some(f) = self.file.as_mut() {
            f.write(&text)?;
        }
        Ok(())
    }
}
