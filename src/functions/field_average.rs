//! v1912's `fieldAverage` function object: running means and prime-squared means of the carrier's
//! cell fields, written beside them (`UMean`, `UPrime2Mean`, `pMean`, ...) and carried over a
//! restart through `uniform/functionObjects/functionObjectProperties`.
//!
//! | keyword | default | meaning |
//! |---|---|---|
//! | `fields` | required | `( U { mean on; prime2Mean on; base time; } p { ... } )` |
//! | `mean`, `prime2Mean` | required | per field |
//! | `base` | required | `time` (weights dt) or `iteration` (weights 1) |
//! | `window`, `windowType`, `windowName` | no window | `windowType none` or `approximate` (`exact` is refused: it keeps every step's field) |
//! | `restartOnRestart`, `restartOnOutput` | off | start again at a restart / after each write |
//! | `periodicRestart`, `restartPeriod` | off | start again every period (s) |
//! | `restartTime` | none | start again once at this time (s) |
//!
//! With `beta = dt / Dt` (`Dt` the total averaging time or iterations, `dt` the step or 1, and
//! `beta = dt / window` once `Dt - dt >= window` for an approximate window), each execution is
//! `prime2Mean += sqr(mean)`, `mean = (1 - beta) mean + beta field`,
//! `prime2Mean = (1 - beta) prime2Mean + beta sqr(field) - sqr(mean)`, on the cells and the patch
//! faces, in v1912's order of operations. The averaged fields' patches are `calculated`, constraint
//! patches (`empty`, `cyclic`, `symmetry`, `symmetryPlane`) keep their type.

use std::path::Path;

use nalgebra::Vector3;

use super::{Constructed, FieldSource, FunctionObject, Setup, Step};
use crate::field::{Bc, FieldValue, FvMesh, Square, SymmTensor, VolField};
use crate::foam::write::WriteOptions;
use crate::foam::{Dict, FoamError, FoamResult, Item, List};
use crate::linalg::fmt_log;

/// `base`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Base {
    Iteration,
    Time,
}

/// The averages of one field once it has been found: its mean and prime-squared mean.
#[derive(Clone, Debug)]
enum Averages {
    Scalar(VolField<f64>, Option<VolField<f64>>),
    Vector(VolField<Vector3<f64>>, Option<VolField<SymmTensor>>),
}

/// One entry of `fields`.
#[derive(Clone, Debug)]
struct Item_ {
    field: String,
    mean: bool,
    prime2_mean: bool,
    base: Base,
    /// An approximate window (s or iterations).
    window: Option<f64>,
    mean_name: String,
    prime2_mean_name: String,
    total_iter: u64,
    /// -1 until the averaging has started (v1912's marker).
    total_time: f64,
    averages: Option<Averages>,
    /// The averages read from the start directory (used by the first initialisation).
    from_start: Option<Averages>,
}

impl Item_ {
    fn dt(&self, step: f64) -> f64 {
        match self.base {
            Base::Time => step,
            Base::Iteration => 1.0,
        }
    }

    fn big_dt(&self) -> f64 {
        match self.base {
            Base::Time => self.total_time,
            Base::Iteration => self.total_iter as f64,
        }
    }

    /// The weight of the newest field.
    fn beta(&self, step: f64) -> f64 {
        let (dt, big) = (self.dt(step), self.big_dt());
        match self.window {
            Some(w) if big - dt >= w => dt / w,
            _ => dt / big,
        }
    }

    fn clear(&mut self, full: bool) {
        self.averages = None;
        if self.total_time < 0.0 || full {
            self.total_iter = 0;
            self.total_time = 0.0;
        }
    }
}

/// A `fieldAverage` function object.
#[derive(Clone, Debug)]
pub struct FieldAverage {
    name: String,
    items: Vec<Item_>,
    restart_on_restart: bool,
    restart_on_output: bool,
    /// `restartPeriod` (s) when `periodicRestart` is on.
    period: Option<f64>,
    period_index: i64,
    restart_time: f64,
    initialised: bool,
    /// The polyPatch type of each mesh patch (the averaged fields' constraint patches).
    kinds: Vec<String>,
    /// `(field, totalIter, totalTime, windowed)` as of the object's last write.
    snapshot: Option<Vec<(String, u64, f64, bool)>>,
}

