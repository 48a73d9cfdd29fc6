//! controlDict's `functions`: the function objects v1912 runs after each time step, read once.
//!
//! coarsefoam runs `fieldAverage` ([`field_average`]), `probes` ([`probes`]),
//! `surfaceFieldValue` ([`surface_field_value`]), `volFieldValue` ([`vol_field_value`]) and
//! `fieldMinMax` ([`field_min_max`]) with
//! v1912's time controls ([`controls`]), writing where v1912 writes ([`output`]); every other type
//! (forces, surfaces, `#includeFunc` entries...) is named in a warning and skipped, which is also
//! what v1912 does with a function object it cannot load. A function object it can load but whose
//! dictionary is wrong stops v1912, and stops coarsefoam, before the first step.
//!
//! Each kind is one [`FunctionObject`] in its own file; [`construct`] is the one place that maps
//! a `type` to its constructor (adding a kind: see DESIGN.md).
//!
//! The run calls [`FunctionObjects::read`] (every dictionary checked), then, once the fields are
//! there, [`FunctionObjects::start`] (the output files opened); per step after the carrier is
//! solved: [`FunctionObjects::step`] (executions and writes, with v1912's log lines), then at the
//! steps it reports [`FunctionObjects::write_fields`] into the time directory being written (twice
//! in the default mode: the rounded files and their exact copy), then
//! [`FunctionObjects::finish_writes`]. At the run's write times [`FunctionObjects::write_state`]
//! writes `uniform/functionObjects/functionObjectProperties`, which a restart reads back (v1912
//! reads the same file).

pub mod controls;
pub mod field_average;
pub mod field_min_max;
pub mod object;
pub mod output;
pub mod probes;
pub mod selectors;
pub mod surface_field_value;
pub mod vol_field_value;

use crate::case::TimeDir;
use crate::field::FvMesh;
use crate::foam::write::{Format, WriteOptions, write_file};
use crate::foam::{self, Dict, FoamResult};

use controls::Controls;
pub use controls::Now;
pub use object::{Constructed, FieldSource, FunctionObject, Setup, Step};
pub use output::Style;
pub use selectors::{Selector, read_selectors, select};

/// The types coarsefoam runs.
pub const SUPPORTED: [&str; 5] = [
    "fieldAverage",
    "probes",
    "surfaceFieldValue",
    "volFieldValue",
    "fieldMinMax",
];

/// The constructor of function object `name` of type `type_name` (dictionary `dict`), `None` for a
/// type coarsefoam does not run. A new kind adds its line here and to [`SUPPORTED`].
fn construct(
    type_name: &str,
    name: &str,
    dict: &Dict,
    setup: &Setup,
) -> Option<FoamResult<Constructed>> {
    Some(match type_name {
        "fieldAverage" => field_average::FieldAverage::construct(name, dict, setup),
        "probes" => probes::Probes::construct(name, dict, setup),
        "surfaceFieldValue" => surface_field_value::SurfaceFieldValue::construct(name, dict, setup),
        "volFieldValue" => vol_field_value::VolFieldValue::construct(name, dict, setup),
        "fieldMinMax" => field_min_max::FieldMinMax::construct(name, dict, setup),
        _ => return None,
    })
}

/// A function object coarsefoam runs, behind its time controls.
#[derive(Debug)]
struct Object {
    /// Its name in `functions`.
    name: String,
    /// Its `type`.
    type_name: String,
    controls: Controls,
    model: Box<dyn FunctionObject>,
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
#[derive(Debug, Default)]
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
    /// Reads `functions` of controlDict `control` (none: an empty list): every object coarsefoam
    /// runs is constructed (its dictionary checked), every other entry listed in `skipped`.
    pub fn read(control: &Dict, setup: &Setup) -> FoamResult<FunctionObjects> {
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
            match construct(type_name, key, d, setup) {
                Some(made) => {
                    let controls = Controls::read(d, setup.adjustable)?;
                    let (model, log) = made?;
                    out.start_log.extend(log);
                    out.objects.push(Object {
                        name: key.to_string(),
                        type_name: type_name.to_string(),
                        controls,
                        model,
                        executed: None,
                        writes: false,
                    });
                }
                None => out.skipped.push(Skipped {
                    name: key.to_string(),
                    type_name: type_name.to_string(),
                }),
            }
        }
        Ok(out)
    }

    /// Before the first step, with the fields there: each object opens its files (v1912 does
    /// when it constructs them); log lines go to `start_log`.
    pub fn start(&mut self, fields: &dyn FieldSource) -> FoamResult<()> {
        for o in &mut self.objects {
            o.model.start(fields, &mut self.start_log)?;
        }
        Ok(())
    }

    /// True if the case has no function object coarsefoam runs.
    pub fn is_empty(&self) -> bool {
        self.objects.is_empty()
    }

    /// The warnings for the entries not run: one per entry, naming it.
    pub fn warnings(&self) -> Vec<String> {
        self.skipped
            .iter()
            .map(|s| {
                let what = if s.type_name.starts_with('#') {
                    format!("function object entry '{}'", s.type_name)
                } else {
                    format!("function object '{}' (type {})", s.name, s.type_name)
                };
                format!(
                    "{what} is not run by coarsefoam (it runs {}); skipped",
                    SUPPORTED.join(", ")
                )
            })
            .collect()
    }

    /// The scene's line: what is run and what is not (`None` without `functions`).
    pub fn describe(&self) -> Option<String> {
        if self.objects.is_empty() && self.skipped.is_empty() {
            return None;
        }
        let run: Vec<String> = self
            .objects
            .iter()
            .map(|o| format!("{} ({})", o.name, o.type_name))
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
                "not run by coarsefoam (it runs {}): {} - skipped",
                SUPPORTED.join(", "),
                skipped.join(", ")
            ));
        }
        Some(s)
    }

    /// The function objects' work after a step (v1912's `functionObjectList::execute`): each
    /// active object, in order, executes when its executeControl fires and writes when its
    /// writeControl fires (executing first if it has not this step). Log lines go to `log`.
    /// Returns true if an object writes fields into the step's time directory.
    pub fn step(
        &mut self,
        mesh: &FvMesh,
        fields: &dyn FieldSource,
        now: &Now,
        log: &mut Vec<String>,
    ) -> FoamResult<bool> {
        let mut any = false;
        let step = Step { mesh, fields, now };
        for o in &mut self.objects {
            o.writes = false;
            if !o.controls.active(now) {
                continue;
            }
            if o.controls.execute.fires(now) {
                o.model.execute(&step, log)?;
                o.executed = Some(now.index);
            }
            if o.controls.write.fires(now) {
                if o.executed != Some(now.index) {
                    o.model.execute(&step, log)?;
                    o.executed = Some(now.index);
                }
                o.model.write(&step, log)?;
                o.writes = true;
                any |= o.model.writes_fields();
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
            o.model.write_fields(mesh, td, location, opts)?;
        }
        Ok(())
    }

    /// After the step's writes: each writing object's `after_write` (`restartOnOutput`).
    pub fn finish_writes(&mut self, t: f64, fields: &dyn FieldSource, log: &mut Vec<String>) {
        for o in self.objects.iter_mut().filter(|o| o.writes) {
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
