//! VTK export through `vtkio`: the internal mesh as an XML unstructured grid (`.vtu`), each patch as
//! XML poly data (`.vtp`), and time series as ParaView collections (`.pvd`).
//!
//! Cells are recognised from the face-based polyMesh and written as native VTK cells (hexahedron,
//! wedge, pyramid, tetrahedron) in VTK's vertex order. `vtkio` cannot write `VTK_POLYHEDRON` (it has
//! no `faces`/`faceoffsets` arrays), so every other cell is decomposed as `foamToVTK` does by default:
//! one pyramid (quadrilateral face) or tetrahedron (triangle) per face with its apex at an added point
//! at the cell centre; faces with more than four points are first split into quadrilaterals and a
//! triangle. The first piece of a decomposed cell keeps the cell's position, the others are appended
//! after the last mesh cell, and the `cellID` cell array names the mesh cell of every VTK cell, so the
//! first `n_cells` VTK cells are the mesh cells in order.
//!
//! ```no_run
//! use coarsefoam::vtk::{write_internal, FieldData};
//! # let mesh = coarsefoam::mesh::PolyMesh::default();
//! let p = FieldData::Scalar(vec![0.0; mesh.n_cells()]);
//! write_internal(std::path::Path::new("VTK/case_0.vtu"), &mesh, &[("p".into(), p)]).unwrap();
//! ```

use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataArray, DataSet, ElementType, IOBuffer,
    PolyDataPiece, UnstructuredGridPiece, Version, VertexNumbers, Vtk,
};
use vtkio::xml::Compressor;

use crate::foam::{FoamError, FoamResult, Item, List};
use crate::mesh::addressing::cell_faces;
use crate::mesh::{CompactLists, PolyMesh};

/// Values of one cell (or patch-face) field.
#[derive(Clone, Debug, PartialEq)]
pub enum FieldData {
    /// One number per cell (field units).
    Scalar(Vec<f64>),
    /// One 3-vector per cell (field units).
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
}

/// How files are written.
#[derive(Clone, Debug)]
pub struct WriteOptions {
    /// zlib level of the inline binary data, 0 (none) to 9; 1 (the default) is nearly as small as 9
    /// and much faster.
    pub compression: u32,
    /// Also write each cell field as point data: at a mesh point, the plain mean over the cells
    /// using it (as ParaView's Cell Data to Point Data); at an added centre point, its cell's value.
    pub point_data: bool,
}

impl Default for WriteOptions {
    fn default() -> Self {
        WriteOptions {
            compression: 1,
            point_data: false,
        }
    }
}

/// The shape a cell was recognised as, with its points in VTK's vertex order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CellShape {
    /// `VTK_HEXAHEDRON` (12).
    Hex([usize; 8]),
    /// `VTK_WEDGE` (13): points 0-2 are a triangle whose right-hand normal points away from 3-5.
    Wedge([usize; 6]),
    /// `VTK_PYRAMID` (14): base 0-3 with its right-hand normal towards the apex 4.
    Pyramid([usize; 5]),
    /// `VTK_TETRA` (10): base 0-2 with its right-hand normal towards point 3.
    Tet([usize; 4]),
    /// Anything else: written decomposed.
    Polyhedron,
}

// VTK's faces of each native cell, each listed so that its right-hand normal points out of the cell.
// Used to check a candidate vertex order against the mesh's own faces.
const HEX_FACES: [&[usize]; 6] = [
    &[0, 3, 2, 1],
    &[4, 5, 6, 7],
    &[0, 1, 5, 4],
    &[1, 2, 6, 5],
    &[2, 3, 7, 6],
    &[3, 0, 4, 7],
];
const WEDGE_FACES: [&[usize]; 5] = [
    &[0, 1, 2],
    &[3, 5, 4],
    &[0, 3, 4, 1],
    &[1, 4, 5, 2],
    &[2, 5, 3, 0],
];
const PYRAMID_FACES: [&[usize]; 5] = [
    &[0, 3, 2, 1],
    &[0, 1, 4],
    &[1, 2, 4],
    &[2, 3, 4],
    &[3, 0, 4],
];
const TET_FACES: [&[usize]; 4] = [&[0, 2, 1], &[0, 1, 3], &[1, 2, 3], &[2, 0, 3]];

