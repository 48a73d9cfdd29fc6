//! A whole case to VTK: every time directory's cell fields on the internal mesh, the patches and the
//! Lagrangian clouds, with ParaView collections over time.
//!
//! The mesh and patches are decomposed and encoded once; the time directories are written in
//! parallel (each file's bytes do not depend on the thread count).

use std::fs;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::cloud::{cloud_names, write_cloud};
use super::{FieldData, MeshPiece, PatchPiece, PvdEntry, WriteOptions, write_pvd_entries};
use crate::cloud::motion::track::Tracker;
use crate::foam::{FoamError, FoamResult, Item, List};
use crate::mesh::{Geometry, PolyMesh};

/// What [`export_case`] and [`export_case_mesh`] write.
#[derive(Clone, Debug)]
pub struct ExportOptions {
    /// Output directory (default `<case>/VTK`).
    pub out_dir: Option<PathBuf>,
    /// Write the patches too.
    pub patches: bool,
    /// Write the Lagrangian clouds too.
    pub clouds: bool,
    /// Only the latest time directory.
    pub latest_only: bool,
    /// File options.
    pub write: WriteOptions,
}

impl Default for ExportOptions {
    fn default() -> Self {
        ExportOptions {
            out_dir: None,
            patches: true,
            clouds: true,
            latest_only: false,
            write: WriteOptions::default(),
        }
    }
}

/// Reads `internalField` of a volScalarField or volVectorField with `n_cells` cells: `uniform X` or
/// `nonuniform List<scalar|vector> N (...)`. Returns `None` for other classes.
fn read_internal_field(path: &Path, n_cells: usize) -> FoamResult<Option<FieldData>> {
    let file = crate::foam::read_file(path)?;
    let vector = match file.class() {
        Some("volScalarField") => false,
        Some("volVectorField") => true,
        _ => return Ok(None),
    };
    let entry = file.body.require("internalField")?;
    let items = entry.stream()?;
    let bad = |what: &str| {
        FoamError::at(
            &entry.pos,
            format!(
                "internalField: {what}; expected `uniform <value>` or `nonuniform List<{}> N (...)` \
                 with {n_cells} values",
                if vector { "vector" } else { "scalar" }
            ),
        )
    };
    match items.first().and_then(Item::as_word) {
        Some("uniform") => {
            let v = items
                .get(1)
                .ok_or_else(|| bad("no value after `uniform`"))?;
            if vector {
                let x = crate::foam::value::item_vector(v)
                    .ok_or_else(|| bad("the value is not a vector (x y z)"))?;
                Ok(Some(FieldData::Vector(vec![x; n_cells])))
            } else {
                let x = v.as_f64().ok_or_else(|| bad("the value is not a number"))?;
                Ok(Some(FieldData::Scalar(vec![x; n_cells])))
            }
        }
        Some("nonuniform") => {
            let list: &List = items
                .iter()
                .rev()
                .find_map(Item::as_list)
                .ok_or_else(|| bad("no list after `nonuniform`"))?;
            let data = if vector {
                let t = list
                    .to_tuples(3)
                    .ok_or_else(|| bad("the list is not a list of vectors"))?;
                FieldData::Vector(t.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
            } else {
                FieldData::Scalar(
                    list.to_scalars()
                        .ok_or_else(|| bad("the list is not a list of numbers"))?,
                )
            };
            if data.len() != n_cells {
                return Err(bad(&format!("the list has {} values", data.len())));
            }
            Ok(Some(data))
        }
        _ => Err(bad("neither `uniform` nor `nonuniform`")),
    }
}

/// The cell fields of a time directory, by file name.
fn read_time_fields(dir: &Path, n_cells: usize) -> FoamResult<Vec<(String, FieldData)>> {
    let mut files: Vec<PathBuf> = fs::read_dir(dir)
        .map_err(|e| FoamError::file(dir, format!("cannot list: {e}")))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    let mut fields = Vec::new();
    for f in files {
        let Some(stem) = f.file_name().map(|n| n.to_string_lossy().into_owned()) else {
            continue;
        };
        if stem.starts_with('.') || stem.ends_with('~') || stem.ends_with(".orig") {
            continue;
        }
        let field_name = stem.strip_suffix(".gz").unwrap_or(&stem).to_string();
        if let Some(data) = read_internal_field(&f, n_cells)? {
            fields.push((field_name, data));
        }
    }
    Ok(fields)
}

/// Exports a case: reads `constant/polyMesh` and writes what [`export_case_mesh`] writes.
pub fn export_case(case_dir: &Path, opts: &ExportOptions) -> FoamResult<Vec<PathBuf>> {
    let mesh = crate::mesh::read_polymesh(&case_dir.join("constant").join("polyMesh"))?;
    export_case_mesh(case_dir, &mesh, opts)
}

/// What one time directory gave: files written, and its entries in the two collections.
struct TimeOutput {
    written: Vec<PathBuf>,
    internal: Vec<PvdEntry>,
    boundary: Vec<PvdEntry>,
}

/// The mesh, patches and clouds, prepared once for every time directory.
struct Prepared<'a> {
    mesh: &'a PolyMesh,
    piece: MeshPiece,
    patches: Vec<(usize, PatchPiece)>,
    tracker: Option<Tracker<'a>>,
    clouds: Vec<String>,
    out_dir: PathBuf,
    case_name: String,
    write: WriteOptions,
}

