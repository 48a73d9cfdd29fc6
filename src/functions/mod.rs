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
pub mod output;
pub mod probes;
pub mod surface_field_value;
pub mod vol_field_value;

use std::path::Path;

use nalgebra::Vector3;

use crate::case::TimeDir;
use crate::field::{FvMesh, SurfaceField, VolField};
use crate::foam::write::{Format, WriteOptions, write_file};
use crate::foam::{self, Dict, FoamResult};
use crate::mesh::{Geometry, PolyMesh};

use controls::Controls;
pub use controls::Now;
pub use output::Style;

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

/// One entry of a `fields` list: a name, or (quoted) a regular expression.
#[derive(Clone, Debug, PartialEq)]
pub enum Selector {
    /// A field name.
    Name(String),
    /// A regular expression over the field names (anchored at both ends).
    Pattern(String),
}

/// The entries of list `key` of `dict` (`fields (p U "alpha.*");`).
pub fn read_selectors(dict: &Dict, key: &str) -> FoamResult<Vec<Selector>> {
    let e = dict.require(key)?;
    let bad = || {
        foam::FoamError::at(
            &e.pos,
            format!("{key}: expected a list of field names, such as `{key} (p U);`"),
        )
    };
    let items = match dict.stream(key)? {
        [foam::Item::List(l)] => l.items(),
        _ => return Err(bad()),
    };
    items
        .iter()
        .map(|it| match it {
            foam::Item::Word(w) => Ok(Selector::Name(w.clone())),
            foam::Item::Str(p) => Ok(Selector::Pattern(p.clone())),
            _ => Err(bad()),
        })
        .collect()
}

/// The field names `selectors` give: each name (available or not), the available names each
/// pattern matches; in the order given, each once.
pub fn select(selectors: &[Selector], available: &[String]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for s in selectors {
        match s {
            Selector::Name(w) => {
                if !out.contains(w) {
                    out.push(w.clone());
                }
            }
            Selector::Pattern(p) => {
                for n in available {
                    if crate::foam::value::pattern_matches(p, n) && !out.contains(n) {
                        out.push(n.clone());
                    }
                }
            }
        }
    }
    out
}