/// Face `f` with its points ordered so that the right-hand normal points out of `cell`.
fn outward_face(mesh: &PolyMesh, f: usize, cell: usize) -> Vec<usize> {
    let mut v = mesh.faces.get(f).to_vec();
    if mesh.owner[f] != cell {
        v.reverse();
    }
    v
}

/// True if `a` is the cycle `t` mapped through `order` (same direction, any starting point).
fn same_cycle_mapped(a: &[usize], t: &[usize], order: &[usize]) -> bool {
    let n = a.len();
    if n != t.len() || n == 0 {
        return false;
    }
    let Some(s) = a.iter().position(|&p| p == order[t[0]]) else {
        return false;
    };
    (1..n).all(|i| a[(s + i) % n] == order[t[i]])
}

/// True if the cell's outward faces are exactly VTK's faces of `order` (each used once).
fn faces_match(faces: &[Vec<usize>], order: &[usize], template: &[&[usize]]) -> bool {
    if faces.len() != template.len() {
        return false;
    }
    let mut used = [false; 8];
    for f in faces {
        let hit =
            (0..template.len()).find(|&k| !used[k] && same_cycle_mapped(f, template[k], order));
        match hit {
            Some(k) => used[k] = true,
            None => return false,
        }
    }
    true
}

/// The points joined to `p` by an edge of one of `faces`.
fn edge_neighbours(faces: &[Vec<usize>], p: usize) -> Vec<usize> {
    let mut out = Vec::new();
    for f in faces {
        let n = f.len();
        for i in 0..n {
            if f[i] == p {
                for q in [f[(i + 1) % n], f[(i + n - 1) % n]] {
                    if !out.contains(&q) {
                        out.push(q);
                    }
                }
            }
        }
    }
    out
}

/// For each point of `base`, the one point joined to it by an edge and not in `base`.
fn opposite(faces: &[Vec<usize>], base: &[usize]) -> Option<Vec<usize>> {
    base.iter()
        .map(|&p| {
            let off: Vec<usize> = edge_neighbours(faces, p)
                .into_iter()
                .filter(|q| !base.contains(q))
                .collect();
            if off.len() == 1 { Some(off[0]) } else { None }
        })
        .collect()
}

/// The polygon turned over, keeping its first point first.
fn flipped(f: &[usize]) -> Vec<usize> {
    f.iter()
        .take(1)
        .chain(f.iter().skip(1).rev())
        .copied()
        .collect()
}

/// Recognises a cell from its faces, each ordered with the right-hand normal pointing out of the
/// cell. Returns `Polyhedron` for any cell that is not exactly a hex, wedge, pyramid or tet.
pub fn recognise(faces: &[Vec<usize>]) -> CellShape {
    let mut pts: Vec<usize> = faces.iter().flatten().copied().collect();
    pts.sort_unstable();
    pts.dedup();
    let n_tri = faces.iter().filter(|f| f.len() == 3).count();
    let n_quad = faces.iter().filter(|f| f.len() == 4).count();
    let shape = match (faces.len(), n_tri, n_quad, pts.len()) {
        (6, 0, 6, 8) => {
            // The base's reversed outward face has its normal towards the top, as VTK wants.
            let base = flipped(&faces[0]);
            opposite(faces, &base).and_then(|top| {
                let o = [
                    base[0], base[1], base[2], base[3], top[0], top[1], top[2], top[3],
                ];
                faces_match(faces, &o, &HEX_FACES).then_some(CellShape::Hex(o))
            })
        }
        (5, 2, 3, 6) => {
            // VTK's wedge is the odd one: its first triangle's normal points out of the cell.
            faces.iter().find(|f| f.len() == 3).and_then(|t| {
                opposite(faces, t).and_then(|top| {
                    let o = [t[0], t[1], t[2], top[0], top[1], top[2]];
                    faces_match(faces, &o, &WEDGE_FACES).then_some(CellShape::Wedge(o))
                })
            })
        }
        (5, 4, 1, 5) => faces.iter().find(|f| f.len() == 4).and_then(|q| {
            let base = flipped(q);
            pts.iter().find(|p| !base.contains(p)).and_then(|&apex| {
                let o = [base[0], base[1], base[2], base[3], apex];
                faces_match(faces, &o, &PYRAMID_FACES).then_some(CellShape::Pyramid(o))
            })
        }),
        (4, 4, 0, 4) => {
            let base = flipped(&faces[0]);
            pts.iter().find(|p| !base.contains(p)).and_then(|&apex| {
                let o = [base[0], base[1], base[2], apex];
                faces_match(faces, &o, &TET_FACES).then_some(CellShape::Tet(o))
            })
        }
        _ => None,
    };
    shape.unwrap_or(CellShape::Polyhedron)
}

