//! v1912's `fieldMinMax`: the smallest and largest value of fields over the cells and the patch
//! faces, in `postProcessing/<name>/<startTime>/fieldMinMax.dat`.
//!
//! | keyword | default | meaning |
//! |---|---|---|
//! | `fields` | required | names, or quoted regular expressions |
//! | `mode` | `magnitude` | `magnitude` (of a vector field: `mag(U)`) or `component` |
//! | `location` | `yes` | a row per field with the cells' (or faces') positions; `no`: one row per write |
//! | `writePrecision` | controlDict's | digits of the numbers (`scientific`) |
//!
//! As v1912: a scalar field is always taken as it is; `component` compares vectors as v1912's
//! `VectorSpace` does (`a < b` when every component is smaller), so its min and max are whole
//! vectors of the field, not per-component extremes; the cells are searched first (the first of
//! equal values), then each patch's faces, a face replacing the cells' value only when strictly
//! beyond it. The fields are written in v1912's `wordHashSet` order ([`super::output::hash_set_order`]).

use std::path::PathBuf;

use nalgebra::Vector3;

use super::output::{OutFile, Style, hash_set_order, log_vec, output_dir, sci, sci_vec};
use super::{Constructed, FieldSource, FunctionObject, Selector, Setup, Step};
use crate::field::{FvMesh, VolField};
use crate::foam::{Dict, FoamError, FoamResult};
use crate::linalg::fmt_log;

/// A value fieldMinMax compares: a scalar, or a vector compared component-wise as v1912 does.
trait Compared: Copy {
    /// v1912's `operator<` (every component smaller).
    fn lt(&self, o: &Self) -> bool;
    /// v1912's `operator>` (every component larger).
    fn gt(&self, o: &Self) -> bool;
    /// The `.dat` column.
    fn dat(&self, p: usize) -> String;
    /// The log's text.
    fn log(&self) -> String;
}

impl Compared for f64 {
    fn lt(&self, o: &f64) -> bool {
        self < o
    }
    fn gt(&self, o: &f64) -> bool {
        self > o
    }
    fn dat(&self, p: usize) -> String {
        sci(*self, p)
    }
    fn log(&self) -> String {
        fmt_log(*self)
    }
}

impl Compared for Vector3<f64> {
    fn lt(&self, o: &Self) -> bool {
        (0..3).all(|i| self[i] < o[i])
    }
    fn gt(&self, o: &Self) -> bool {
        (0..3).all(|i| self[i] > o[i])
    }
    fn dat(&self, p: usize) -> String {
        sci_vec(self, p)
    }
    fn log(&self) -> String {
        log_vec(self)
    }
}

/// The extreme of a field: value, cell, position.
struct Extreme<T> {
    value: T,
    cell: usize,
    at: Vector3<f64>,
}

/// v1912's `findMinMax`: the first smallest and the first largest (by `lt`).
fn find_min_max<T: Compared>(v: &[T]) -> Option<(usize, usize)> {
    let first = v.first()?;
    let (mut lo, mut hi) = (0, 0);
    let (mut vlo, mut vhi) = (*first, *first);
    for (i, x) in v.iter().enumerate().skip(1) {
        if x.lt(&vlo) {
            lo = i;
            vlo = *x;
        }
        if vhi.lt(x) {
            hi = i;
            vhi = *x;
        }
    }
    Some((lo, hi))
}

/// The min and max of a cell field and its patch values (v1912's `calcMinMaxFieldType`, serial).
fn min_max<T: Compared>(
    mesh: &FvMesh,
    internal: &[T],
    patches: &[&[T]],
) -> Option<(Extreme<T>, Extreme<T>)> {
    let (lo, hi) = find_min_max(internal)?;
    let mut min = Extreme {
        value: internal[lo],
        cell: lo,
        at: mesh.c[lo],
    };
    let mut max = Extreme {
        value: internal[hi],
        cell: hi,
        at: mesh.c[hi],
    };
    for (p, fp) in mesh.patches.iter().zip(patches) {
        let Some((lo, hi)) = find_min_max(fp) else {
            continue;
        };
        if min.value.gt(&fp[lo]) {
            min = Extreme {
                value: fp[lo],
                cell: p.face_cells[lo] as usize,
                at: mesh.cf[p.start + lo],
            };
        }
        if max.value.lt(&fp[hi]) {
            max = Extreme {
                value: fp[hi],
                cell: p.face_cells[hi] as usize,
                at: mesh.cf[p.start + hi],
            };
        }
    }
    Some((min, max))
}

/// A `fieldMinMax` function object.
#[derive(Debug)]
pub struct FieldMinMax {
    name: String,
    location: bool,
    magnitude: bool,
    selectors: Vec<Selector>,
    style: Style,
    dir: PathBuf,
    start_name: String,
    file: Option<OutFile>,
    /// The fields found, in v1912's order (set at the first write, when the header is written).
    selection: Option<Vec<String>>,
}

impl FieldMinMax {
    /// The constructor [`super::construct`] calls.
    pub fn construct(name: &str, dict: &Dict, setup: &Setup) -> FoamResult<Constructed> {
        let location = dict.switch_or("location", true)?;
        let magnitude = match dict.word_or("mode", "magnitude")? {
            "magnitude" => true,
            "component" => false,
            other => {
                return Err(FoamError::at(
                    &dict.require("mode")?.pos,
                    format!("fieldMinMax {name}: mode '{other}': accepted: magnitude component"),
                ));
            }
        };
        let selectors = super::read_selectors(dict, "fields")?;
        let style = Style::read(dict, setup.style)?;
        let f = FieldMinMax {
            name: name.to_string(),
            location,
            magnitude,
            selectors,
            style,
            dir: output_dir(setup.case_dir, name, &setup.start_name()),
            start_name: setup.start_name(),
            file: None,
            selection: None,
        };
        Ok((Box::new(f), Vec::new()))
    }

