//! What every function object implements (`FunctionObject`) and what it is given: the set-up before
//! the first step (`Setup`), each step (`Step`) and the carrier's fields (`FieldSource`).

use std::path::Path;

use nalgebra::Vector3;

use super::controls::Now;
use super::output::Style;
use crate::case::TimeDir;
use crate::field::{FvMesh, SurfaceField, VolField};
use crate::foam::FoamResult;
use crate::foam::write::WriteOptions;
use crate::mesh::{Geometry, PolyMesh};

/// The fields a function object can read, by object name (`U`, `p`, `U.air`, `phi`, `k` ...).
pub trait FieldSource {
    /// A cell field of scalars.
    fn scalar(&self, name: &str) -> Option<&VolField<f64>>;
    /// A cell field of vectors.
    fn vector(&self, name: &str) -> Option<&VolField<Vector3<f64>>>;
    /// A face field of scalars (the face flux `phi`).
    fn surface(&self, _name: &str) -> Option<&SurfaceField> {
        None
    }
    /// The names of every field it has (for the regular expressions of `fields`).
    fn names(&self) -> Vec<String> {
        Vec::new()
    }
}

/// What a function object is constructed with: the mesh, the case and the run's write style.
pub struct Setup<'a> {
    /// The discretisation's mesh.
    pub mesh: &'a FvMesh,
    /// The mesh as read (faces, cells).
    pub poly: &'a PolyMesh,
    /// Its geometry (cell location).
    pub geom: &'a Geometry,
    /// The case directory (`postProcessing/` goes there).
    pub case_dir: &'a Path,
    /// The start time's directory (what a restart continues from).
    pub start_dir: &'a Path,
    /// The start time (s).
    pub t0: f64,
    /// controlDict's `adjustTimeStep`.
    pub adjustable: bool,
    /// controlDict's `writePrecision`, `timeFormat`, `timePrecision`.
    pub style: Style,
}

impl Setup<'_> {
    /// The name of the start time (the directory under `postProcessing/<name>/`).
    pub fn start_name(&self) -> String {
        self.style.time_name(self.t0)
    }
}

/// What a function object sees when it executes or writes: the mesh, the fields, the time.
pub struct Step<'a> {
    /// The discretisation's mesh.
    pub mesh: &'a FvMesh,
    /// The carrier's fields.
    pub fields: &'a dyn FieldSource,
    /// The time after the step.
    pub now: &'a Now,
}

/// One kind of function object (v1912's `functionObject` behind its `timeControl`): the list
/// calls `execute` when its executeControl fires and `write` when its writeControl fires (an
/// execution first if there was none this step).
pub trait FunctionObject: std::fmt::Debug {
    /// Before the first step, with the fields there: opens its output files (v1912 does at
    /// construction). Log lines go to `log`.
    fn start(&mut self, _fields: &dyn FieldSource, _log: &mut Vec<String>) -> FoamResult<()> {
        Ok(())
    }
    /// v1912's `execute`.
    fn execute(&mut self, _step: &Step, _log: &mut Vec<String>) -> FoamResult<()> {
        Ok(())
    }
    /// v1912's `write`: rows of its files, or (for fields written into the time directory) the
    /// state those fields are written with.
    fn write(&mut self, step: &Step, log: &mut Vec<String>) -> FoamResult<()>;
    /// True if its writes put fields into the time directory (a write between the run's write
    /// times then makes a time directory of its own).
    fn writes_fields(&self) -> bool {
        false
    }
    /// The fields it writes into time directory `td` (named `location`).
    fn write_fields(
        &self,
        _mesh: &FvMesh,
        _td: &TimeDir,
        _location: &str,
        _opts: &WriteOptions,
    ) -> FoamResult<()> {
        Ok(())
    }
    /// After the step's writes (fieldAverage's `restartOnOutput`).
    fn after_write(&mut self, _t: f64, _fields: &dyn FieldSource, _log: &mut Vec<String>) {}
    /// Its entry of `functionObjectProperties` (empty: none), numbers at `precision` digits.
    fn state_text(&self, _precision: usize) -> String {
        String::new()
    }
}

/// A constructed function object and its construction log lines.
pub type Constructed = (Box<dyn FunctionObject>, Vec<String>);