/// Splits a polygon of more than four points into quadrilaterals and at most one triangle, fanned
/// from its first point (the orientation of the polygon is kept).
fn split_polygon(f: &[usize]) -> Vec<Vec<usize>> {
    let n = f.len();
    if n <= 4 {
        return vec![f.to_vec()];
    }
    let mut out = Vec::new();
    let mut i = 1;
    while i + 2 < n {
        out.push(vec![f[0], f[i], f[i + 1], f[i + 2]]);
        i += 2;
    }
    if i + 1 < n {
        out.push(vec![f[0], f[i], f[i + 1]]);
    }
    out
}

/// Splits a face of more than four points like [`split_polygon`], fanned from the point that makes
/// the best pieces: the one whose thinnest piece corner (smallest triangle of three consecutive
/// points of a piece) is largest. Boundary faces of dual meshes have runs of collinear points, and a
/// fan from the wrong point gives pieces of zero area there (zero-volume cells in VTK). Ties go to
/// the lowest start, so the result is deterministic.
fn split_face(points: &[Vector3<f64>], f: &[usize]) -> Vec<Vec<usize>> {
    if f.len() <= 4 {
        return vec![f.to_vec()];
    }
    let corner = |a: usize, b: usize, c: usize| {
        (points[b] - points[a])
            .cross(&(points[c] - points[b]))
            .norm()
    };
    let score = |pieces: &[Vec<usize>]| {
        pieces
            .iter()
            .flat_map(|q| {
                let n = q.len();
                (0..n).map(move |i| corner(q[(i + n - 1) % n], q[i], q[(i + 1) % n]))
            })
            .fold(f64::INFINITY, f64::min)
    };
    let mut best: Option<(f64, Vec<Vec<usize>>)> = None;
    let mut rotated = f.to_vec();
    for _ in 0..f.len() {
        let pieces = split_polygon(&rotated);
        let sc = score(&pieces);
        if best.as_ref().is_none_or(|(b, _)| sc > *b) {
            best = Some((sc, pieces));
        }
        rotated.rotate_left(1);
    }
    best.map(|b| b.1).unwrap_or_else(|| split_polygon(f))
}

/// The mesh as VTK cells: native shapes, decomposed polyhedra and the points added at their centres.
#[derive(Clone, Debug, Default)]
pub struct Decomposition {
    /// Mesh points followed by one added point per decomposed cell (m).
    pub points: Vec<[f64; 3]>,
    /// Concatenated VTK vertex lists.
    pub connectivity: Vec<u64>,
    /// End of each VTK cell in `connectivity`.
    pub offsets: Vec<u64>,
    /// VTK cell types.
    pub types: Vec<CellType>,
    /// The mesh cell of every VTK cell.
    pub cell_id: Vec<usize>,
    /// Number of mesh cells written decomposed.
    pub n_decomposed: usize,
    /// The mesh cell of each added centre point (point `n_points + i` is the centre of cell
    /// `added_point_cell[i]`).
    pub added_point_cell: Vec<usize>,
}

impl Decomposition {
    /// Number of VTK cells.
    pub fn n_cells(&self) -> usize {
        self.types.len()
    }

