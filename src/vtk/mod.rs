//! VTK export: the internal mesh as an XML unstructured grid (`.vtu`), each patch as XML poly data
//! (`.vtp`), each Lagrangian cloud as XML poly data of vertices (`.vtp`, one point per parcel), and
//! time series as ParaView collections (`.pvd`).
//!
//! Cells are written as native VTK cells where they are hexahedra, wedges, pyramids or tetrahedra,
//! and decomposed otherwise ([`cells`]). Files are written by [`xml`] (raw appended binary, zlib
//! blocks); an export encodes the mesh once and copies its bytes into every time's file.
//!
//! ```no_run
//! use coarsefoam::vtk::{write_internal, FieldData};
//! # let mesh = coarsefoam::mesh::PolyMesh::default();
//! let p = FieldData::Scalar(vec![0.0; mesh.n_cells()]);
//! write_internal(std::path::Path::new("VTK/case_0.vtu"), &mesh, &[("p".into(), p)]).unwrap();
//! ```

pub mod cells;
pub mod cloud;
pub mod export;
pub mod xml;

use std::path::{Path, PathBuf};

pub use cells::{CellShape, Decomposition, decompose, recognise};
pub use export::{ExportOptions, export_case, export_case_mesh};
pub use xml::{Encoding, PvdEntry, write_pvd, write_pvd_entries};

use crate::foam::{FoamError, FoamResult};
use crate::mesh::{CompactLists, Geometry, PolyMesh};
use xml::{Array, Piece, Topology};

/// Values of one cell (or patch-face, or parcel) field.
#[derive(Clone, Debug, PartialEq)]
pub enum FieldData {
    /// One number per item (field units).
    Scalar(Vec<f64>),
    /// One 3-vector per item (field units).
    Vector(Vec<[f64; 3]>),
}

impl FieldData {
    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            FieldData::Scalar(v) => v.len(),
            FieldData::Vector(v) => v.len(),
        }
    }

    /// True if there is no value.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The values of items `map[0], map[1], ...` as a VTK array.
    fn array(&self, name: &str, map: &[usize], level: u32) -> FoamResult<Array> {
        match self {
            FieldData::Scalar(v) => {
                let out: Vec<f64> = map.iter().map(|&c| v[c]).collect();
                Array::f64s(name, 1, &out, level)
            }
            FieldData::Vector(v) => {
                let out: Vec<f64> = map.iter().flat_map(|&c| v[c]).collect();
                Array::f64s(name, 3, &out, level)
            }
        }
    }
}

/// How files are written.
#[derive(Clone, Debug)]
pub struct WriteOptions {
    /// zlib level of the binary data, 0 (none) to 9; 1 (the default) is nearly as small as 9 and
    /// much faster.
    pub compression: u32,
    /// Also write each cell field as point data: at a mesh point, the plain mean over the cells
    /// using it (as ParaView's Cell Data to Point Data); at an added centre point, its cell's value.
    pub point_data: bool,
    /// How the appended binary data is held (raw by default).
    pub encoding: Encoding,
}

impl Default for WriteOptions {
    fn default() -> Self {
        WriteOptions {
            compression: 1,
            point_data: false,
            encoding: Encoding::Raw,
        }
    }
}

fn check_fields(
    what: &str,
    n: usize,
    fields: &[(String, FieldData)],
    path: &Path,
) -> FoamResult<()> {
    for (name, f) in fields {
        if f.len() != n {
            return Err(FoamError::file(
                path,
                format!(
                    "field '{name}' has {} values but the {what} has {n}",
                    f.len()
                ),
            ));
        }
    }
    Ok(())
}

/// The internal mesh encoded once, for writing with any cell fields.
pub struct MeshPiece {
    decomposition: Decomposition,
    points: Array,
    connectivity: Array,
    offsets: Array,
    types: Array,
    cell_id: Array,
    /// The cells using each mesh point, when point data is written.
    point_cells: Option<CompactLists>,
    n_mesh_cells: usize,
    level: u32,
    encoding: Encoding,
}

