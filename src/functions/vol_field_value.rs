//! v1912's `volFieldValue`: one operation over the cells of the mesh or of a cell zone for each
//! field (the in-situ volume fraction of a pipe: `operation volAverage; fields (alpha.air);`), a
//! row per write in `postProcessing/<name>/<startTime>/volFieldValue.dat`.
//!
//! | keyword | default | meaning |
//! |---|---|---|
//! | `regionType` | `all` | `all` or `cellZone` (zones of `constant/polyMesh/cellZones`, as topoSet writes them) |
//! | `name` | for `cellZone` | the zone |
//! | `operation` | required | `none min max sum sumMag average volAverage volIntegrate CoV weightedSum weightedAverage weightedVolAverage weightedVolIntegrate` |
//! | `fields` | required | cell fields |
//! | `writeFields` | required | `no` |
//! | `weightField` | required for `weighted*` | a scalar cell field, or `none` |
//! | `scaleFactor` | 1 | multiplies the values |
//!
//! As v1912 computes them, sums in cell order, `V` the cell volumes, `w` the weight:
//! `volAverage = sum(V v) / (sum(V) + ROOTVSMALL)`, `volIntegrate = sum(V v)`,
//! `weightedVolAverage = sum(w V v) / (sum(w V) + ROOTVSMALL)`, `average = sum(v) / n`, `CoV` per
//! component. The header is v1912's (`# Region      : all region0`, `Cells`, `Volume`).

use std::path::PathBuf;

use super::output::{OutFile, Style, output_dir, sci};
use super::surface_field_value::{ROOTVSMALL, Value, gmax, gmin, read_weight, sum, word_list};
use super::{Constructed, FieldSource, FunctionObject, Setup, Step};
use crate::field::VolField;
use crate::foam::{Dict, FoamError, FoamResult, Item, List};

/// The operations run (v1912's names).
pub const OPERATIONS: [&str; 13] = [
    "none",
    "min",
    "max",
    "sum",
    "sumMag",
    "average",
    "volAverage",
    "volIntegrate",
    "CoV",
    "weightedSum",
    "weightedAverage",
    "weightedVolAverage",
    "weightedVolIntegrate",
];

/// A `volFieldValue` function object.
#[derive(Debug)]
pub struct VolFieldValue {
    name: String,
    region_type: &'static str,
    /// `region0` for `all`.
    region: String,
    op: &'static str,
    fields: Vec<String>,
    weight: Option<String>,
    scale: f64,
    /// The cells (`None`: all).
    cells: Option<Vec<usize>>,
    /// Their volumes, in order.
    v: Vec<f64>,
    style: Style,
    dir: PathBuf,
    start_name: String,
    file: Option<OutFile>,
}

impl VolFieldValue {
    /// The constructor [`super::construct`] calls: the dictionary and the region's cells (an
    /// unknown zone or an empty one stops the run here).
    pub fn construct(name: &str, dict: &Dict, setup: &Setup) -> FoamResult<Constructed> {
        let here = |key: &str| dict.get(key).map(|e| e.pos.clone()).unwrap_or_default();
        let op_word = dict.word("operation")?;
        let Some(op) = OPERATIONS.iter().copied().find(|o| *o == op_word) else {
            return Err(FoamError::at(
                &here("operation"),
                format!(
                    "volFieldValue {name}: operation '{op_word}': unknown; accepted: {}",
                    OPERATIONS.join(" ")
                ),
            ));
        };
        let fields = word_list(dict, "fields")?;
        if dict.switch("writeFields")? {
            return Err(FoamError::at(
                &here("writeFields"),
                format!(
                    "volFieldValue {name}: writeFields yes is not supported by coarsefoam; use \
                     writeFields no"
                ),
            ));
        }
        let scale = dict.scalar_or("scaleFactor", 1.0)?;
        let mesh = setup.mesh;
        let (region_type, region, cells) = match dict.word_or("regionType", "all")? {
            "all" => ("all", "region0".to_string(), None),
            "cellZone" => {
                let zone = dict.word("name")?.to_string();
                let cells = zone_cells(setup, name, &zone, &here("name"))?;
                if let Some(&c) = cells.iter().find(|&&c| c >= mesh.n_cells) {
                    return Err(FoamError::at(
                        &here("name"),
                        format!(
                            "volFieldValue {name}: cellZone {zone}: cell {c} is not a cell of \
                             the mesh ({} cells)",
                            mesh.n_cells
                        ),
                    ));
                }
                ("cellZone", zone, Some(cells))
            }
            other => {
                return Err(FoamError::at(
                    &here("regionType"),
                    format!(
                        "volFieldValue {name}: regionType '{other}': accepted: all cellZone \
                         (cellSet is not supported by coarsefoam)"
                    ),
                ));
            }
        };
        if cells.as_ref().is_some_and(Vec::is_empty) {
            return Err(FoamError::at(
                &here("name"),
                format!("volFieldValue {name}: {region_type}({region}): region has no cells"),
            ));
        }
        let mut log = Vec::new();
        let mut weight = None;
        if op.starts_with("weighted") {
            let (w, word) = read_weight(dict, &format!("volFieldValue {name}"), op)?;
            log.push(format!("    weight field = {word}"));
            weight = w;
        }
        log.push(String::new());
        let v = match &cells {
            Some(c) => c.iter().map(|&i| mesh.v[i]).collect(),
            None => mesh.v.clone(),
        };
        let f = VolFieldValue {
            name: name.to_string(),
            region_type,
            region,
            op,
            fields,
            weight,
            scale,
            cells,
            v,
            style: Style::read(dict, setup.style)?,
            dir: output_dir(setup.case_dir, name, &setup.start_name()),
            start_name: setup.start_name(),
            file: None,
        };
        Ok((Box::new(f), log))
    }