    fn push(&mut self, kind: CellType, verts: &[usize], cell: usize) {
        self.connectivity.extend(verts.iter().map(|&p| p as u64));
        self.offsets.push(self.connectivity.len() as u64);
        self.types.push(kind);
        self.cell_id.push(cell);
    }
}

/// Decomposes the mesh into VTK cells; `centres` (m) are the cell centres used as apex of the
/// pieces of polyhedra.
pub fn decompose(mesh: &PolyMesh, centres: &[Vector3<f64>]) -> FoamResult<Decomposition> {
    crate::mesh::io::validate(mesh)?;
    let n_cells = mesh.n_cells();
    if centres.len() != n_cells {
        return Err(FoamError::msg(format!(
            "{} cell centres given for {n_cells} cells",
            centres.len()
        )));
    }
    let cf = cell_faces(mesh);
    let mut d = Decomposition {
        points: mesh.points.iter().map(|p| [p.x, p.y, p.z]).collect(),
        ..Default::default()
    };
    // Pieces after the first of each decomposed cell, appended at the end.
    let mut extra: Vec<(CellType, Vec<usize>, usize)> = Vec::new();
    for (c, centre) in centres.iter().enumerate() {
        let faces: Vec<Vec<usize>> = cf
            .get(c)
            .iter()
            .map(|&f| outward_face(mesh, f, c))
            .collect();
        match recognise(&faces) {
            CellShape::Hex(v) => d.push(CellType::Hexahedron, &v, c),
            CellShape::Wedge(v) => d.push(CellType::Wedge, &v, c),
            CellShape::Pyramid(v) => d.push(CellType::Pyramid, &v, c),
            CellShape::Tet(v) => d.push(CellType::Tetra, &v, c),
            CellShape::Polyhedron => {
                let apex = d.points.len();
                d.points.push([centre.x, centre.y, centre.z]);
                d.added_point_cell.push(c);
                d.n_decomposed += 1;
                let mut first = true;
                for f in &faces {
                    for piece in split_face(&mesh.points, f) {
                        // Reversed so that the base's normal points towards the apex inside.
                        let mut v = flipped(&piece);
                        v.push(apex);
                        let kind = if v.len() == 5 {
                            CellType::Pyramid
                        } else {
                            CellType::Tetra
                        };
                        if first {
                            d.push(kind, &v, c);
                            first = false;
                        } else {
                            extra.push((kind, v, c));
                        }
                    }
                }
                if first {
                    return Err(FoamError::msg(format!("cell {c} has no face")));
                }
            }
        }
    }
    for (kind, v, c) in extra {
        d.push(kind, &v, c);
    }
    Ok(d)
}

fn vtk_err(path: &Path, e: impl std::fmt::Display) -> FoamError {
    FoamError::file(path, format!("cannot write VTK file: {e}"))
}

/// Writes through a temporary file in the same directory, renamed over `path` when complete, so a
/// reader never sees half a file.
fn write_atomic(
    path: &Path,
    body: impl FnOnce(&mut BufWriter<fs::File>) -> Result<(), String>,
) -> FoamResult<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    if let Some(d) = dir {
        fs::create_dir_all(d).map_err(|e| FoamError::file(d, format!("cannot create: {e}")))?;
    }
    let name = path
        .file_name()
        .ok_or_else(|| FoamError::file(path, "not a file name"))?
        .to_string_lossy();
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let f = fs::File::create(&tmp).map_err(|e| e.to_string())?;
        let mut w = BufWriter::new(f);
        body(&mut w)?;
        let f = w.into_inner().map_err(|e| e.to_string())?;
        f.sync_all().map_err(|e| e.to_string())?;
        fs::rename(&tmp, path).map_err(|e| e.to_string())
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(vtk_err(path, e));
    }
    Ok(())
}

