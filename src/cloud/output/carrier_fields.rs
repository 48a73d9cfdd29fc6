//! The carrier-side fields MPPICFoam v1912 writes for a coupled cloud besides U, p and phi:
//! `alpha.<phase>`, `rho.<phase>`, `mu.<phase>` (volScalarFields with calculated patches, constraint
//! patches keeping their type), `<cloud>:UTrans` and `<cloud>:UCoeff` (internal fields, no
//! patches) and `uniform/cumulativeContErr`.

use nalgebra::Vector3;

use crate::case::TimeDir;
use crate::field::{Bc, FieldValue, FvMesh, VolField, field_items};
use crate::foam::write::{WriteOptions, write_file};
use crate::foam::{self, Dims, Entry, FoamFile, FoamResult, Item, Key, Value};

use crate::cloud::carrier::coupling::Sources;

/// The patch condition v1912 gives a derived carrier field on a patch of type `kind`.
fn bc_for<T: FieldValue>(kind: &str) -> Bc<T> {
    match kind {
        "empty" => Bc::Empty,
        "symmetry" => Bc::Symmetry,
        "symmetryPlane" => Bc::SymmetryPlane,
        "cyclic" => Bc::Cyclic,
        _ => Bc::Calculated,
    }
}

/// A scalar cell field with v1912's derived-field patches, the patch values taken from the
/// adjacent cells (theta's extrapolated patches; rho and mu are uniform).
pub fn derived_scalar(mesh: &FvMesh, name: &str, dims: [f64; 7], cells: &[f64]) -> VolField<f64> {
    let bcs = mesh.patches.iter().map(|p| bc_for(&p.kind)).collect();
    let mut f = VolField::uniform(mesh, name, Dims::Numeric(dims.to_vec()), 0.0, bcs);
    f.internal.copy_from_slice(cells);
    for (pf, p) in f.patches.iter_mut().zip(&mesh.patches) {
        for (v, c) in pf.value.iter_mut().zip(&p.face_cells) {
            *v = cells[*c as usize];
        }
    }
    f.correct_boundary_conditions(mesh);
    f
}

fn entry(key: &str, items: Vec<Item>) -> Entry {
    Entry {
        key: Key::Word(key.to_string()),
        value: Value::Stream(items),
        pos: Default::default(),
    }
}

/// Writes an internal (patch-free) field `object` of class `class` with `values`.
fn write_internal<T: FieldValue>(
    td: &TimeDir,
    time_name: &str,
    object: &str,
    class: &str,
    dims: [f64; 7],
    values: &[T],
    opts: &WriteOptions,
) -> FoamResult<()> {
    let mut f = FoamFile::new(class, object, Some(time_name));
    f.body.entries.push(entry(
        "dimensions",
        vec![Item::Dims(Dims::Numeric(dims.to_vec()))],
    ));
    f.body.entries.push(entry("value", field_items(values)));
    write_file(&td.path(object)?, &f, opts)?;
    Ok(())
}

/// Writes `<cloud>:UTrans` (kg m/s) and `<cloud>:UCoeff` (kg).
pub fn write_sources(
    td: &TimeDir,
    time_name: &str,
    cloud: &str,
    sources: &Sources,
    opts: &WriteOptions,
) -> FoamResult<()> {
    write_internal::<Vector3<f64>>(
        td,
        time_name,
        &format!("{cloud}:UTrans"),
        "volVectorField::Internal",
        [1.0, 1.0, -1.0, 0.0, 0.0, 0.0, 0.0],
        &sources.u_trans,
        opts,
    )?;
    write_internal::<f64>(
        td,
        time_name,
        &format!("{cloud}:UCoeff"),
        "volScalarField::Internal",
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        &sources.u_coeff,
        opts,
    )
}

/// Writes `uniform/cumulativeContErr` (ASCII, as v1912).
pub fn write_cumulative_cont_err(td: &TimeDir, time_name: &str, value: f64) -> FoamResult<()> {
    let mut f = FoamFile::new(
        "uniformDimensionedScalarField",
        "cumulativeContErr",
        Some(&format!("{time_name}/uniform")),
    );
    f.body.entries.push(entry(
        "dimensions",
        vec![Item::Dims(Dims::Numeric(vec![0.0; 7]))],
    ));
    f.body
        .entries
        .push(entry("value", vec![Item::Scalar(value)]));
    let ascii = WriteOptions {
        format: foam::write::Format::Ascii,
        precision: 17,
        compress: false,
    };
    write_file(&td.path("uniform/cumulativeContErr")?, &f, &ascii)?;
    Ok(())
}

/// Reads `<time_dir>/uniform/cumulativeContErr` (the cumulative continuity error, dimensionless),
/// `None` when the file is absent (a start from the initial conditions), as v1912 reads it when
/// a run continues from a written time.
pub fn read_cumulative_cont_err(time_dir: &std::path::Path) -> FoamResult<Option<f64>> {
    let path = time_dir.join("uniform").join("cumulativeContErr");
    if !path.is_file() {
        return Ok(None);
    }
    let f = foam::read_file(&path)?;
    Ok(Some(f.body.scalar("value")?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cumulative_cont_err_reads_back_or_is_absent() {
        let dir = std::env::temp_dir().join(format!("coarsefoam-ccerr-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(read_cumulative_cont_err(&dir).ok(), Some(None));
        std::fs::create_dir_all(dir.join("uniform")).ok();
        let text = "FoamFile\n{\n    version 2.0;\n    format ascii;\n    class \
                    uniformDimensionedScalarField;\n    location \"0.1/uniform\";\n    object \
                    cumulativeContErr;\n}\ndimensions [0 0 0 0 0 0 0];\nvalue -1.2345678901234567e-19;\n";
        std::fs::write(dir.join("uniform/cumulativeContErr"), text).ok();
        let got = read_cumulative_cont_err(&dir).ok().flatten();
        assert_eq!(got, Some(-1.2345678901234567e-19));
        std::fs::write(
            dir.join("uniform/cumulativeContErr"),
            "dimensions [0 0 0 0 0 0 0];\n",
        )
        .ok();
        assert!(read_cumulative_cont_err(&dir).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
