//! The time loop of every case: read the case, decide the scene, then step the carrier alone, the
//! cloud alone (frozen carrier) or both, writing time directories as controlDict says. One loop:
//! what differs between the three is in the models (`Flow`, `CloudRun`) and in the scene.

mod carrier;
mod cloud_run;
mod functions;
mod time_step;
mod write;

use std::path::{Path, PathBuf};

use crate::case::{Case, time_name};
use crate::cloud::motion::track::Tracker;
use crate::cloud::parcels::Parcels;
use crate::cloud::settings::CloudSettings;
use crate::compat::Mode;
use crate::foam::{FoamError, FoamResult};
use crate::functions::FunctionObjects;
use crate::mesh::{Geometry, PolyMesh, read_polymesh};
use crate::progress::Progress;
use crate::scene::{CarrierMode, Scene};
use cloud_run::{CloudRun, CloudStart};
use functions::CarrierFields;
use time_step::TimeStep;
use write::{Writer, read_uniform_time, write_uniform_time};

/// Options of `coarsefoam run`.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Integration mode (`--compat v1912` selects [`Mode::V1912`]).
    pub mode: Mode,
    /// The cloud's name (`-cloud`, default `kinematicCloud`).
    pub cloud: Option<String>,
    /// Print nothing but errors.
    pub quiet: bool,
    /// Leave out the per-step cloud summary (MPPICFoam's `Cloud: ...` block and the coarse-graining
    /// lines) and keep the time and solver lines (`--log-level brief`). Changes nothing but the log.
    pub brief: bool,
    /// Draw a progress bar on standard error when it is a terminal (the command line does; library
    /// callers need not).
    pub progress: bool,
    /// Re-sort the parcels by cell every this many steps (and before every write); 0 or 1: every
    /// step.
    pub sort_every: u64,
    /// Seed of the cloud's random stream (injection and stochastic isotropy; `--seed N`). 0, the
    /// default, is the stream v1912 gives a serial run; another seed draws an independent sample.
    pub seed: u32,
}

/// What a run did.
#[derive(Clone, Debug, Default)]
pub struct RunSummary {
    /// Time steps taken.
    pub steps: u64,
    /// Time directories written.
    pub written: Vec<PathBuf>,
    /// Parcels at the end.
    pub parcels: usize,
    /// Parcel-steps (parcels moved summed over steps).
    pub parcel_steps: u64,
    /// Wall-clock time spent moving parcels (s).
    pub move_seconds: f64,
    /// Wall-clock time spent sorting parcels by cell (s).
    pub sort_seconds: f64,
    /// Warnings about the input (also printed on standard error): see `preflight::warnings`.
    pub warnings: Vec<String>,
}