fn write_vtk_xml(path: &Path, data: DataSet, opts: &WriteOptions) -> FoamResult<()> {
    let vtk = Vtk {
        version: Version::new_xml(1, 0),
        title: String::new(),
        byte_order: ByteOrder::LittleEndian,
        data,
        file_path: None,
    };
    let level = opts.compression.min(9);
    let file = vtk
        .try_into_xml_format(Compressor::ZLib, level)
        .map_err(|e| vtk_err(path, e))?;
    write_atomic(path, |w| file.write(w).map_err(|e| e.to_string()))
}

fn field_attribute(name: &str, data: &FieldData, map: &[usize]) -> Attribute {
    match data {
        FieldData::Scalar(v) => Attribute::DataArray(DataArray {
            name: name.to_string(),
            elem: ElementType::Scalars {
                num_comp: 1,
                lookup_table: None,
            },
            data: IOBuffer::F64(map.iter().map(|&c| v[c]).collect()),
        }),
        FieldData::Vector(v) => Attribute::DataArray(DataArray {
            name: name.to_string(),
            elem: ElementType::Vectors,
            data: IOBuffer::F64(map.iter().flat_map(|&c| v[c]).collect()),
        }),
    }
}

fn id_attribute(name: &str, ids: &[usize]) -> Attribute {
    Attribute::DataArray(DataArray {
        name: name.to_string(),
        elem: ElementType::Scalars {
            num_comp: 1,
            lookup_table: None,
        },
        data: IOBuffer::I64(ids.iter().map(|&i| i as i64).collect()),
    })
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
    check_fields("mesh", mesh.n_cells(), cell_fields, path)?;
    crate::mesh::io::validate(mesh)?;
    let geometry = crate::mesh::Geometry::new(mesh);
    let d = decompose(mesh, &geometry.cell_centres)?;
    let mut cell = vec![id_attribute("cellID", &d.cell_id)];
    for (name, f) in cell_fields {
        cell.push(field_attribute(name, f, &d.cell_id));
    }
    let point = if opts.point_data && !cell_fields.is_empty() {
        let pc = crate::mesh::addressing::point_cells(mesh);
        cell_fields
            .iter()
            .map(|(name, f)| point_attribute(name, f, &pc, &d.added_point_cell))
            .collect()
    } else {
        Vec::new()
    };
    let piece = UnstructuredGridPiece {
        points: IOBuffer::F64(d.points.iter().flatten().copied().collect()),
        cells: Cells {
            cell_verts: VertexNumbers::XML {
                connectivity: d.connectivity,
                offsets: d.offsets,
            },
            types: d.types,
        },
        data: Attributes { point, cell },
    };
    write_vtk_xml(path, DataSet::inline(piece), opts)
}

fn point_attribute(
    name: &str,
    data: &FieldData,
    point_cells: &CompactLists,
    added_point_cell: &[usize],
) -> Attribute {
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
            Attribute::DataArray(DataArray {
                name: name.to_string(),
                elem: ElementType::Scalars {
                    num_comp: 1,
                    lookup_table: None,
                },
                data: IOBuffer::F64(out),
            })
        }
        FieldData::Vector(v) => {
            let mut out = Vec::with_capacity(3 * (point_cells.len() + added_point_cell.len()));
            for cs in point_cells.iter() {
                out.extend((0..3).map(|k| mean(cs, &|c| v[c][k])));
            }
            out.extend(added_point_cell.iter().flat_map(|&c| v[c]));
            Attribute::DataArray(DataArray {
                name: name.to_string(),
                elem: ElementType::Vectors,
                data: IOBuffer::F64(out),
            })
        }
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
    let patch = mesh.patches.get(index).ok_or_else(|| {
        FoamError::file(
            path,
            format!("patch {index} asked, the mesh has {}", mesh.patches.len()),
        )
    })?;
    let end = patch.start + patch.size;
    if end > mesh.faces.len() {
        return Err(FoamError::file(
            path,
            format!(
                "patch '{}' ends at face {end} but the mesh has {} faces",
                patch.name,
                mesh.faces.len()
            ),
        ));
    }
    check_fields("patch", patch.size, face_fields, path)?;
    let mut local = vec![usize::MAX; mesh.points.len()];
    let mut points = Vec::new();
    let mut connectivity = Vec::new();
    let mut offsets = Vec::with_capacity(patch.size);
    for f in patch.start..end {
        for &p in mesh.faces.get(f) {
            if local[p] == usize::MAX {
                local[p] = points.len() / 3;
                points.extend_from_slice(&[mesh.points[p].x, mesh.points[p].y, mesh.points[p].z]);
            }
            connectivity.push(local[p] as u64);
        }
        offsets.push(connectivity.len() as u64);
    }
    let identity: Vec<usize> = (0..patch.size).collect();
    let face_ids: Vec<usize> = (patch.start..end).collect();
    let mut cell = vec![id_attribute("faceID", &face_ids)];
    for (name, f) in face_fields {
        cell.push(field_attribute(name, f, &identity));
    }
    let piece = PolyDataPiece {
        points: IOBuffer::F64(points),
        polys: Some(VertexNumbers::XML {
            connectivity,
            offsets,
        }),
        data: Attributes {
            point: Vec::new(),
            cell,
        },
        ..Default::default()
    };
    write_vtk_xml(path, DataSet::inline(piece), opts)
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