/// v1912's `GREAT`, its "never" for a restart time.
const NEVER: f64 = crate::constants::GREAT;

impl FieldAverage {
    /// Reads function object `name`'s dictionary; `start_dir` is the start time's directory (its
    /// averaged fields and `uniform/functionObjects/functionObjectProperties` continue a
    /// restart), `t0` the start time (s). Returns the object and its start-up log lines.
    pub fn read(
        name: &str,
        dict: &Dict,
        mesh: &FvMesh,
        start_dir: &Path,
        t0: f64,
    ) -> FoamResult<(FieldAverage, Vec<String>)> {
        let mut log = vec![format!("fieldAverage {name}:")];
        let restart_on_restart = dict.switch_or("restartOnRestart", false)?;
        let restart_on_output = dict.switch_or("restartOnOutput", false)?;
        let mut items = read_items(dict)?;
        let mut period = None;
        let mut period_index = 1;
        if dict.switch_or("periodicRestart", false)? {
            let p = dict.scalar("restartPeriod")?;
            if p > 0.0 {
                while t0 > p * period_index as f64 {
                    period_index += 1;
                }
                log.push(format!(
                    "    Restart period {} - next restart at {}\n",
                    fmt_log(p),
                    fmt_log(p * period_index as f64)
                ));
                period = Some(p);
            } else {
                log.push(format!("    Restart period {} - ignored\n", fmt_log(p)));
            }
        }
        let mut restart_time = NEVER;
        if let Some(e) = dict.get("restartTime") {
            let t = dict.scalar("restartTime")?;
            if !t.is_finite() {
                return Err(FoamError::at(&e.pos, "restartTime: not a finite time"));
            }
            if t0 <= t {
                restart_time = t;
                log.push(format!("    Restart scheduled at time {}\n", fmt_log(t)));
            }
        }
        if restart_on_restart || restart_on_output {
            log.push(format!("    Starting averaging at time {}", fmt_log(t0)));
        } else {
            log.push("    Restarting averaging for fields:".into());
            let state = read_state(start_dir, name)?;
            for it in &mut items {
                match state
                    .as_ref()
                    .and_then(|d| d.opt_dict(&it.field).ok().flatten())
                {
                    Some(d) => {
                        it.total_iter = d.label("totalIter")?.max(0) as u64;
                        it.total_time = d.scalar("totalTime")?;
                        log.push(format!(
                            "        {}: iters = {} time = {}",
                            it.field,
                            it.total_iter,
                            fmt_log(it.total_time)
                        ));
                    }
                    None => log.push(format!(
                        "        {}: starting averaging at time {}",
                        it.field,
                        fmt_log(t0)
                    )),
                }
            }
        }
        log.push(String::new());
        if !restart_on_output {
            for it in &mut items {
                it.from_start = read_start_averages(it, mesh, start_dir)?;
            }
        }
        Ok((
            FieldAverage {
                name: name.to_string(),
                items,
                restart_on_restart,
                restart_on_output,
                period,
                period_index,
                restart_time,
                initialised: false,
                kinds: mesh.patches.iter().map(|p| p.kind.clone()).collect(),
                snapshot: None,
            },
            log,
        ))
    }

    /// The constructor [`super::construct`] calls.
    pub fn construct(name: &str, dict: &Dict, setup: &Setup) -> FoamResult<Constructed> {
        let (fa, log) = FieldAverage::read(name, dict, setup.mesh, setup.start_dir, setup.t0)?;
        Ok((Box::new(fa), log))
    }