impl MeshPiece {
    /// Decomposes and encodes `mesh` (cell centres from `geometry`).
    pub fn new(mesh: &PolyMesh, geometry: &Geometry, opts: &WriteOptions) -> FoamResult<MeshPiece> {
        crate::mesh::io::validate(mesh)?;
        let d = decompose(mesh, &geometry.cell_centres)?;
        let level = opts.compression;
        let flat: Vec<f64> = d.points.iter().flatten().copied().collect();
        let types: Vec<u8> = d.types.iter().map(|&t| t as u8).collect();
        let ids: Vec<i64> = d.cell_id.iter().map(|&c| c as i64).collect();
        Ok(MeshPiece {
            points: Array::f64s("Points", 3, &flat, level)?,
            connectivity: Array::u64s("connectivity", &d.connectivity, level)?,
            offsets: Array::u64s("offsets", &d.offsets, level)?,
            types: Array::u8s("types", &types, level)?,
            cell_id: Array::i64s("cellID", &ids, level)?,
            point_cells: opts
                .point_data
                .then(|| crate::mesh::addressing::point_cells(mesh)),
            decomposition: d,
            n_mesh_cells: mesh.n_cells(),
            level,
            encoding: opts.encoding,
        })
    }

    /// The mesh as VTK cells.
    pub fn decomposition(&self) -> &Decomposition {
        &self.decomposition
    }

    /// Writes the mesh with its cell fields (one value per mesh cell) as a `.vtu` file.
    pub fn write(&self, path: &Path, cell_fields: &[(String, FieldData)]) -> FoamResult<()> {
        let d = &self.decomposition;
        check_fields("mesh", self.n_mesh_cells, cell_fields, path)?;
        let mut cell = Vec::with_capacity(cell_fields.len());
        for (name, f) in cell_fields {
            cell.push(f.array(name, &d.cell_id, self.level)?);
        }
        let mut point = Vec::new();
        if let Some(pc) = &self.point_cells {
            for (name, f) in cell_fields {
                point.push(point_array(name, f, pc, &d.added_point_cell, self.level)?);
            }
        }
        let piece = Piece {
            n_points: d.points.len(),
            n_cells: d.n_cells(),
            points: &self.points,
            topology: Topology::Cells {
                connectivity: &self.connectivity,
                offsets: &self.offsets,
                types: &self.types,
            },
            point_data: point.iter().collect(),
            cell_data: std::iter::once(&self.cell_id).chain(&cell).collect(),
        };
        xml::write_piece(path, &piece, self.encoding)
    }
}

/// Writes the internal mesh with its cell fields (one value per mesh cell) as a `.vtu` file.
pub fn write_internal(
    path: &Path,
    mesh: &PolyMesh,
    cell_fields: &[(String, FieldData)],
) -> FoamResult<()> {
    write_internal_with(path, mesh, cell_fields, &WriteOptions::default())
}

/// [`write_internal`] with explicit options.
pub fn write_internal_with(
    path: &Path,
    mesh: &PolyMesh,
    cell_fields: &[(String, FieldData)],
    opts: &WriteOptions,
) -> FoamResult<()> {
    // MeshPiece::new validates the mesh and write checks the fields; the length check comes first
    // so that a wrong field costs no decomposition.
    check_fields("mesh", mesh.n_cells(), cell_fields, path)?;
    let geometry = Geometry::new(mesh);
    MeshPiece::new(mesh, &geometry, opts)?.write(path, cell_fields)
}

fn point_array(
    name: &str,
    data: &FieldData,
    point_cells: &CompactLists,
    added_point_cell: &[usize],
    level: u32,
) -> FoamResult<Array> {
    let mean = |cells: &[usize], v: &dyn Fn(usize) -> f64| {
        if cells.is_empty() {
            0.0
        } else {
            cells.iter().map(|&c| v(c)).sum::<f64>() / cells.len() as f64
        }
    };
    match data {
        FieldData::Scalar(v) => {
            let mut out: Vec<f64> = point_cells.iter().map(|cs| mean(cs, &|c| v[c])).collect();
            out.extend(added_point_cell.iter().map(|&c| v[c]));
            Array::f64s(name, 1, &out, level)
        }
        FieldData::Vector(v) => {
            let mut out = Vec::with_capacity(3 * (point_cells.len() + added_point_cell.len()));
            for cs in point_cells.iter() {
                out.extend((0..3).map(|k| mean(cs, &|c| v[c][k])));
            }
            out.extend(added_point_cell.iter().flat_map(|&c| v[c]));
            Array::f64s(name, 3, &out, level)
        }
    }
}