    fn header(&self) -> String {
        let s = &self.style;
        let total: f64 = self.v.iter().sum();
        let mut h = format!(
            "{}: {} {}\n",
            s.commented("Region"),
            self.region_type,
            self.region
        );
        h.push_str(&s.header_value("Cells", &self.v.len().to_string()));
        h.push_str(&s.header_value("Volume", &sci(total, s.precision)));
        if let Some(w) = &self.weight {
            h.push_str(&s.header_value("Weight field", w));
        }
        h.push_str(&s.commented("Time"));
        for f in &self.fields {
            h.push_str(&format!("\t{}({f})", self.op));
        }
        h.push('\n');
        h
    }

    /// The region's values of a cell field.
    fn values<T: crate::field::FieldValue>(&self, f: &VolField<T>) -> Vec<T> {
        match &self.cells {
            Some(c) => c.iter().map(|&i| f.internal[i]).collect(),
            None => f.internal.clone(),
        }
    }

    /// v1912's `processValues` of `values` (scaled) with weight `w` (per cell).
    fn process<T: Value>(&self, values: &[T], w: Option<&[f64]>) -> T {
        let v = &self.v;
        let weighted =
            |f: &dyn Fn(usize) -> f64| sum(values.iter().enumerate().map(|(i, x)| x.scale(f(i))));
        match (self.op, w) {
            ("min", _) => gmin(values),
            ("max", _) => gmax(values),
            ("sumMag", _) => sum(values.iter().map(|x| x.map(f64::abs))),
            ("weightedSum", Some(w)) => weighted(&|i| w[i]),
            ("sum" | "weightedSum", _) => sum(values.iter().copied()),
            ("weightedAverage", Some(w)) => {
                weighted(&|i| w[i]).div(w.iter().sum::<f64>() + ROOTVSMALL)
            }
            ("average" | "weightedAverage", _) => {
                sum(values.iter().copied()).div(values.len() as f64 + ROOTVSMALL)
            }
            ("weightedVolAverage", Some(w)) => weighted(&|i| w[i] * v[i])
                .div(w.iter().zip(v).map(|(w, v)| w * v).sum::<f64>() + ROOTVSMALL),
            ("volAverage" | "weightedVolAverage", _) => {
                weighted(&|i| v[i]).div(v.iter().sum::<f64>() + ROOTVSMALL)
            }
            ("weightedVolIntegrate", Some(w)) => weighted(&|i| w[i] * v[i]),
            ("volIntegrate" | "weightedVolIntegrate", _) => weighted(&|i| v[i]),
            ("CoV", _) => {
                let total: f64 = v.iter().sum();
                let mean = weighted(&|i| v[i]).div(total);
                let mut out = T::ZERO;
                for d in 0..T::N {
                    let m = mean.cmpt(d);
                    let s: f64 = values
                        .iter()
                        .zip(v)
                        .map(|(x, a)| a * ((x.cmpt(d) - m) * (x.cmpt(d) - m)))
                        .sum();
                    out.set_cmpt(d, (s / total).sqrt() / (m + ROOTVSMALL));
                }
                out
            }
            _ => T::ZERO,
        }
    }

