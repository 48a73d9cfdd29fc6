//! A Lagrangian cloud of a time directory as VTK poly data: one vertex per parcel at its position
//! (from the barycentric `coordinates` file on the mesh's tets, as OpenFOAM's reader places it), with
//! the parcel fields the file has as point data.

use std::path::{Path, PathBuf};

use crate::cloud::motion::track::Tracker;
use crate::cloud::parcels::Parcels;
use crate::foam::{FoamError, FoamResult};

use super::WriteOptions;
use super::xml::{self, Array, Piece, Topology};

/// The clouds of a time directory: the names of the folders of `<time>/lagrangian/`, sorted.
pub fn cloud_names(time_dir: &Path) -> FoamResult<Vec<String>> {
    let dir = time_dir.join("lagrangian");
    if !dir.is_dir() {
        return Ok(Vec::new());
    }
    let rd =
        std::fs::read_dir(&dir).map_err(|e| FoamError::file(&dir, format!("cannot list: {e}")))?;
    let mut names: Vec<String> = rd
        .filter_map(Result::ok)
        .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with('.'))
        .collect();
    names.sort();
    Ok(names)
}

/// Writes cloud `name` of `time_dir` as a `.vtp` file of vertices at `path`; a time without the
/// cloud's files gives an empty data set. Returns the number of parcels written.
pub fn write_cloud(
    path: &Path,
    tracker: &Tracker,
    time_dir: &Path,
    name: &str,
    opts: &WriteOptions,
) -> FoamResult<usize> {
    let level = opts.compression;
    let p = Parcels::read(time_dir, name)?;
    let coords_file: PathBuf = time_dir.join("lagrangian").join(name).join("coordinates");
    let n = p.coords.len();
    let points = Array::f64s(
        "Points",
        3,
        &tracker
            .parcel_positions(&p, &coords_file)?
            .iter()
            .flat_map(|x| [x.x, x.y, x.z])
            .collect::<Vec<f64>>(),
        level,
    )?;
    let ids: Vec<u64> = (0..n as u64).collect();
    let ends: Vec<u64> = (1..=n as u64).collect();
    let connectivity = Array::u64s("connectivity", &ids, level)?;
    let offsets = Array::u64s("offsets", &ends, level)?;
    let vec3 = |v: &[nalgebra::Vector3<f64>]| -> Vec<f64> {
        v.iter().flat_map(|u| [u.x, u.y, u.z]).collect()
    };
    let data = [
        Array::f64s("U", 3, &vec3(&p.u), level)?,
        Array::f64s("d", 1, &p.d, level)?,
        Array::f64s("nParticle", 1, &p.n_particle, level)?,
        Array::f64s("rho", 1, &p.rho, level)?,
        Array::f64s("age", 1, &p.age, level)?,
        Array::i64s("origId", &p.orig_id, level)?,
        Array::i64s("origProcId", &p.orig_proc, level)?,
        Array::i64s("typeId", &p.type_id, level)?,
    ];
    let piece = Piece {
        n_points: n,
        n_cells: n,
        points: &points,
        topology: Topology::Verts {
            connectivity: &connectivity,
            offsets: &offsets,
        },
        point_data: data.iter().collect(),
        cell_data: Vec::new(),
    };
    xml::write_piece(path, &piece, opts.encoding)?;
    Ok(n)
}