    /// Creates the averaged fields from the current ones (or the start directory's), as v1912's
    /// `initialize` does at the first execution and after each restart.
    fn initialize(&mut self, fields: &dyn FieldSource, log: &mut Vec<String>) {
        for it in &mut self.items {
            it.clear(false);
        }
        log.push(format!("fieldAverage {}:", self.name));
        for it in &mut self.items {
            if !it.mean {
                continue;
            }
            let start = it.from_start.take();
            let kinds = &self.kinds;
            if let Some(u) = fields.vector(&it.field) {
                let start = match start {
                    Some(Averages::Vector(m, p)) => Some((m, p)),
                    _ => None,
                };
                let (m, p) = start_pair(u, start, it, kinds);
                it.averages = Some(Averages::Vector(m, p));
            } else if let Some(f) = fields.scalar(&it.field) {
                let start = match start {
                    Some(Averages::Scalar(m, p)) => Some((m, p)),
                    _ => None,
                };
                let (m, p) = start_pair(f, start, it, kinds);
                it.averages = Some(Averages::Scalar(m, p));
            }
        }
        for it in &self.items {
            if it.averages.is_some() {
                log.push(format!("    Reading/initialising field {}", it.mean_name));
            }
        }
        for it in &self.items {
            if it.averages.is_some() && it.prime2_mean {
                log.push(format!(
                    "    Reading/initialising field {}",
                    it.prime2_mean_name
                ));
            }
        }
        for it in &self.items {
            if it.mean && it.averages.is_none() {
                log.push(format!(
                    "--> warning: fieldAverage {}: field {} not found for averaging (coarsefoam \
                     averages the carrier's cell fields: its velocity, pressure, volume fraction and \
                     turbulence fields)",
                    self.name, it.field
                ));
            }
        }
        log.push(String::new());
        self.initialised = true;
    }

    fn restart(&mut self, t: f64, fields: &dyn FieldSource, log: &mut Vec<String>) {
        log.push(format!("    Restarting averaging at time {}\n", fmt_log(t)));
        for it in &mut self.items {
            it.clear(true);
            it.from_start = None;
        }
        self.initialize(fields, log);
    }

    /// v1912's `calcAverages`: one more step in every average.
    pub fn calc_averages(
        &mut self,
        fields: &dyn FieldSource,
        t: f64,
        dt: f64,
        log: &mut Vec<String>,
    ) -> FoamResult<()> {
        if !self.initialised {
            self.initialize(fields, log);
        }
        let mut restart = false;
        if let Some(p) = self.period
            && t > p * self.period_index as f64
        {
            restart = true;
            self.period_index += 1;
        }
        if t >= self.restart_time {
            restart = true;
            self.restart_time = NEVER;
        }
        if restart {
            self.restart(t, fields, log);
        }
        log.push(format!("fieldAverage {} write:", self.name));
        log.push("    Calculating averages".into());
        for it in &mut self.items {
            it.total_iter += 1;
            it.total_time += dt;
            let beta = it.beta(dt);
            match &mut it.averages {
                Some(Averages::Vector(mean, p2m)) => {
                    let u = fields
                        .vector(&it.field)
                        .ok_or_else(|| lost(&self.name, &it.field))?;
                    step(u, mean, p2m.as_mut(), beta);
                }
                Some(Averages::Scalar(mean, p2m)) => {
                    let s = fields
                        .scalar(&it.field)
                        .ok_or_else(|| lost(&self.name, &it.field))?;
                    step(s, mean, p2m.as_mut(), beta);
                }
                None => {}
            }
        }
        log.push(String::new());
        Ok(())
    }

    /// Keeps the state v1912 sets when the object writes (`writeAveragingProperties`), which
    /// the run's next write time puts in `functionObjectProperties`.
    pub fn snapshot(&mut self) {
        self.snapshot = Some(
            self.items
                .iter()
                .map(|it| {
                    (
                        it.field.clone(),
                        it.total_iter,
                        it.total_time,
                        it.window.is_some(),
                    )
                })
                .collect(),
        );
    }

    /// True if the object would start again on a restart (no state carried over).
    pub fn restarts_on_restart(&self) -> bool {
        self.restart_on_restart
    }
}

