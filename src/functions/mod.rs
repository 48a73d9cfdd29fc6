//! controlDict's `functions`: the function objects v1912 runs after each time step, read once.
//!
//! coarsefoam runs `fieldAverage` ([`field_average`]) with v1912's time controls ([`controls`]);
//! every other type (probes, forces, surfaces, `#includeFunc` entries...) is listed in the log as
//! not run, which is also what v1912 does with a function object it cannot load: it warns and
//! goes on. A function object it can load but whose dictionary is wrong stops v1912, and stops
//! coarsefoam, before the first step.
//!
//! The run calls, per step after the carrier is solved: [`FunctionObjects::step`] (executions,
//! with v1912's log lines), then at the steps it reports [`FunctionObjects::write_fields`] into the
//! time directory being written (twice in the default mode: the rounded files and their exact
//! copy), then [`FunctionObjects::finish_writes`]. At the run's write times
//! [`FunctionObjects::write_state`] writes `uniform/functionObjects/functionObjectProperties`,
//! which a restart reads back (v1912 reads the same file).

pub mod controls;
pub mod field_average;

use std::path::Path;

use nalgebra::Vector3;

use crate::case::TimeDir;
use crate::field::{FvMesh, VolField};
use crate::foam::write::{Format, WriteOptions, write_file};
use crate::foam::{self, Dict, FoamResult};

use controls::Controls;
pub use controls::Now;
use field_average::FieldAverage;

/// The fields a function object can read, by object name (`U`, `p`, `U.air`, `k` ...).
pub trait FieldSource {
    /// A cell field of scalars.
    fn scalar(&self, name: &str) -> Option<&VolField<f64>>;
    /// A cell field of vectors.
    fn vector(&self, name: &str) -> Option<&VolField<Vector3<f64>>>;
}

/// A function object coarsefoam runs.
#[derive(Clone, Debug)]
struct Object {
    controls: Controls,
    model: FieldAverage,
    /// The time index of its last execution.
    executed: Option<u64>,
    /// Set by `step` when the object writes this step.
    writes: bool,
}

/// A function object of the case that coarsefoam does not run.
#[derive(Clone, Debug)]
pub struct Skipped {
    /// Its name in `functions`.
    pub name: String,
    /// Its `type` (or the directive, `#includeFunc ...`).
    pub type_name: String,
}

/// The case's function objects.
#[derive(Clone, Debug, Default)]
pub struct FunctionObjects {
    objects: Vec<Object>,
    /// The entries not run.
    pub skipped: Vec<Skipped>,
    /// The lines v1912 prints when it constructs them (after "Starting time loop").
    pub start_log: Vec<String>,
    /// controlDict has `functions` (the state file is written at every write time then).
    has_functions: bool,
}

impl FunctionObjects {
    /// Reads `functions` of controlDict `control` (none: an empty list). `adjustable` is
    /// `adjustTimeStep`; `start_dir` the start time's directory (what a restart continues from),
    /// `t0` the start time (s).
    pub fn read(
        control: &Dict,
        adjustable: bool,
        mesh: &FvMesh,
        start_dir: &Path,
        t0: f64,
    ) -> FoamResult<FunctionObjects> {
        let mut out = FunctionObjects::default();
        let Some(functions) = control.opt_dict("functions")? else {
            return Ok(out);
        };
        out.has_functions = true;
        for e in &functions.entries {
            let key = e.key.as_str();
            let Some(d) = e.as_dict() else {
                if let Some(directive) = key.strip_prefix('#') {
                    let args = e
                        .stream()
                        .ok()
                        .and_then(|s| s.first().and_then(|i| i.as_word().map(str::to_string)))
                        .unwrap_or_default();
                    out.skipped.push(Skipped {
                        name: args.clone(),
                        type_name: format!("#{directive} {args}").trim().to_string(),
                    });
                }
                continue;
            };
            if !d.switch_or("enabled", true)? {
                continue;
            }
            let type_name = d.word("type")?;
            match type_name {
                "fieldAverage" => {
                    let controls = Controls::read(d, adjustable)?;
                    let (model, log) = FieldAverage::read(key, d, mesh, start_dir, t0)?;
                    out.start_log.extend(log);
                    out.objects.push(Object {
                        controls,
                        model,
                        executed: None,
                        writes: false,
                    });
                }
                other => out.skipped.push(Skipped {
                    name: key.to_string(),
                    type_name: other.to_string(),
                }),
            }
        }
        Ok(out)
    }