fn xml_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c => o.push(c),
        }
    }
    o
}

/// One data set of a ParaView collection.
#[derive(Clone, Debug, PartialEq)]
pub struct PvdEntry {
    /// Time (s).
    pub time: f64,
    /// Part number: data sets of the same time and different parts form the blocks of one data set.
    pub part: usize,
    /// Block name shown by ParaView, if any.
    pub name: Option<String>,
    /// File, relative to the `.pvd` file's directory.
    pub file: String,
}

/// Writes a ParaView collection (`.pvd`) of one data set per time: `(time (s), file relative to
/// the .pvd)`.
pub fn write_pvd(path: &Path, entries: &[(f64, String)]) -> FoamResult<()> {
    let e: Vec<PvdEntry> = entries
        .iter()
        .map(|(t, f)| PvdEntry {
            time: *t,
            part: 0,
            name: None,
            file: f.clone(),
        })
        .collect();
    write_pvd_entries(path, &e)
}

/// Writes a ParaView collection (`.pvd`) with explicit parts and block names.
pub fn write_pvd_entries(path: &Path, entries: &[PvdEntry]) -> FoamResult<()> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" \
         byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for e in entries {
        if !e.time.is_finite() {
            return Err(FoamError::file(
                path,
                format!("time {} of '{}' is not a finite number", e.time, e.file),
            ));
        }
        s.push_str(&format!(
            "    <DataSet timestep=\"{}\" group=\"\" part=\"{}\"",
            e.time, e.part
        ));
        if let Some(n) = &e.name {
            s.push_str(&format!(" name=\"{}\"", xml_escape(n)));
        }
        s.push_str(&format!(" file=\"{}\"/>\n", xml_escape(&e.file)));
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    write_atomic(path, |w| {
        w.write_all(s.as_bytes()).map_err(|e| e.to_string())
    })
}

/// What [`export_case`] and [`export_case_mesh`] write.
#[derive(Clone, Debug)]
pub struct ExportOptions {
    /// Output directory (default `<case>/VTK`).
    pub out_dir: Option<PathBuf>,
    /// Write the patches too.
    pub patches: bool,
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
            latest_only: false,
            write: WriteOptions::default(),
        }
    }
}

/// Reads `internalField` of a volScalarField or volVectorField with `n_cells` cells: `uniform X` or
/// `nonuniform List<scalar|vector> N (...)`. Returns `None` for other classes.
// TEMPORARY: to be replaced by the field module's reader when it lands.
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

/// Exports a case: reads `constant/polyMesh` and writes what [`export_case_mesh`] writes.
pub fn export_case(case_dir: &Path, opts: &ExportOptions) -> FoamResult<Vec<PathBuf>> {
    let mesh = crate::mesh::read_polymesh(&case_dir.join("constant").join("polyMesh"))?;
    export_case_mesh(case_dir, &mesh, opts)
}

