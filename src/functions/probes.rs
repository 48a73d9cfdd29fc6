//! v1912's `probes`: the value of fields at points, one file per field,
//! `postProcessing/<name>/<startTime>/<field>`, a row per write.
//!
//! | keyword | default | meaning |
//! |---|---|---|
//! | `probeLocations` | required | `((x y z) ...)` (m) |
//! | `fields` | required | names, or quoted regular expressions |
//! | `fixedLocations` | `true` | the points do not move (the mesh is static: either way the same) |
//! | `interpolationScheme` | `cell` | the value of the cell holding the point; only `cell` is run |
//! | `includeOutOfBounds` | `true` | columns for the points outside the mesh (`-1e+300`) |
//!
//! Each point is sampled in the cell holding it (a face field such as `phi` at the face of that
//! cell whose centre is nearest the cell centre, v1912's choice). A point in no cell is named in a
//! warning, marked `# Not Found` in the header and written as v1912's unset value `-VGREAT`. The
//! header is v1912's: a `# Probe i (x y z)` line per point, then the probe numbers and `# Time`,
//! in the stream's default number format at `writePrecision`, columns `writePrecision + 7` wide.
//! A restart writes into a new `<startTime>` directory, as v1912 does.

use std::path::PathBuf;

use nalgebra::Vector3;

use super::output::{OutFile, gen_vec, general, output_dir, right};
use super::{Constructed, FieldSource, FunctionObject, Selector, Setup, Step, Style};
use crate::field::FvMesh;
use crate::foam::{Dict, FoamError, FoamResult, Item};

/// v1912's unset probe value (`-VGREAT`).
const UNSET: f64 = -1e300;

/// What kind of field a file samples.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Scalar,
    Vector,
    Surface,
}

/// A `probes` function object.
#[derive(Debug)]
pub struct Probes {
    name: String,
    locations: Vec<Vector3<f64>>,
    selectors: Vec<Selector>,
    /// The cell holding each point.
    cells: Vec<Option<usize>>,
    /// The face of that cell sampled for face fields.
    faces: Vec<Option<usize>>,
    include_out_of_bounds: bool,
    style: Style,
    dir: PathBuf,
    /// Per sampled field: name, kind, file.
    files: Vec<(String, Kind, OutFile)>,
    /// The face ranges of the patches (start, size), for face fields on boundary faces.
    patch_ranges: Vec<(usize, usize)>,
    n_internal: usize,
}

impl Probes {
    /// The constructor [`super::construct`] calls: reads the dictionary and finds the cells
    /// (warning for the points outside the mesh).
    pub fn construct(name: &str, dict: &Dict, setup: &Setup) -> FoamResult<Constructed> {
        let e = dict.require("probeLocations")?;
        let locations = match dict.stream("probeLocations")? {
            [Item::List(l)] if l.is_empty() => Vec::new(),
            [Item::List(l)] => l
                .to_tuples(3)
                .ok_or_else(|| {
                    FoamError::at(
                        &e.pos,
                        "probeLocations: expected a list of points, such as `((0 0 0) (1 0 0))`",
                    )
                })?
                .chunks_exact(3)
                .map(|c| Vector3::new(c[0], c[1], c[2]))
                .collect(),
            _ => {
                return Err(FoamError::at(
                    &e.pos,
                    "probeLocations: expected a list of points, such as `((0 0 0) (1 0 0))`",
                ));
            }
        };
        let selectors = super::read_selectors(dict, "fields")?;
        let fixed = dict.switch_or("fixedLocations", true)?;
        let scheme = dict.word_or("interpolationScheme", "cell")?;
        if fixed && scheme != "cell" {
            return Err(FoamError::at(
                &dict.require("interpolationScheme")?.pos,
                format!(
                    "probes {name}: interpolationScheme {scheme} is not supported by coarsefoam; \
                     accepted: cell (the value of the cell holding the point)"
                ),
            ));
        }
        let include_out_of_bounds = dict.switch_or("includeOutOfBounds", true)?;
        let region = dict.word_or("region", "region0")?;
        if region != "region0" {
            return Err(FoamError::at(
                &dict.require("region")?.pos,
                format!("probes {name}: region {region}: coarsefoam has one mesh (region0)"),
            ));
        }
        let style = Style::read(dict, setup.style)?;
        let mut log = Vec::new();
        if !fixed && scheme != "cell" {
            log.push(format!(
                "--> warning: probes {name}: only cell interpolation can be applied when not \
                 using fixedLocations; interpolationScheme {scheme} ignored"
            ));
        }
        let locator = crate::mesh::CellLocator::new(setup.poly, setup.geom);
        let cells: Vec<Option<usize>> = locations.iter().map(|p| locator.find_cell(p)).collect();
        let faces = nearest_faces(setup, &cells);
        for (p, c) in locations.iter().zip(&cells) {
            if c.is_none() {
                log.push(format!(
                    "--> warning: probes {name}: did not find location {} in any cell. Skipping \
                     location.",
                    gen_vec(p, style.precision)
                ));
            }
        }
        let mesh: &FvMesh = setup.mesh;
        let probes = Probes {
            name: name.to_string(),
            locations,
            selectors,
            cells,
            faces,
            include_out_of_bounds,
            style,
            dir: output_dir(setup.case_dir, name, &setup.start_name()),
            files: Vec::new(),
            patch_ranges: mesh.patches.iter().map(|p| (p.start, p.size)).collect(),
            n_internal: mesh.n_internal,
        };
        Ok((Box::new(probes), log))
    }