/// Runs a case. Prints the scene and a per-step log unless quiet.
pub fn run(case: &Path, opts: &RunOptions) -> FoamResult<RunSummary> {
    let progress = if opts.progress {
        Progress::new()
    } else {
        Progress::hidden()
    };
    // Log lines (through the bar, which a pipe or a log file never sees).
    let say = |s: &str| {
        if !opts.quiet {
            progress.println(s);
        }
    };
    let quirks = opts.mode.quirks();
    let the_case = Case::read(case)?;
    crate::preflight::check_static_mesh(case)?;
    let control = &the_case.control;
    // OpenFOAM prints its log numbers at writePrecision (IOstream::defaultPrecision).
    crate::linalg::set_log_precision(control.write_precision);
    let start = the_case.start;
    progress.begin(start, control.end_time);
    let (mesh, geom) = read_mesh(case)?;
    let cloud_name = opts.cloud.as_deref().unwrap_or("kinematicCloud");
    let settings = read_cloud(&the_case, cloud_name, &mesh)?;
    let mut warnings = settings.1;
    let settings = settings.0;
    // What a restart reads: the default mode's exact copy of a rounded time directory, if valid.
    let (start_dir, note) = crate::case::exact::start_dir(&the_case, &quirks)?;
    if let Some(n) = note {
        say(&n);
    }
    // Parcels: from the start time's lagrangian files, else empty.
    let parcels = Parcels::read(&start_dir, cloud_name)?;
    let min_cell = geom
        .cell_volumes
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .cbrt();
    let scene = Scene::decide(
        &the_case,
        settings.as_ref(),
        min_cell,
        parcels.d.iter().copied().fold(0.0, f64::max),
    )?;
    say(&format!("{scene}"));
    // The carrier alone (icoFoam/pimpleFoam cases, or a cloud-free DPMFoam case), the cloud in a
    // frozen or a solved carrier.
    let carrier_only = scene.carrier_solved() && settings.as_ref().is_none_or(|c| !c.active);
    let settings = match settings {
        Some(s) if !carrier_only => Some(s),
        None if !carrier_only => return Err(FoamError::msg("no cloud to move")),
        _ => None,
    };
    let fv = crate::field::FvMesh::try_new(&mesh, &geom)?;
    let mut function_objects = FunctionObjects::read(
        &control.dict,
        &crate::functions::Setup {
            mesh: &fv,
            poly: &mesh,
            geom: &geom,
            case_dir: case,
            start_dir: &start_dir,
            t0: start,
            adjustable: control.adjust_time_step,
            style: crate::functions::Style {
                precision: control.write_precision,
                time_format: control.time_format,
                time_precision: control.time_precision,
            },
        },
    )?;
    if let Some(line) = function_objects.describe() {
        say(&format!("    {line}\n"));
    }
    for w in function_objects.warnings() {
        eprintln!("coarsefoam: warning: {w}");
        warnings.push(w);
    }
    let mut flow = match &scene.carrier {
        CarrierMode::Solve(_) => Some(carrier::read_flow(
            &the_case,
            &start_dir,
            &fv,
            settings.is_some(),
            &quirks,
            &say,
        )?),
        CarrierMode::Frozen(_) => None,
    };
    if let (Some(f), true) = (flow.as_ref(), carrier_only) {
        f.log_start(&fv, control.delta_t, &mut |s: &str| say(s));
    }
    let mut time_step = TimeStep::new(&the_case, flow.as_ref(), &fv)?;
    // A restart continues from the exact time value and index v1912 keeps in uniform/time (the
    // directory name is rounded).
    let (mut t, mut index) = read_uniform_time(&start_dir, start)?;
    let first_index = index;
    let tracker = settings.as_ref().map(|_| Tracker::new(&mesh, &geom));
    let mut cloud = match (&settings, &tracker) {
        (Some(s), Some(tr)) => Some(CloudRun::new(
            &the_case,
            opts,
            s,
            &mesh,
            &geom,
            &fv,
            tr,
            &scene,
            CloudStart {
                dir: &start_dir,
                t,
                index,
                parcels,
            },
            flow.as_mut(),
            min_cell,
            &say,
        )?),
        _ => None,
    };
    if cloud.is_none() {
        say("\nStarting time loop\n");
    }
    function_objects.start(&CarrierFields(flow.as_ref()))?;
    if !function_objects.start_log.is_empty() {
        say(&function_objects.start_log.join("\n"));
    }
    let mut writer = Writer::new(case, control, &quirks);
    let mut write_index: i64 = 0;
    let clock = std::time::Instant::now();
    // OpenFOAM's Time::run: continue while t < endTime - dt/2.
    while t < control.end_time - 0.5 * time_step.dt {
        if let Some(f) = flow.as_ref().filter(|f| f.courant_before_time()) {
            // The Courant numbers of the start-of-step flux, before "Time = " (and before
            // adjustTimeStep changes the step).
            f.log_courant(&fv, time_step.dt, &mut |s: &str| say(s))
                .map_err(|e| FoamError::msg(format!("after t = {t}: {e}")))?;
        }
        let dt = time_step.next(control, flow.as_ref(), &fv, t - start, write_index, &say);
        t += dt;
        index += 1;
        let name = time_name(t, control.time_format, control.time_precision);
        // Time::operator++ decides the write before the step is solved.
        let write_now = control.write_now(index, t, start, dt, &mut write_index);
        let last = t >= control.end_time - 0.5 * dt;
        match cloud.as_mut() {
            Some(c) => c.step(
                &name,
                t,
                dt,
                index,
                write_now || last,
                flow.as_mut(),
                &fv,
                &say,
            )?,
            None => say(&format!("Time = {name}\n")),
        }
        if let Some(f) = flow.as_mut() {
            f.solve_step(&fv, dt, &mut |s: &str| say(s))
                .map_err(|e| FoamError::msg(format!("Time = {name}: {e}")))?;
        }
        // v1912's function objects run after the step (before its ExecutionTime line is
        // printed, their log lines after it).
        let mut fo_log = Vec::new();
        let fo_writes = !function_objects.is_empty()
            && function_objects.step(
                &fv,
                &CarrierFields(flow.as_ref()),
                &crate::functions::Now {
                    t,
                    dt,
                    index,
                    start,
                    end: control.end_time,
                    write_time: write_now || last,
                },
                &mut fo_log,
            )?;
        if write_now || last {
            if let Some(c) = cloud.as_mut() {
                c.cloud.fold_fates();
            }
            writer.write(&name, |dir, o| {
                match cloud.as_mut() {
                    Some(c) => c.write(dir, &name, o, flow.as_ref(), &fv)?,
                    None => {
                        if let Some(f) = flow.as_ref() {
                            f.write(&fv, dir, &name, o)?;
                        }
                    }
                }
                if fo_writes {
                    function_objects.write_fields(&fv, dir, &name, o)?;
                }
                function_objects.write_state(dir, &name, o)?;
                write_uniform_time(dir, &name, t, index, dt)
            })?;
        } else if fo_writes {
            // A function object writing between the run's write times (v1912 writes its fields
            // alone into the step's directory).
            let dir = crate::case::TimeDir::begin(case, &name)?;
            function_objects.write_fields(&fv, &dir, &name, &writer.opts)?;
            dir.commit()?;
        }
        if fo_writes {
            function_objects.finish_writes(t, &CarrierFields(flow.as_ref()), &mut fo_log);
        }
        if flow.is_some() {
            // OpenFOAM's line; ExecutionTime is its process CPU time, ours the elapsed time
            // since the loop started (with several threads CPU time would overstate the cost).
            let e = clock.elapsed().as_secs_f64();
            say(&format!(
                "ExecutionTime = {} s  ClockTime = {} s\n",
                crate::flow::execution_time(e),
                e.round() as u64
            ));
        }
        if !fo_log.is_empty() {
            say(&fo_log.join("\n"));
        }
        progress.step(t);
    }
    progress.finish();
    let mut summary = RunSummary {
        steps: index - first_index,
        written: writer.written,
        warnings,
        ..Default::default()
    };
    match cloud {
        Some(c) => {
            summary.parcels = c.cloud.parcels.len();
            summary.parcel_steps = c.parcel_steps;
            summary.move_seconds = c.move_seconds;
            summary.sort_seconds = c.sort_seconds;
            let esc = c.cloud.fates_written.removed() + c.cloud.fates.removed();
            say(&format!(
                "End: {} steps, {} parcels, {} escaped, {} parcel-steps",
                summary.steps, summary.parcels, esc, summary.parcel_steps
            ));
        }
        None => say("End\n"),
    }
    Ok(summary)
}