impl Prepared<'_> {
    fn write_time(
        &self,
        case_dir: &Path,
        t: f64,
        name: &str,
        fields: bool,
    ) -> FoamResult<TimeOutput> {
        let dir = case_dir.join(name);
        let fields = if fields {
            read_time_fields(&dir, self.mesh.n_cells())?
        } else {
            Vec::new()
        };
        let base = format!("{}_{name}", self.case_name);
        let vtu = format!("{base}.vtu");
        self.piece.write(&self.out_dir.join(&vtu), &fields)?;
        let mut out = TimeOutput {
            written: vec![self.out_dir.join(&vtu)],
            internal: vec![PvdEntry {
                time: t,
                part: 0,
                name: None,
                file: vtu,
            }],
            boundary: Vec::new(),
        };
        for (i, p) in &self.patches {
            let patch_name = &self.mesh.patches[*i].name;
            let rel = format!("{base}/{patch_name}.vtp");
            let path = self.out_dir.join(&rel);
            p.write(&path, &[])?;
            out.boundary.push(PvdEntry {
                time: t,
                part: *i,
                name: Some(patch_name.clone()),
                file: rel,
            });
            out.written.push(path);
        }
        if let Some(tracker) = &self.tracker {
            for (k, cloud) in self.clouds.iter().enumerate() {
                let rel = format!("{base}/lagrangian/{cloud}.vtp");
                let path = self.out_dir.join(&rel);
                write_cloud(&path, tracker, &dir, cloud, &self.write)?;
                out.internal.push(PvdEntry {
                    time: t,
                    part: k + 1,
                    name: Some(cloud.clone()),
                    file: rel,
                });
                out.written.push(path);
            }
        }
        Ok(out)
    }
}

/// Exports a case with the given mesh: `VTK/<case>_<time>.vtu` with the volScalarField and
/// volVectorField internal fields of each time directory, `VTK/<case>_<time>/<patch>.vtp`,
/// `VTK/<case>_<time>/lagrangian/<cloud>.vtp` for every cloud found in any time directory (empty
/// where a time has none), and the collections `VTK/<case>.pvd` (internal mesh as part 0, each
/// cloud a named part after it) and `VTK/<case>_boundary.pvd` (one part per patch). Returns the
/// files written. A case without time directories is written once at time 0, mesh only.
pub fn export_case_mesh(
    case_dir: &Path,
    mesh: &PolyMesh,
    opts: &ExportOptions,
) -> FoamResult<Vec<PathBuf>> {
    let case_name = case_dir
        .canonicalize()
        .ok()
        .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| "case".to_string());
    let out_dir = opts.out_dir.clone().unwrap_or_else(|| case_dir.join("VTK"));
    let mut times = crate::case::list_times(case_dir)?;
    let no_time = times.is_empty();
    if no_time {
        times.push((0.0, "0".to_string()));
    }
    if opts.latest_only && times.len() > 1 {
        times.drain(..times.len() - 1);
    }
    let geometry = Geometry::new(mesh);
    let piece = MeshPiece::new(mesh, &geometry, &opts.write)?;
    let mut patches = Vec::new();
    if opts.patches {
        for (i, p) in mesh.patches.iter().enumerate() {
            if p.size > 0 {
                patches.push((i, PatchPiece::new(mesh, i, &opts.write)?));
            }
        }
    }
    let mut clouds: Vec<String> = Vec::new();
    if opts.clouds && !no_time {
        for (_, name) in &times {
            clouds.extend(cloud_names(&case_dir.join(name))?);
        }
        clouds.sort();
        clouds.dedup();
    }
    let prepared = Prepared {
        mesh,
        piece,
        patches,
        tracker: (!clouds.is_empty()).then(|| Tracker::new(mesh, &geometry)),
        clouds,
        out_dir: out_dir.clone(),
        case_name: case_name.clone(),
        write: opts.write.clone(),
    };
    let outputs: Vec<TimeOutput> = times
        .par_iter()
        .map(|(t, name)| prepared.write_time(case_dir, *t, name, !no_time))
        .collect::<FoamResult<_>>()?;
    let mut written = Vec::new();
    let mut internal = Vec::new();
    let mut boundary = Vec::new();
    for o in outputs {
        written.extend(o.written);
        internal.extend(o.internal);
        boundary.extend(o.boundary);
    }
    let pvd = out_dir.join(format!("{case_name}.pvd"));
    write_pvd_entries(&pvd, &internal)?;
    written.push(pvd);
    if opts.patches && !boundary.is_empty() {
        let pvd = out_dir.join(format!("{case_name}_boundary.pvd"));
        write_pvd_entries(&pvd, &boundary)?;
        written.push(pvd);
    }
    Ok(written)
}