impl FunctionObject for FieldAverage {
    fn execute(&mut self, step: &Step, log: &mut Vec<String>) -> FoamResult<()> {
        self.calc_averages(step.fields, step.now.t, step.now.dt, log)
    }

    fn write(&mut self, _step: &Step, log: &mut Vec<String>) -> FoamResult<()> {
        self.snapshot();
        log.push("    Writing average fields".into());
        log.push(String::new());
        Ok(())
    }

    fn writes_fields(&self) -> bool {
        true
    }

    /// v1912's `write`: the averaged fields into time directory `td` (named `location`).
    fn write_fields(
        &self,
        mesh: &FvMesh,
        td: &crate::case::TimeDir,
        location: &str,
        opts: &WriteOptions,
    ) -> FoamResult<()> {
        for it in &self.items {
            match &it.averages {
                Some(Averages::Vector(m, p)) => {
                    m.write(mesh, &td.path(&m.name)?, location, opts)?;
                    if let Some(p) = p {
                        p.write(mesh, &td.path(&p.name)?, location, opts)?;
                    }
                }
                Some(Averages::Scalar(m, p)) => {
                    m.write(mesh, &td.path(&m.name)?, location, opts)?;
                    if let Some(p) = p {
                        p.write(mesh, &td.path(&p.name)?, location, opts)?;
                    }
                }
                None => {}
            }
        }
        Ok(())
    }

    /// This object's entry of `functionObjectProperties` (empty before its first write):
    /// `field { totalIter n; totalTime t; }` per averaged field, `t` at `precision` digits, and
    /// the (empty: an approximate window keeps no fields) window lists of a windowed field.
    fn state_text(&self, precision: usize) -> String {
        let Some(snap) = &self.snapshot else {
            return String::new();
        };
        let mut s = format!("{}\n{{\n", self.name);
        for (field, iter, time, windowed) in snap {
            let mut t = String::new();
            crate::foam::write::fmt_scalar(*time, precision, &mut t);
            s.push_str(&format!(
                "    {field}\n    {{\n        totalIter       {iter};\n        totalTime       {t};\n"
            ));
            if *windowed {
                s.push_str("        windowTimes     0 ( );\n        windowFieldNames 0 ( );\n");
            }
            s.push_str("    }\n");
        }
        s.push_str("}\n");
        s
    }

    /// After a write with `restartOnOutput`: the averaging starts again at the next execution.
    fn after_write(&mut self, t: f64, fields: &dyn FieldSource, log: &mut Vec<String>) {
        if self.restart_on_output {
            self.restart(t, fields, log);
        }
    }
}

/// The mean and prime-squared mean an averaging starts from: the start directory's where they
/// were read (`start`), else `1*f` and `sqr(f) - sqr(mean)` (v1912's `addMeanField` and
/// `addPrime2MeanField`, in that order).
#[allow(clippy::type_complexity)]
fn start_pair<T: Square>(
    f: &VolField<T>,
    start: Option<(VolField<T>, Option<VolField<T::Sq>>)>,
    it: &Item_,
    kinds: &[String],
) -> (VolField<T>, Option<VolField<T::Sq>>) {
    let (mean, p2m) = start.unwrap_or_else(|| (derived(f, &it.mean_name, kinds), None));
    let p2m = p2m.or_else(|| {
        it.prime2_mean
            .then(|| prime2_start(f, &mean, &it.prime2_mean_name, kinds))
    });
    (mean, p2m)
}

fn lost(name: &str, field: &str) -> FoamError {
    FoamError::msg(format!(
        "fieldAverage {name}: field {field} disappeared after the averaging started"
    ))
}