    fn header(&self, names: &[String]) -> String {
        let s = &self.style;
        let mut h = String::from("# Field minima and maxima\n");
        h.push_str(&s.commented("Time"));
        if self.location {
            for c in ["field", "min", "location(min)", "max", "location(max)"] {
                h.push_str(&s.tabbed(c));
            }
        } else {
            for n in names {
                h.push_str(&s.tabbed(&format!("min({n})")));
                h.push_str(&s.tabbed(&format!("max({n})")));
            }
        }
        h.push('\n');
        h
    }

    /// One field's extremes: the row (or columns) and the log lines.
    fn output<T: Compared>(
        &self,
        field_name: &str,
        ext: (Extreme<T>, Extreme<T>),
        t: f64,
        row: &mut String,
        log: &mut Vec<String>,
    ) {
        let (min, max) = ext;
        let (s, p) = (&self.style, self.style.precision);
        if self.location {
            row.push_str(&s.current_time(t));
            row.push_str(&s.tabbed(field_name));
            row.push_str(&format!(
                "\t{}\t{}\t{}\t{}\n",
                min.value.dat(p),
                sci_vec(&min.at, p),
                max.value.dat(p),
                sci_vec(&max.at, p)
            ));
            log.push(format!(
                "    min({field_name}) = {} in cell {} at location {}",
                min.value.log(),
                min.cell,
                log_vec(&min.at)
            ));
            log.push(format!(
                "    max({field_name}) = {} in cell {} at location {}",
                max.value.log(),
                max.cell,
                log_vec(&max.at)
            ));
        } else {
            row.push_str(&format!("\t{}\t{}", min.value.dat(p), max.value.dat(p)));
            log.push(format!(
                "    min/max({field_name}) = {} {}",
                min.value.log(),
                max.value.log()
            ));
        }
    }
}

/// OpenFOAM's `mag` of a vector.
fn mag(v: &Vector3<f64>) -> f64 {
    (v.x * v.x + v.y * v.y + v.z * v.z).sqrt()
}

fn patch_values<T>(f: &VolField<T>) -> Vec<&[T]> {
    f.patches.iter().map(|p| p.value.as_slice()).collect()
}

impl FunctionObject for FieldMinMax {
    fn start(&mut self, fields: &dyn FieldSource, log: &mut Vec<String>) -> FoamResult<()> {
        self.file = Some(OutFile::create_dat(
            &self.dir,
            "fieldMinMax",
            &self.start_name,
        )?);
        for n in super::select(&self.selectors, &fields.names()) {
            if fields.scalar(&n).is_none() && fields.vector(&n).is_none() {
                log.push(format!(
                    "--> warning: fieldMinMax {}: field {n} not found (coarsefoam has the \
                     carrier's velocity, pressure, volume fraction and turbulence fields)",
                    self.name
                ));
            }
        }
        Ok(())
    }

    fn write(&mut self, step: &Step, log: &mut Vec<String>) -> FoamResult<()> {
        let (mesh, fields, now) = (step.mesh, step.fields, step.now);
        let mut text = String::new();
        if self.selection.is_none() {
            let found: Vec<String> = super::select(&self.selectors, &fields.names())
                .into_iter()
                .filter(|n| fields.scalar(n).is_some() || fields.vector(n).is_some())
                .collect();
            // v1912 collects the scalar fields, then the vector fields, into a hash set.
            let mut inserted: Vec<String> = found
                .iter()
                .filter(|n| fields.scalar(n).is_some())
                .cloned()
                .collect();
            inserted.extend(found.iter().filter(|n| fields.scalar(n).is_none()).cloned());
            let names = hash_set_order(&inserted);
            if !names.is_empty() {
                text.push_str(&self.header(&names));
            }
            self.selection = Some(names);
        }
        let names = self.selection.clone().unwrap_or_default();
        if !self.location {
            text.push_str(&self.style.current_time(now.t));
        }
        log.push(format!("fieldMinMax {} write:", self.name));
        for n in &names {
            if let Some(f) = fields.scalar(n) {
                if let Some(e) = min_max(mesh, &f.internal, &patch_values(f)) {
                    self.output(n, e, now.t, &mut text, log);
                }
            } else if let Some(f) = fields.vector(n) {
                if self.magnitude {
                    let internal: Vec<f64> = f.internal.iter().map(mag).collect();
                    let patches: Vec<Vec<f64>> = f
                        .patches
                        .iter()
                        .map(|p| p.value.iter().map(mag).collect())
                        .collect();
                    let refs: Vec<&[f64]> = patches.iter().map(Vec::as_slice).collect();
                    if let Some(e) = min_max(mesh, &internal, &refs) {
                        self.output(&format!("mag({n})"), e, now.t, &mut text, log);
                    }
                } else if let Some(e) = min_max(mesh, &f.internal, &patch_values(f)) {
                    self.output(n, e, now.t, &mut text, log);
                }
            }
        }
        if !self.location {
            text.push('\n');
        }
        log.push(String::new());
        if let Some(f) = self.file.as_mut() {
            f.write(&text)?;
        }
        Ok(())
    }
}