    /// True if the case has no function object coarsefoam runs.
    pub fn is_empty(&self) -> bool {
        self.objects.is_empty()
    }

    /// The scene's line: what is run and what is not (`None` without `functions`).
    pub fn describe(&self) -> Option<String> {
        if self.objects.is_empty() && self.skipped.is_empty() {
            return None;
        }
        let run: Vec<String> = self
            .objects
            .iter()
            .map(|o| format!("{} (fieldAverage)", o.model.name()))
            .collect();
        let skipped: Vec<String> = self
            .skipped
            .iter()
            .map(|s| {
                if s.type_name.starts_with('#') {
                    s.type_name.clone()
                } else {
                    format!("{} ({})", s.name, s.type_name)
                }
            })
            .collect();
        let mut s = String::from("function objects: ");
        if !run.is_empty() {
            s.push_str(&format!("run {}", run.join(", ")));
        }
        if !skipped.is_empty() {
            if !run.is_empty() {
                s.push_str("; ");
            }
            s.push_str(&format!(
                "not run by coarsefoam (it runs fieldAverage only): {} - skipped",
                skipped.join(", ")
            ));
        }
        Some(s)
    }

    /// The function objects' work after a step (v1912's `functionObjectList::execute`): each
    /// active object executes when its executeControl fires, and is marked to write when its
    /// writeControl fires (executing first if it has not this step). Log lines go to `log`.
    pub fn step(
        &mut self,
        fields: &dyn FieldSource,
        now: &Now,
        log: &mut Vec<String>,
    ) -> FoamResult<bool> {
        let mut any = false;
        for o in &mut self.objects {
            o.writes = false;
            if !o.controls.active(now) {
                continue;
            }
            if o.controls.execute.fires(now) {
                o.model.execute(fields, now.t, now.dt, log)?;
                o.executed = Some(now.index);
            }
            if o.controls.write.fires(now) {
                if o.executed != Some(now.index) {
                    o.model.execute(fields, now.t, now.dt, log)?;
                    o.executed = Some(now.index);
                }
                o.model.snapshot();
                o.writes = true;
                any = true;
            }
        }
        Ok(any)
    }

    /// The fields of the objects that write this step, into `td` (time directory `location`).
    pub fn write_fields(
        &self,
        mesh: &FvMesh,
        td: &TimeDir,
        location: &str,
        opts: &WriteOptions,
    ) -> FoamResult<()> {
        for o in self.objects.iter().filter(|o| o.writes) {
            o.model.write(mesh, td, location, opts)?;
        }
        Ok(())
    }

    /// After the step's writes: the log lines of the writes and each object's `restartOnOutput`.
    pub fn finish_writes(&mut self, t: f64, fields: &dyn FieldSource, log: &mut Vec<String>) {
        for o in self.objects.iter_mut().filter(|o| o.writes) {
            log.push("    Writing average fields".into());
            log.push(String::new());
            o.model.after_write(t, fields, log);
            o.writes = false;
        }
    }

    /// `uniform/functionObjects/functionObjectProperties` of a write time: each object's state
    /// as of its last write, in ASCII at 16 digits as v1912 writes it (in the exact copy,
    /// `opts.precision` 0, at round-trip precision). v1912 writes the file (empty) at every write
    /// time of every case; coarsefoam writes it for a case with `functions`.
    pub fn write_state(&self, td: &TimeDir, location: &str, opts: &WriteOptions) -> FoamResult<()> {
        if !self.has_functions {
            return Ok(());
        }
        let precision = if opts.precision == 0 { 0 } else { 16 };
        let text: String = self
            .objects
            .iter()
            .map(|o| o.model.state_text(precision))
            .collect();
        let mut f = foam::FoamFile::new(
            "dictionary",
            "functionObjectProperties",
            Some(&format!("{location}/uniform/functionObjects")),
        );
        f.body = foam::parse_str(&text, None)?.body;
        let o = WriteOptions {
            format: Format::Ascii,
            precision,
            compress: opts.compress,
        };
        write_file(
            &td.path("uniform/functionObjects/functionObjectProperties")?,
            &f,
            &o,
        )?;
        Ok(())
    }
}