/// Exports a case with the given mesh: `VTK/<case>_<time>.vtu` with the volScalarField and
/// volVectorField internal fields of each time directory, `VTK/<case>_<time>/<patch>.vtp`, and the
/// collections `VTK/<case>.pvd` (internal mesh) and `VTK/<case>_boundary.pvd` (one part per patch).
/// Returns the files written. A case without time directories is written once at time 0, mesh only.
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
    let n_cells = mesh.n_cells();
    let mut written = Vec::new();
    let mut internal = Vec::new();
    let mut boundary = Vec::new();
    for (t, name) in &times {
        let mut fields = Vec::new();
        if !no_time {
            let dir = case_dir.join(name);
            let mut files: Vec<PathBuf> = fs::read_dir(&dir)
                .map_err(|e| FoamError::file(&dir, format!("cannot list: {e}")))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file())
                .collect();
            files.sort();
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
        }
        let base = format!("{case_name}_{name}");
        let vtu = out_dir.join(format!("{base}.vtu"));
        write_internal_with(&vtu, mesh, &fields, &opts.write)?;
        internal.push((*t, format!("{base}.vtu")));
        written.push(vtu);
        if opts.patches {
            for (i, p) in mesh.patches.iter().enumerate() {
                if p.size == 0 {
                    continue;
                }
                let rel = format!("{base}/{}.vtp", p.name);
                let path = out_dir.join(&rel);
                write_patch(&path, mesh, i, &[], &opts.write)?;
                boundary.push(PvdEntry {
                    time: *t,
                    part: i,
                    name: Some(p.name.clone()),
                    file: rel,
                });
                written.push(path);
            }
        }
    }
    let pvd = out_dir.join(format!("{case_name}.pvd"));
    write_pvd(&pvd, &internal)?;
    written.push(pvd);
    if opts.patches && !boundary.is_empty() {
        let pvd = out_dir.join(format!("{case_name}_boundary.pvd"));
        write_pvd_entries(&pvd, &boundary)?;
        written.push(pvd);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube as a single hex cell: 8 points, 6 boundary faces pointing out.
    fn cube() -> PolyMesh {
        let p = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
        let points = vec![
            p(0., 0., 0.),
            p(1., 0., 0.),
            p(1., 1., 0.),
            p(0., 1., 0.),
            p(0., 0., 1.),
            p(1., 0., 1.),
            p(1., 1., 1.),
            p(0., 1., 1.),
        ];
        let mut faces = CompactLists::new();
        for f in [
            [0, 3, 2, 1],
            [4, 5, 6, 7],
            [0, 1, 5, 4],
            [1, 2, 6, 5],
            [2, 3, 7, 6],
            [3, 0, 4, 7],
        ] {
            faces.push(&f);
        }
        PolyMesh {
            points,
            faces,
            owner: vec![0; 6],
            neighbour: vec![],
            patches: vec![],
        }
    }

    #[test]
    fn cycles() {
        let id = [0, 1, 2, 3];
        assert!(same_cycle_mapped(&[1, 2, 3], &[3, 1, 2], &id));
        assert!(!same_cycle_mapped(&[1, 2, 3], &[3, 2, 1], &id));
        assert!(!same_cycle_mapped(&[1, 2, 3], &[1, 2], &id));
        // Template (0 1 2) through order [7, 8, 9] is the cycle (7 8 9).
        assert!(same_cycle_mapped(&[9, 7, 8], &[0, 1, 2], &[7, 8, 9]));
    }

    #[test]
    fn split() {
        assert_eq!(split_polygon(&[0, 1, 2, 3]), vec![vec![0, 1, 2, 3]]);
        assert_eq!(
            split_polygon(&[0, 1, 2, 3, 4]),
            vec![vec![0, 1, 2, 3], vec![0, 3, 4]]
        );
        assert_eq!(
            split_polygon(&[0, 1, 2, 3, 4, 5]),
            vec![vec![0, 1, 2, 3], vec![0, 3, 4, 5]]
        );
        assert_eq!(
            split_polygon(&[0, 1, 2, 3, 4, 5, 6]),
            vec![vec![0, 1, 2, 3], vec![0, 3, 4, 5], vec![0, 5, 6]]
        );
    }

    #[test]
    fn split_face_avoids_collinear_fans() {
        // A unit square with an extra point in the middle of each of the edges y = 0 and y = 1:
        // 0 (0,0) 1 (0.5,0) 2 (1,0) 3 (1,1) 4 (0.5,1) 5 (0,1). Fanning from 0 gives the quad
        // (0 1 2 3) with the straight corner at 1; fanning from 1 gives (1 2 3 4) and (1 4 5 0),
        // two rectangles with no straight corner.
        let p: Vec<Vector3<f64>> = [(0., 0.), (0.5, 0.), (1., 0.), (1., 1.), (0.5, 1.), (0., 1.)]
            .iter()
            .map(|&(x, y)| Vector3::new(x, y, 0.0))
            .collect();
        assert_eq!(
            split_face(&p, &[0, 1, 2, 3, 4, 5]),
            vec![vec![1, 2, 3, 4], vec![1, 4, 5, 0]]
        );
    }

    #[test]
    fn cube_is_hex_in_vtk_order() {
        let m = cube();
        let faces: Vec<Vec<usize>> = (0..6).map(|f| outward_face(&m, f, 0)).collect();
        // Base is face 0 reversed, (0 1 2 3), whose normal +z points to the top (4 5 6 7).
        assert_eq!(recognise(&faces), CellShape::Hex([0, 1, 2, 3, 4, 5, 6, 7]));
    }

    #[test]
    fn inconsistent_faces_are_not_a_hex() {
        // One face pointing out and five pointing in: no VTK hex order fits, so it is a polyhedron.
        let m = cube();
        let mut faces: Vec<Vec<usize>> = (0..6)
            .map(|f| m.faces.get(f).iter().rev().copied().collect())
            .collect();
        faces[0] = m.faces.get(0).to_vec();
        assert_eq!(recognise(&faces), CellShape::Polyhedron);
    }

    #[test]
    fn tet_and_pyramid_and_wedge() {
        // Tet (0,0,0) (1,0,0) (0,1,0) (0,0,1), faces outward.
        let tet = vec![vec![0, 2, 1], vec![0, 1, 3], vec![1, 2, 3], vec![2, 0, 3]];
        assert_eq!(recognise(&tet), CellShape::Tet([0, 1, 2, 3]));
        let pyr = vec![
            vec![0, 3, 2, 1],
            vec![0, 1, 4],
            vec![1, 2, 4],
            vec![2, 3, 4],
            vec![3, 0, 4],
        ];
        assert_eq!(recognise(&pyr), CellShape::Pyramid([0, 1, 2, 3, 4]));
        let wedge = vec![
            vec![0, 1, 2],
            vec![3, 5, 4],
            vec![0, 3, 4, 1],
            vec![1, 4, 5, 2],
            vec![2, 5, 3, 0],
        ];
        assert_eq!(recognise(&wedge), CellShape::Wedge([0, 1, 2, 3, 4, 5]));
    }

    #[test]
    fn bad_face_label_is_an_error() {
        let mut m = cube();
        m.faces.data[0] = 99;
        let e = decompose(&m, &[Vector3::zeros()]).unwrap_err();
        assert!(e.message.contains("point 99"), "{}", e.message);
    }

    #[test]
    fn pvd_text() {
        let dir = std::env::temp_dir().join(format!("coarsefoam-pvd-{}", std::process::id()));
        let path = dir.join("a.pvd");
        write_pvd(&path, &[(0.0, "a_0.vtu".into()), (0.5, "a&b.vtu".into())]).unwrap();
        let s = fs::read_to_string(&path).unwrap();
        assert!(s.contains("<DataSet timestep=\"0\" group=\"\" part=\"0\" file=\"a_0.vtu\"/>"));
        assert!(s.contains("timestep=\"0.5\" group=\"\" part=\"0\" file=\"a&amp;b.vtu\"/>"));
        let _ = fs::remove_dir_all(&dir);
    }
}