/// One patch encoded once, for writing with any face fields.
pub struct PatchPiece {
    n_points: usize,
    n_faces: usize,
    points: Array,
    connectivity: Array,
    offsets: Array,
    face_id: Array,
    level: u32,
    encoding: Encoding,
}

impl PatchPiece {
    /// Encodes patch `index` of `mesh`: its faces over the patch's own points.
    pub fn new(mesh: &PolyMesh, index: usize, opts: &WriteOptions) -> FoamResult<PatchPiece> {
        let patch = mesh.patches.get(index).ok_or_else(|| {
            FoamError::msg(format!(
                "patch {index} asked, the mesh has {}",
                mesh.patches.len()
            ))
        })?;
        let end = patch.start + patch.size;
        if end > mesh.faces.len() {
            return Err(FoamError::msg(format!(
                "patch '{}' ends at face {end} but the mesh has {} faces",
                patch.name,
                mesh.faces.len()
            )));
        }
        let mut local = vec![usize::MAX; mesh.points.len()];
        let mut points = Vec::new();
        let mut connectivity = Vec::new();
        let mut offsets = Vec::with_capacity(patch.size);
        for f in patch.start..end {
            for &p in mesh.faces.get(f) {
                if local[p] == usize::MAX {
                    local[p] = points.len() / 3;
                    points.extend_from_slice(&[
                        mesh.points[p].x,
                        mesh.points[p].y,
                        mesh.points[p].z,
                    ]);
                }
                connectivity.push(local[p] as u64);
            }
            offsets.push(connectivity.len() as u64);
        }
        let face_ids: Vec<i64> = (patch.start..end).map(|f| f as i64).collect();
        let level = opts.compression;
        Ok(PatchPiece {
            n_points: points.len() / 3,
            n_faces: patch.size,
            points: Array::f64s("Points", 3, &points, level)?,
            connectivity: Array::u64s("connectivity", &connectivity, level)?,
            offsets: Array::u64s("offsets", &offsets, level)?,
            face_id: Array::i64s("faceID", &face_ids, level)?,
            level,
            encoding: opts.encoding,
        })
    }

    /// Writes the patch with its face fields (one value per patch face) as a `.vtp` file.
    pub fn write(&self, path: &Path, face_fields: &[(String, FieldData)]) -> FoamResult<()> {
        check_fields("patch", self.n_faces, face_fields, path)?;
        let identity: Vec<usize> = (0..self.n_faces).collect();
        let mut cell = Vec::with_capacity(face_fields.len());
        for (name, f) in face_fields {
            cell.push(f.array(name, &identity, self.level)?);
        }
        let piece = Piece {
            n_points: self.n_points,
            n_cells: self.n_faces,
            points: &self.points,
            topology: Topology::Polys {
                connectivity: &self.connectivity,
                offsets: &self.offsets,
            },
            point_data: Vec::new(),
            cell_data: std::iter::once(&self.face_id).chain(&cell).collect(),
        };
        xml::write_piece(path, &piece, self.encoding)
    }
}

/// Writes patch `index` of the mesh as a `.vtp` file of its faces (the patch's own points only), with
/// the `faceID` (mesh face) array and the given face fields (one value per patch face).
pub fn write_patch(
    path: &Path,
    mesh: &PolyMesh,
    index: usize,
    face_fields: &[(String, FieldData)],
    opts: &WriteOptions,
) -> FoamResult<()> {
    crate::mesh::io::validate(mesh)?;
    PatchPiece::new(mesh, index, opts)
        .map_err(|e| FoamError::file(path, e.message))?
        .write(path, face_fields)
}

/// Writes one `<dir>/<patch>.vtp` per non-empty patch (no fields); returns the files in patch order.
pub fn write_patches(dir: &Path, mesh: &PolyMesh, opts: &WriteOptions) -> FoamResult<Vec<PathBuf>> {
    let mut out = Vec::new();
    for (i, p) in mesh.patches.iter().enumerate() {
        if p.size == 0 {
            continue;
        }
        let path = dir.join(format!("{}.vtp", p.name));
        write_patch(&path, mesh, i, &[], opts)?;
        out.push(path);
    }
    Ok(out)
}