/// The case's mesh (`constant/polyMesh`) and its geometry, checked before the first step.
fn read_mesh(case: &Path) -> FoamResult<(PolyMesh, Geometry)> {
    let mesh_dir = case.join("constant/polyMesh");
    if !mesh_dir.join("owner").exists() && !mesh_dir.join("owner.gz").exists() {
        return Err(FoamError::file(
            &mesh_dir,
            "no mesh: run `coarsefoam mesh CASE` (or OpenFOAM's blockMesh) first",
        ));
    }
    let mesh = read_polymesh(&mesh_dir)?;
    let geom = Geometry::new(&mesh);
    crate::preflight::check_mesh(&mesh_dir, &mesh, &geom)?;
    Ok((mesh, geom))
}

/// The cloud's settings (`constant/<cloud>Properties`, if the case has one), checked against the
/// mesh, and the input's warnings (printed on standard error).
fn read_cloud(
    the_case: &Case,
    cloud_name: &str,
    mesh: &PolyMesh,
) -> FoamResult<(Option<CloudSettings>, Vec<String>)> {
    let props = the_case.constant(&format!("{cloud_name}Properties"));
    let settings = if props.exists() {
        Some(CloudSettings::read(the_case, cloud_name)?)
    } else {
        None
    };
    if let Some(s) = &settings {
        crate::preflight::check_cloud(&props, s, mesh)?;
    }
    let warnings =
        crate::preflight::warnings(&props, settings.as_ref(), &the_case.control, the_case.start);
    for w in &warnings {
        eprintln!("coarsefoam: warning: {w}");
    }
    Ok((settings, warnings))
}