    /// The header of a field's file.
    fn header(&self) -> String {
        let p = self.style.precision;
        let mut s = String::new();
        for (i, (x, c)) in self.locations.iter().zip(&self.cells).enumerate() {
            s.push_str(&format!("# Probe {i} {}", gen_vec(x, p)));
            if c.is_none() {
                s.push_str("  # Not Found");
            }
            s.push('\n');
        }
        s.push('#');
        s.push_str(&right("Probe", p + 6));
        for (i, c) in self.cells.iter().enumerate() {
            if self.include_out_of_bounds || c.is_some() {
                s.push(' ');
                s.push_str(&right(&i.to_string(), p + 7));
            }
        }
        s.push('\n');
        s.push('#');
        s.push_str(&right("Time", p + 6));
        s.push('\n');
        s
    }

    /// The value of face `f` of face field `phi`.
    fn face_value(&self, phi: &crate::field::SurfaceField, f: usize) -> f64 {
        if f < self.n_internal {
            return phi.internal[f];
        }
        self.patch_ranges
            .iter()
            .zip(&phi.patches)
            .find(|((start, size), _)| f >= *start && f < start + size)
            .and_then(|((start, _), v)| v.get(f - start).copied())
            .unwrap_or(UNSET)
    }
}

/// For each found cell, its face whose centre is nearest the cell centre (the first of equals, in
/// the order of OpenFOAM's `cells()`).
fn nearest_faces(setup: &Setup, cells: &[Option<usize>]) -> Vec<Option<usize>> {
    let wanted: Vec<usize> = cells.iter().flatten().copied().collect();
    if wanted.is_empty() {
        return vec![None; cells.len()];
    }
    let cell_faces = crate::mesh::addressing::cell_faces(setup.poly);
    let mesh = setup.mesh;
    cells
        .iter()
        .map(|c| {
            let c = (*c)?;
            let mut best: Option<(f64, usize)> = None;
            for &f in cell_faces.get(c) {
                let d = (mesh.cf[f] - mesh.c[c]).norm();
                if best.is_none_or(|(m, _)| d < m) {
                    best = Some((d, f));
                }
            }
            best.map(|b| b.1)
        })
        .collect()
}

impl FunctionObject for Probes {
    fn start(&mut self, fields: &dyn FieldSource, log: &mut Vec<String>) -> FoamResult<()> {
        let names = super::select(&self.selectors, &fields.names());
        let header = self.header();
        for n in names {
            let kind = if fields.scalar(&n).is_some() {
                Kind::Scalar
            } else if fields.vector(&n).is_some() {
                Kind::Vector
            } else if fields.surface(&n).is_some() {
                Kind::Surface
            } else {
                log.push(format!(
                    "--> warning: probes {}: field {n} not found; not probed (coarsefoam has the \
                     carrier's velocity, pressure, flux, volume fraction and turbulence fields)",
                    self.name
                ));
                continue;
            };
            let mut f = OutFile::create(self.dir.join(&n))?;
            f.write(&header)?;
            self.files.push((n, kind, f));
        }
        Ok(())
    }

    fn write(&mut self, step: &Step, _log: &mut Vec<String>) -> FoamResult<()> {
        let (fields, now) = (step.fields, step.now);
        // v1912 writes no row without points (the files have their header only).
        if self.locations.is_empty() {
            return Ok(());
        }
        let p = self.style.precision;
        let w = p + 7;
        let mut rows = Vec::with_capacity(self.files.len());
        for (n, kind, _) in &self.files {
            let mut s = right(&general(now.t, p), w);
            for (c, f) in self.cells.iter().zip(&self.faces) {
                if !(self.include_out_of_bounds || c.is_some()) {
                    continue;
                }
                s.push(' ');
                match kind {
                    Kind::Scalar => {
                        let v = match (c, fields.scalar(n)) {
                            (Some(c), Some(field)) => field.internal[*c],
                            _ => UNSET,
                        };
                        s.push_str(&right(&general(v, p), w));
                    }
                    Kind::Vector => {
                        let v = match (c, fields.vector(n)) {
                            (Some(c), Some(field)) => field.internal[*c],
                            _ => Vector3::repeat(UNSET),
                        };
                        // setw pads the opening parenthesis only.
                        s.push_str(&right("(", w));
                        let t = gen_vec(&v, p);
                        s.push_str(&t[1..]);
                    }
                    Kind::Surface => {
                        let v = match (f, fields.surface(n)) {
                            (Some(f), Some(phi)) => self.face_value(phi, *f),
                            _ => UNSET,
                        };
                        s.push_str(&right(&general(v, p), w));
                    }
                }
            }
            s.push('\n');
            rows.push(s);
        }
        for ((_, _, f), row) in self.files.iter_mut().zip(rows) {
            f.write(&row)?;
        }
        Ok(())
    }
}