/// One execution of the averages of `f` (v1912's order of operations).
fn step<T: Square>(
    f: &VolField<T>,
    mean: &mut VolField<T>,
    p2m: Option<&mut VolField<T::Sq>>,
    beta: f64,
) {
    let mut p2m = p2m;
    if let Some(p) = p2m.as_deref_mut() {
        each(p, mean, |q, m| *q += m.sqr());
    }
    each(mean, f, |m, x| *m = *m * (1.0 - beta) + *x * beta);
    if let Some(p) = p2m {
        each2(p, f, mean, |q, x, m| {
            *q = *q * (1.0 - beta) + x.sqr() * beta - m.sqr()
        });
    }
}

/// `op(a_i, b_i)` over the cells and patch faces.
fn each<A: FieldValue, B: FieldValue>(
    a: &mut VolField<A>,
    b: &VolField<B>,
    op: impl Fn(&mut A, &B),
) {
    for (x, y) in a.internal.iter_mut().zip(&b.internal) {
        op(x, y);
    }
    for (pa, pb) in a.patches.iter_mut().zip(&b.patches) {
        for (x, y) in pa.value.iter_mut().zip(&pb.value) {
            op(x, y);
        }
    }
}

/// `op(a_i, b_i, c_i)` over the cells and patch faces.
fn each2<A: FieldValue, B: FieldValue>(
    a: &mut VolField<A>,
    b: &VolField<B>,
    c: &VolField<B>,
    op: impl Fn(&mut A, &B, &B),
) {
    for ((x, y), z) in a.internal.iter_mut().zip(&b.internal).zip(&c.internal) {
        op(x, y, z);
    }
    for ((pa, pb), pc) in a.patches.iter_mut().zip(&b.patches).zip(&c.patches) {
        for ((x, y), z) in pa.value.iter_mut().zip(&pb.value).zip(&pc.value) {
            op(x, y, z);
        }
    }
}

/// The patch condition of a field that field arithmetic derives (v1912's `calculated`, or the
/// constraint type of a constraint patch: `empty`, `cyclic`, `symmetry`, `symmetryPlane`), from
/// the polyPatch type `kind`.
fn derived_bc<S: FieldValue>(kind: &str) -> Bc<S> {
    match kind {
        "empty" => Bc::Empty,
        "cyclic" => Bc::Cyclic,
        "symmetry" => Bc::Symmetry,
        "symmetryPlane" => Bc::SymmetryPlane,
        _ => Bc::Calculated,
    }
}

/// `1*f` named `name` on patches of types `kinds`.
fn derived<T: FieldValue>(f: &VolField<T>, name: &str, kinds: &[String]) -> VolField<T> {
    VolField {
        name: name.to_string(),
        dims: f.dims.clone(),
        internal: f.internal.clone(),
        patches: f
            .patches
            .iter()
            .zip(kinds)
            .map(|(p, k)| crate::field::PatchField {
                bc: derived_bc(k),
                value: p.value.clone(),
            })
            .collect(),
    }
}

/// The dimensions of a square: exponents doubled, symbolic units written twice (`[m s^-1 m s^-1]`).
fn squared(d: &crate::foam::Dims) -> crate::foam::Dims {
    match d {
        crate::foam::Dims::Numeric(v) => {
            crate::foam::Dims::Numeric(v.iter().map(|x| 2.0 * x).collect())
        }
        crate::foam::Dims::Symbolic(s) => crate::foam::Dims::Symbolic(format!("{s} {s}")),
    }
}

/// `sqr(f) - sqr(mean)` named `name`, with the squared dimensions, on patches of types `kinds`.
fn prime2_start<T: Square>(
    f: &VolField<T>,
    mean: &VolField<T>,
    name: &str,
    kinds: &[String],
) -> VolField<T::Sq> {
    let sq = |a: &[T], b: &[T]| a.iter().zip(b).map(|(x, m)| x.sqr() - m.sqr()).collect();
    VolField {
        name: name.to_string(),
        dims: squared(&f.dims),
        internal: sq(&f.internal, &mean.internal),
        patches: f
            .patches
            .iter()
            .zip(&mean.patches)
            .zip(kinds)
            .map(|((p, m), k)| crate::field::PatchField {
                bc: derived_bc(k),
                value: sq(&p.value, &m.value),
            })
            .collect(),
    }
}