    fn result<T: Value>(&self, n: &str, values: Vec<T>, w: Option<&[f64]>) -> (String, String) {
        let values: Vec<T> = values.into_iter().map(|x| x.scale(self.scale)).collect();
        let r = self.process(&values, w);
        (
            format!("\t{}", r.dat(self.style.precision)),
            format!("    {}({}) of {n} = {}", self.op, self.region, r.log()),
        )
    }
}

/// The cells of cell zone `zone` of `constant/polyMesh/cellZones`.
fn zone_cells(
    setup: &Setup,
    name: &str,
    zone: &str,
    pos: &crate::foam::Pos,
) -> FoamResult<Vec<usize>> {
    let path = setup.case_dir.join("constant/polyMesh/cellZones");
    let mut names = Vec::new();
    if path.exists() || path.with_extension("gz").exists() {
        let f = crate::foam::read_file(&path)?;
        let bad = |why: &str| FoamError::file(&path, format!("cellZones: {why}"));
        let items = match f.items.iter().find_map(Item::as_list) {
            Some(List::Items(v)) => v.clone(),
            Some(l) if l.is_empty() => Vec::new(),
            _ => {
                return Err(bad(
                    "expected a list of zones `N ( name { cellLabels ...; } )`",
                ));
            }
        };
        for pair in items.chunks(2) {
            let (Some(n), Some(d)) = (pair[0].as_word(), pair.get(1).and_then(Item::as_dict))
            else {
                return Err(bad("each zone is `name { ... }`"));
            };
            if n == zone {
                let labels = match d.stream("cellLabels")?.last() {
                    Some(Item::List(l)) => l.to_labels(),
                    _ => None,
                }
                .ok_or_else(|| bad(&format!("zone {n}: cellLabels is not a list of integers")))?;
                if labels.iter().any(|&l| l < 0) {
                    return Err(bad(&format!("zone {n}: a negative cell label")));
                }
                return Ok(labels.iter().map(|&l| l as usize).collect());
            }
            names.push(n.to_string());
        }
    }
    Err(FoamError::at(
        pos,
        format!(
            "volFieldValue {name}: unknown cell zone name {zone}; valid cell zones: ({}) (read \
             from {})",
            names.join(" "),
            path.display()
        ),
    ))
}

impl FunctionObject for VolFieldValue {
    fn start(&mut self, fields: &dyn FieldSource, log: &mut Vec<String>) -> FoamResult<()> {
        let mut f = OutFile::create_dat(&self.dir, "volFieldValue", &self.start_name)?;
        f.write(&self.header())?;
        self.file = Some(f);
        if let Some(w) = &self.weight
            && fields.scalar(w).is_none()
        {
            return Err(FoamError::msg(format!(
                "volFieldValue {}: weightField {w} not found (a scalar cell field)",
                self.name
            )));
        }
        for n in &self.fields {
            if fields.scalar(n).is_none() && fields.vector(n).is_none() {
                log.push(format!(
                    "--> warning: volFieldValue {}: requested field {n} not found and not \
                     processed (coarsefoam has the carrier's velocity, pressure, volume fraction \
                     and turbulence fields)",
                    self.name
                ));
            }
        }
        Ok(())
    }

    fn write(&mut self, step: &Step, log: &mut Vec<String>) -> FoamResult<()> {
        let fields = step.fields;
        log.push(format!("volFieldValue {} write:", self.name));
        let mut text = self.style.current_time(step.now.t);
        let w: Option<Vec<f64>> = self
            .weight
            .as_ref()
            .and_then(|w| fields.scalar(w))
            .map(|f| self.values(f));
        let active = self.op != "none";
        for n in &self.fields {
            let out = if let Some(f) = fields.scalar(n) {
                Some(self.result(n, self.values(f), w.as_deref()))
            } else {
                fields
                    .vector(n)
                    .map(|f| self.result(n, self.values(f), w.as_deref()))
            };
            if let Some((dat, line)) = out
                && active
            {
                text.push_str(&dat);
                log.push(line);
            }
        }
        text.push('\n');
        log.push(String::new());
        if let Some(f) = self.file.as_mut() {
            f.write(&text)?;
        }
        Ok(())
    }
}
