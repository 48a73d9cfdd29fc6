//! The case of a run, read once: its root, controlDict, start time, transport properties,
//! gravity, fvSchemes and fvSolution. The models take it (or the parsed dictionaries) instead of
//! re-reading files from a path; files a model names (positionsFile) resolve through it.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use crate::foam::{self, FoamResult};

use super::schemes::FvSchemes;
use super::solution::FvSolution;
use super::{Carrier, Control, list_times, time_name};

/// A case on disk, its files parsed once.
#[derive(Clone, Debug)]
pub struct Case {
    /// The case directory.
    pub root: PathBuf,
    /// `system/controlDict`.
    pub control: Control,
    /// The start time (s), from `startFrom`.
    pub start: f64,
    /// The start time's directory name as on disk (else as OpenFOAM would name it).
    pub start_name: String,
    /// `constant/transportProperties`.
    pub transport: Carrier,
    /// `constant/g` (m/s^2); zero when the file is absent.
    pub g: Vector3<f64>,
    /// `system/fvSchemes`, parsed once; an error (no file, bad syntax) is kept for the model that
    /// needs the file to raise (a cloud in a frozen carrier needs none).
    pub schemes: FoamResult<FvSchemes>,
    /// `system/fvSolution`, parsed once; an error is kept as for [`Case::schemes`].
    pub solution: FoamResult<FvSolution>,
}

impl Case {
    /// Reads controlDict, the start time, transportProperties and g of the case at `root`.
    pub fn read(root: &Path) -> FoamResult<Case> {
        let control = Control::read(root)?;
        let start = control.start_time(root)?;
        let start_name = list_times(root)?
            .into_iter()
            .find(|(t, _)| (t - start).abs() <= 1e-12 * start.abs().max(1.0))
            .map(|(_, n)| n)
            .unwrap_or_else(|| time_name(start, control.time_format, control.time_precision));
        let transport = Carrier::read(root)?;
        let g = read_g(root)?;
        Ok(Case {
            root: root.to_path_buf(),
            control,
            start,
            start_name,
            transport,
            g,
            schemes: FvSchemes::read(root),
            solution: FvSolution::read(root),
        })
    }

    /// The case's settings without its controlDict (one step of 1 s stands in), for models used
    /// outside a run (unit tests from in-memory settings, the tests' own loops): transportProperties
    /// (water without a phase name if the file is absent), g, fvSchemes and fvSolution (their
    /// errors kept, as [`Case::read`] keeps them).
    pub fn without_control(root: &Path) -> FoamResult<Case> {
        let text = "deltaT 1; endTime 1; writeInterval 1;";
        let control = Control::from_dict(foam::parse_str(text, None)?.body)?;
        let transport = if root.join("constant/transportProperties").exists() {
            Carrier::read(root)?
        } else {
            Carrier {
                phase: None,
                rho: 1e3,
                nu: 1e-6,
            }
        };
        Ok(Case {
            root: root.to_path_buf(),
            control,
            start: 0.0,
            start_name: "0".into(),
            transport,
            g: read_g(root)?,
            schemes: FvSchemes::read(root),
            solution: FvSolution::read(root),
        })
    }

    /// fvSchemes, or the error reading it gave.
    pub fn schemes(&self) -> FoamResult<&FvSchemes> {
        self.schemes.as_ref().map_err(Clone::clone)
    }

    /// fvSolution, or the error reading it gave.
    pub fn solution(&self) -> FoamResult<&FvSolution> {
        self.solution.as_ref().map_err(Clone::clone)
    }

    /// A file of `constant/` (a positionsFile, a properties file).
    pub fn constant(&self, name: &str) -> PathBuf {
        self.root.join("constant").join(name)
    }

    /// The start time's directory.
    pub fn start_dir(&self) -> PathBuf {
        self.root.join(&self.start_name)
    }
}

/// `constant/g` (or its `.gz`), if the case has it.
fn g_file(case: &Path) -> Option<PathBuf> {
    let path = case.join("constant/g");
    (path.exists() || path.with_extension("gz").exists()).then_some(path)
}

/// An error unless `constant/g` exists: a case with a cloud needs it (MPPICFoam stops too:
/// `cannot find file "<case>/constant/g"`); the carrier alone reads it as zero when absent.
pub fn require_g(case: &Path) -> FoamResult<()> {
    match g_file(case) {
        Some(_) => Ok(()),
        None => Err(foam::FoamError::file(
            &case.join("constant/g"),
            "cannot find file: a case with a cloud needs gravity, a uniformDimensionedVectorField \
             with `dimensions [0 1 -2 0 0 0 0]; value (0 -9.81 0);` (`value (0 0 0)` for none)",
        )),
    }
}

/// `constant/g` (m/s^2); zero when the file is absent.
pub fn read_g(case: &Path) -> FoamResult<Vector3<f64>> {
    let Some(path) = g_file(case) else {
        return Ok(Vector3::zeros());
    };
    let f = foam::read_file(&path)?;
    let v = f.body.vector("value")?;
    Ok(Vector3::new(v[0], v[1], v[2]))
}