/// The entries of `fields`: a list of `name { ... }` pairs.
fn read_items(dict: &Dict) -> FoamResult<Vec<Item_>> {
    let e = dict.require("fields")?;
    let pos = e.pos.clone();
    let stream = dict.stream("fields")?;
    let bad = |why: &str| {
        FoamError::at(
            &pos,
            format!(
                "fields: {why}; expected a list such as `fields ( U {{ mean on; prime2Mean on; \
                 base time; }} );`"
            ),
        )
    };
    let [Item::List(List::Items(list))] = stream else {
        return Err(bad("not a list of field entries"));
    };
    let mut items = Vec::new();
    let mut it = list.iter();
    while let Some(first) = it.next() {
        let (Item::Word(field), Some(Item::Dict(d))) = (first, it.next()) else {
            return Err(bad("each entry is a field name followed by its dictionary"));
        };
        items.push(read_item(field, d)?);
    }
    Ok(items)
}

fn read_item(field: &str, d: &Dict) -> FoamResult<Item_> {
    let mean = d.switch("mean")?;
    let prime2_mean = d.switch("prime2Mean")?;
    let base = match d.word("base")? {
        "time" => Base::Time,
        "iteration" => Base::Iteration,
        other => {
            return Err(FoamError::at(
                &d.require("base")?.pos,
                format!("field {field}: base '{other}': accepted: iteration time"),
            ));
        }
    };
    if prime2_mean && !mean {
        return Err(FoamError::at(
            &d.require("prime2Mean")?.pos,
            format!(
                "field {field}: to calculate the prime-squared average, the mean average must \
                 also be selected (mean on)"
            ),
        ));
    }
    let w = d.scalar_or("window", -1.0)?;
    let mut window = None;
    let mut window_name = String::new();
    if w > 0.0 {
        let wt = d.require("windowType")?;
        match d.word("windowType")? {
            "none" => {}
            "approximate" => {
                if base == Base::Iteration && (w as i64) < 1 {
                    return Err(FoamError::at(
                        &d.require("window")?.pos,
                        format!("field {field}: window must be 1 or more for base type iteration"),
                    ));
                }
                window = Some(w);
                window_name = d.word_or("windowName", "")?.to_string();
            }
            "exact" => {
                return Err(FoamError::at(
                    &wt.pos,
                    format!(
                        "field {field}: windowType exact is not supported by coarsefoam (it keeps \
                         every step's field in the window); accepted: none approximate"
                    ),
                ));
            }
            other => {
                return Err(FoamError::at(
                    &wt.pos,
                    format!(
                        "field {field}: windowType '{other}': accepted: none approximate exact"
                    ),
                ));
            }
        }
    }
    let suffix = if window.is_some() && !window_name.is_empty() {
        format!("_{window_name}")
    } else {
        String::new()
    };
    Ok(Item_ {
        field: field.to_string(),
        mean,
        prime2_mean,
        base,
        window,
        mean_name: format!("{field}Mean{suffix}"),
        prime2_mean_name: format!("{field}Prime2Mean{suffix}"),
        total_iter: 0,
        total_time: -1.0,
        averages: None,
        from_start: None,
    })
}

/// Function object `name`'s entry of the start directory's functionObjectProperties, if any.
fn read_state(start_dir: &Path, name: &str) -> FoamResult<Option<Dict>> {
    let path = start_dir.join("uniform/functionObjects/functionObjectProperties");
    if !path.exists() && !path.with_extension("gz").exists() {
        return Ok(None);
    }
    let f = crate::foam::read_file(&path)?;
    Ok(f.body.opt_dict(name)?.cloned())
}

/// The averaged fields of `it` in the start directory, if its mean (and prime-squared mean) are
/// there: v1912 reads them (READ_IF_PRESENT) when the averaging starts.
fn read_start_averages(
    it: &Item_,
    mesh: &FvMesh,
    start_dir: &Path,
) -> FoamResult<Option<Averages>> {
    let mean_path = start_dir.join(&it.mean_name);
    if !mean_path.exists() && !mean_path.with_extension("gz").exists() {
        return Ok(None);
    }
    let p2m_path = start_dir.join(&it.prime2_mean_name);
    let has_p2m = it.prime2_mean && (p2m_path.exists() || p2m_path.with_extension("gz").exists());
    let f = crate::foam::read_file(&mean_path)?;
    let class = f
        .header
        .as_ref()
        .and_then(|h| h.word("class").ok())
        .unwrap_or_default()
        .to_string();
    Ok(Some(match class.as_str() {
        "volVectorField" => Averages::Vector(
            VolField::read(&mean_path, mesh)?,
            if has_p2m {
                Some(VolField::read(&p2m_path, mesh)?)
            } else {
                None
            },
        ),
        _ => Averages::Scalar(
            VolField::read(&mean_path, mesh)?,
            if has_p2m {
                Some(VolField::read(&p2m_path, mesh)?)
            } else {
                None
            },
        ),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One cell, no patches.
    fn cell(name: &str, x: f64) -> VolField<f64> {
        VolField {
            name: name.into(),
            dims: crate::foam::Dims::Numeric(vec![0.0, 2.0, -2.0, 0.0, 0.0, 0.0, 0.0]),
            internal: vec![x],
            patches: Vec::new(),
        }
    }

    /// The running averages with `base time` are the dt-weighted mean and variance of the
    /// samples (computed here directly, not by the recurrence); `iteration` weights them equally.
    #[test]
    fn running_means_are_the_weighted_mean_and_variance() {
        let samples = [(0.1, 2.0), (0.3, -1.0), (0.05, 4.0), (0.2, 0.5)];
        for base in [Base::Time, Base::Iteration] {
            let mut it = read_item(
                "p",
                &crate::foam::parse_str(
                    &format!(
                        "mean on; prime2Mean on; base {};",
                        if base == Base::Time {
                            "time"
                        } else {
                            "iteration"
                        }
                    ),
                    None,
                )
                .expect("parse")
                .body,
            )
            .expect("item");
            it.clear(false);
            let first = cell("p", samples[0].1);
            let mut mean = derived(&first, "pMean", &[]);
            let mut p2m = prime2_start(&first, &mean, "pPrime2Mean", &[]);
            let mut seen: Vec<(f64, f64)> = Vec::new();
            for &(dt, x) in &samples {
                it.total_iter += 1;
                it.total_time += dt;
                step(&cell("p", x), &mut mean, Some(&mut p2m), it.beta(dt));
                seen.push((if base == Base::Time { dt } else { 1.0 }, x));
                let w: f64 = seen.iter().map(|s| s.0).sum();
                let m = seen.iter().map(|s| s.0 * s.1).sum::<f64>() / w;
                let var = seen.iter().map(|s| s.0 * (s.1 - m).powi(2)).sum::<f64>() / w;
                assert!((mean.internal[0] - m).abs() < 1e-12, "{base:?} mean");
                assert!((p2m.internal[0] - var).abs() < 1e-12, "{base:?} variance");
            }
        }
    }

    #[test]
    fn bad_items_are_refused_with_what_is_accepted() {
        let item = |s: &str| {
            read_item("U", &crate::foam::parse_str(s, None).expect("parse").body)
                .expect_err("refused")
                .to_string()
        };
        assert!(item("mean on; prime2Mean on; base clock;").contains("accepted: iteration time"));
        assert!(item("mean off; prime2Mean on; base time;").contains("mean average must"));
        assert!(
            item(
                "mean on; prime2Mean on; base time; window 3; windowType exact; allowRestart yes;"
            )
            .contains("windowType exact is not supported")
        );
        assert!(
            item("mean on; prime2Mean off; base iteration; window 0.5; windowType approximate;")
                .contains("window must be 1 or more")
        );
        assert!(item("prime2Mean on; base time;").contains("mean"));
    }
}
