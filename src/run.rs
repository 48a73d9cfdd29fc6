//! The time loop: read the case, decide the scene, inject and move parcels, write time directories.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use crate::case::{Case, Control, TimeDir, time_name};
use crate::cloud::carrier::coupling::CarrierSource;
use crate::cloud::carrier::interpolation::{TetTris, VolPointInterpolation};
use crate::cloud::evolve::{CarrierField, CarrierState, ParcelForces};
use crate::cloud::injection::{InjectorState, Located, PatchTriangles, split_face};
use crate::cloud::motion::track::Tracker;
use crate::cloud::motion::{Fates, Motion};
use crate::cloud::output::carrier_fields::{
    derived_scalar, write_cumulative_cont_err, write_sources,
};
use crate::cloud::parcels::Parcels;
use crate::cloud::random::Rand48;
use crate::cloud::settings::{CloudSettings, Force, Interpolation};
use crate::cloud::state::{Cloud, Mppic};
use crate::compat::{Mode, Quirks};
use crate::foam::write::{Format, WriteOptions, write_file};
use crate::foam::{self, FoamError, FoamResult, Item, Value};
use crate::mesh::{Geometry, PolyMesh, read_polymesh};
use crate::progress::Progress;
use crate::scene::{Carrier, CarrierMode, Scene};

/// Options of `coarsefoam run`.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Integration mode (`--compat v1912` selects [`Mode::V1912`]).
    pub mode: Mode,
    /// The cloud's name (`-cloud`, default `kinematicCloud`).
    pub cloud: Option<String>,
    /// Print nothing but errors.
    pub quiet: bool,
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

/// The start time's field files, parsed once: `(object name, file)`. While the carrier is frozen they
/// are written unchanged into every time directory.
fn read_start_fields(start: &Path) -> FoamResult<Vec<(String, foam::FoamFile)>> {
    let Ok(rd) = std::fs::read_dir(start) else {
        return Ok(Vec::new());
    };
    let mut files: Vec<PathBuf> = rd
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|f| {
            let file_name = f
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let object = file_name
                .strip_suffix(".gz")
                .unwrap_or(&file_name)
                .to_string();
            Ok((object, foam::read_file(&f)?))
        })
        .collect()
}

/// Writes the frozen fields into a time directory with the header's location set to it.
fn write_fields(
    fields: &mut [(String, foam::FoamFile)],
    td: &TimeDir,
    name: &str,
    opts: &WriteOptions,
) -> FoamResult<()> {
    for (object, ff) in fields.iter_mut() {
        if let Some(h) = ff.header.as_mut() {
            let loc = Value::Stream(vec![Item::Str(name.to_string())]);
            if let Some(e) = h.get_exact_mut("location") {
                e.value = loc;
            } else {
                h.entries.insert(
                    h.entries.len().saturating_sub(1),
                    foam::Entry {
                        key: foam::Key::Word("location".into()),
                        value: loc,
                        pos: Default::default(),
                    },
                );
            }
        }
        write_file(&td.path(object)?, ff, opts)?;
    }
    Ok(())
}

fn write_uniform_time(td: &TimeDir, name: &str, t: f64, index: u64, dt: f64) -> FoamResult<()> {
    let text = format!(
        "value {t:e};\nname \"{name}\";\nindex {index};\ndeltaT {dt:e};\ndeltaT0 {dt:e};\n"
    );
    let mut f = foam::FoamFile::new("dictionary", "time", Some(&format!("{name}/uniform")));
    f.body = foam::parse_str(&text, None)?.body;
    let opts = WriteOptions {
        format: Format::Ascii,
        precision: 0,
        compress: false,
    };
    write_file(&td.path("uniform/time")?, &f, &opts)?;
    Ok(())
}

/// The time value (s) and time index of a start directory, from its `uniform/time` when present
/// (`value`, `index`), else `(start, 0)`.
fn read_uniform_time(start_dir: &Path, start: f64) -> FoamResult<(f64, u64)> {
    let path = start_dir.join("uniform/time");
    if !path.exists() {
        return Ok((start, 0));
    }
    let f = foam::read_file(&path)?;
    let value = f.body.scalar_or("value", start)?;
    let index = f.body.label_or("index", 0)?.max(0) as u64;
    // Only trust a value that names this directory (a hand-copied time directory may not).
    if (value - start).abs() > 1e-9 * start.abs().max(1e-300) {
        return Ok((start, 0));
    }
    Ok((value, index))
}

/// The carrier values the parcels read in this step (v1912 builds them when the step's tracking
/// data is made: the fields of the previous step): rho, U and mu by `schemes`, alpha_c, and DUcDt
/// = ddt(U) + U & grad(U) when `du_dt` names its scheme (`v1912`: ddt(U) is zero, as v1912
/// evaluates it).
#[allow(clippy::too_many_arguments)]
fn fill_carrier(
    cs: &mut CarrierState,
    flow: &crate::flow::Flow,
    fv: &crate::field::FvMesh,
    vpi: Option<&VolPointInterpolation>,
    schemes: [Interpolation; 3],
    du_dt: Option<Interpolation>,
    rho: f64,
    dt: f64,
    quirks: &Quirks,
) -> FoamResult<()> {
    let nc = fv.n_cells;
    let none = || FoamError::msg("cellPoint interpolation without point weights");
    let set_scalar =
        |f: &mut CarrierField<f64>, scheme: Interpolation, value: f64| -> FoamResult<()> {
            let cells = vec![value; nc];
            let patches: Vec<Vec<f64>> = fv.patches.iter().map(|p| vec![value; p.size]).collect();
            let pr: Vec<&[f64]> = patches.iter().map(|v| v.as_slice()).collect();
            match (scheme, vpi) {
                (Interpolation::CellPoint, Some(v)) => f.set(scheme, v, &cells, &pr),
                (Interpolation::CellPoint, None) => Err(none()),
                _ => {
                    *f = CarrierField::uniform(value, nc);
                    Ok(())
                }
            }
        };
    if cs.rho.cells.len() != nc {
        set_scalar(&mut cs.rho, schemes[0], rho)?;
        set_scalar(&mut cs.mu, schemes[2], rho * flow.nu)?;
    }
    let u = &flow.u;
    let up: Vec<&[Vector3<f64>]> = u.patches.iter().map(|p| p.value.as_slice()).collect();
    match (schemes[1], vpi) {
        (Interpolation::CellPoint, Some(v)) => cs.u.set(schemes[1], v, &u.internal, &up)?,
        (Interpolation::CellPoint, None) => return Err(none()),
        (s, _) => {
            cs.u.scheme = Some(s);
            cs.u.cells.clone_from(&u.internal);
        }
    }
    cs.alpha_c.clone_from(&flow.alpha.internal);
    if let Some(scheme) = du_dt {
        let (g, gb) = crate::fv::fvc::grad_vector(fv, u);
        let old = &flow.u_old().internal;
        let r = 1.0 / dt;
        let cells: Vec<Vector3<f64>> = (0..nc)
            .map(|c| {
                let uc = u.internal[c];
                let conv = g[c].transpose() * uc;
                if quirks.du_dt_without_ddt {
                    // v1912 evaluates ddt(Uc) after the time increment has moved Uc's old value
                    // up to the current one: it is zero.
                    Vector3::zeros() + conv
                } else {
                    (uc - old[c]) * r + conv
                }
            })
            .collect();
        // The expression's patch values: ddt of the patch values plus U_b & grad(U)_b.
        let old_p = &flow.u_old().patches;
        let patches: Vec<Vec<Vector3<f64>>> = u
            .patches
            .iter()
            .zip(&gb)
            .zip(old_p)
            .map(|((up, gp), op)| {
                up.value
                    .iter()
                    .zip(gp)
                    .zip(&op.value)
                    .map(|((ub, gbf), ob)| {
                        let conv = gbf.transpose() * ub;
                        if quirks.du_dt_without_ddt {
                            Vector3::zeros() + conv
                        } else {
                            (ub - ob) * r + conv
                        }
                    })
                    .collect()
            })
            .collect();
        let pr: Vec<&[Vector3<f64>]> = patches.iter().map(|v| v.as_slice()).collect();
        let f = cs.du_dt.get_or_insert_with(CarrierField::default);
        match (scheme, vpi) {
            (Interpolation::CellPoint, Some(v)) => f.set(scheme, v, &cells, &pr)?,
            (Interpolation::CellPoint, None) => return Err(none()),
            (s, _) => {
                f.scheme = Some(s);
                f.cells = cells;
            }
        }
    }
    Ok(())
}

/// Checks that the fields the forces name exist: a drag model's `alphac` must be the carrier's
/// volume fraction `alpha` (the only one a case has), a pressure-gradient or virtual-mass force's
/// `U` the carrier velocity. The error names the key's file and line.
fn check_force_fields(
    case: &Path,
    cloud: &str,
    settings: &CloudSettings,
    u_name: &str,
    alpha_name: &str,
    forced: bool,
) -> FoamResult<()> {
    if !forced {
        return Ok(());
    }
    let file = case.join("constant").join(format!("{cloud}Properties"));
    for f in &settings.forces {
        let (key, name, want) = match f {
            Force::Drag(d) => match d.alphac_field() {
                Some(a) => ("alphac", a, alpha_name),
                None => continue,
            },
            Force::PressureGradient { u } | Force::VirtualMass { u, .. } => {
                ("U", u.as_str(), u_name)
            }
            Force::Gravity => continue,
        };
        if name == want {
            continue;
        }
        let pf = foam::read_file(&file)?;
        let forces = pf.body.dict("subModels")?.dict("particleForces")?;
        let pos = forces
            .entries
            .iter()
            .filter_map(|e| e.as_dict())
            .find_map(|d| {
                d.get(key).filter(|e| {
                    e.stream()
                        .ok()
                        .and_then(|s| s.first().and_then(|i| i.as_word()))
                        == Some(name)
                })
            })
            .map_or_else(|| forces.pos.clone(), |e| e.pos.clone());
        return Err(FoamError::at(
            &pos,
            format!(
                "`{key} {name}`: the case has no field '{name}'; the carrier fields are '{alpha_name}' \
                 (volume fraction) and '{u_name}' (velocity)"
            ),
        ));
    }
    Ok(())
}

/// CoarseMP-PIC's smoothing of the cloud (per size class), where the scene found particles as
/// large as cells and the carrier is solved; none in `--compat v1912` (MPPICFoam has no
/// smoothing: it clips alpha_c at 1 - alphaMax). Says what it decided.
fn coarse_smoother(
    scene: &Scene,
    settings: &CloudSettings,
    fv: &crate::field::FvMesh,
    min_cell: f64,
    carrier_solved: bool,
    opts: &RunOptions,
    say: &dyn Fn(&str),
) -> FoamResult<Option<crate::coarse::SizeSmoother>> {
    if !scene.coarse_graining.needed() || !carrier_solved {
        return Ok(None);
    }
    if opts.mode.quirks().no_coarse_graining {
        say("Coarse graining: off in --compat v1912 (MPPICFoam clips alpha_c at 1 - alphaMax)");
        return Ok(None);
    }
    let every_size = settings.coarse.method == crate::coarse::Method::Diffusion;
    let fail = |e: crate::coarse::SmoothingError| {
        FoamError::msg(format!("{}Properties: coarseGraining: {e}", settings.name))
    };
    let s =
        crate::coarse::SizeSmoother::new(fv, &settings.coarse, scene.d_max, min_cell, every_size)
            .map_err(fail)?;
    for line in s.report(fv, scene.d_max, min_cell).map_err(fail)? {
        say(&line);
    }
    Ok(Some(s))
}

/// Runs a case. Prints the scene and a per-write log line unless quiet.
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
    let start_name = &the_case.start_name;
    let carrier = &the_case.transport;
    let g = the_case.g;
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
    let cloud_name = opts
        .cloud
        .clone()
        .unwrap_or_else(|| "kinematicCloud".into());
    let has_cloud = case
        .join("constant")
        .join(format!("{cloud_name}Properties"))
        .exists();
    let settings = if has_cloud {
        Some(CloudSettings::read(case, &cloud_name)?)
    } else {
        None
    };
    let props = case.join(format!("constant/{cloud_name}Properties"));
    if let Some(s) = &settings {
        crate::preflight::check_cloud(&props, s, &mesh)?;
    }
    let warnings = crate::preflight::warnings(&props, settings.as_ref(), control, start);
    for w in &warnings {
        eprintln!("coarsefoam: warning: {w}");
    }
    // Parcels: from the start time's lagrangian files, else empty.
    // What a restart reads: the default mode's exact copy of a rounded time directory, if valid.
    let start_dir = if quirks.restart_from_rounded {
        case.join(start_name)
    } else {
        let (dir, note) = crate::case::exact::restart_dir(&case.join(start_name))?;
        if let Some(n) = note {
            say(&n);
        }
        dir
    };
    let mut parcels = Parcels::read(&start_dir, &cloud_name)?;
    let start_d_max = parcels.d.iter().copied().fold(0.0, f64::max);
    let min_cell = geom
        .cell_volumes
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .cbrt();
    let scene = Scene::decide(
        case,
        start_name,
        control.application.as_deref(),
        carrier,
        settings.as_ref(),
        min_cell,
        start_d_max,
    )?;
    say(&format!("{scene}"));
    if scene.carrier_solved() && settings.as_ref().is_none_or(|c| !c.active) {
        // The carrier alone (icoFoam/pimpleFoam cases, or a cloud-free DPMFoam case).
        let fv = crate::field::FvMesh::try_new(&mesh, &geom)?;
        let mut log = |s: &str| say(s);
        let s = crate::flow::run(&the_case, &fv, &mut log, &write_uniform_time, &progress)?;
        progress.finish();
        return Ok(RunSummary {
            steps: s.steps,
            written: s.written,
            warnings,
            ..Default::default()
        });
    }
    let Some(settings) = settings else {
        return Err(FoamError::msg("no cloud to move"));
    };
    // The carrier solved with the cloud (MPPICFoam's loop), or frozen.
    let fv = crate::field::FvMesh::try_new(&mesh, &geom)?;
    let mut flow = match &scene.carrier {
        CarrierMode::Solve(_) => Some(solved_carrier(
            case, control, &fv, carrier, start, &start_dir, &quirks,
        )?),
        CarrierMode::Frozen(_) => None,
    };
    // A cloud needs gravity: MPPICFoam stops too (`cannot find file "<case>/constant/g"`).
    crate::case::require_g(case)?;
    let tracker = Tracker::new(&mesh, &geom);
    let motion = Motion::new(
        &tracker,
        &geom.cell_volumes,
        &settings,
        g,
        carrier.rho,
        opts.mode,
    )?;

    place_start_parcels(&tracker, &mut parcels, &start_dir, &cloud_name)?;
    let mut rng = Rand48::new(opts.seed);
    // v1912 finds the cell of the point as given, then (on a 2-D mesh) moves it onto the centre
    // plane before placing the parcel.
    let reduced = motion.reduced;
    let locate = |x: [f64; 3]| -> Option<Located> {
        let p = Vector3::new(x[0], x[1], x[2]);
        let mut b = tracker.locate(p, None)?;
        let pc = reduced.map_or(p, |r| r.constrain_to_centre(p));
        if pc != p {
            b = tracker.locate(pc, Some(b.cell))?;
        }
        Some(Located {
            x: [pc.x, pc.y, pc.z],
            coords: b.coords,
            cell: b.cell,
            tet_face: b.tet_face,
            tet_pt: b.tet_pt,
        })
    };
    // A restart continues from the exact time value and index v1912 keeps in uniform/time (the
    // directory name is rounded).
    let (mut t, mut index) = read_uniform_time(&start_dir, start)?;
    let first_index = index;
    let mut injectors = settings
        .injectors
        .iter()
        .map(|s| {
            InjectorState::new(s.clone(), t, &mut rng, &locate, &|name: &str| {
                patch_triangles(&mesh, &geom, name)
            })
        })
        .collect::<FoamResult<Vec<_>>>()?;
    let mut fates_written = Fates::new(mesh.patches.len());
    let wopts = control.write_options();
    let patch_names: Vec<String> = mesh.patches.iter().map(|p| p.name.clone()).collect();
    // A restart continues the injectors and fate counters from the start time's OutputProperties,
    // as v1912 does. v1912 restarts the cloud's random stream at its seed (0; here `--seed`); the
    // default mode continues the stream (and the injectors' delayed volumes) from coarsefoam's own
    // state file, so that a run of 2T equals T plus a restart for T.
    crate::cloud::output::properties::read_output_properties(
        &start_dir,
        &cloud_name,
        &mut injectors,
        &mut fates_written,
        &patch_names,
        &settings.interaction,
    )?;
    let mut passes_state = None;
    if !quirks.restart_reseeds
        && let Some(r) = crate::cloud::output::properties::read_state_file(
            &start_dir,
            &cloud_name,
            &mut injectors,
        )?
    {
        rng = r.rng;
        passes_state = Some(r.passes);
    }
    let mut start_fields = read_start_fields(&start_dir)?;
    let mppic = mppic_passes(
        case,
        &cloud_name,
        &settings,
        &mesh,
        &geom,
        &tracker,
        &fv,
        carrier,
        &parcels,
        g,
    )?;
    let n_dims = motion.reduced.map_or(3, |r| r.n_solved());
    let mut cloud = Cloud::new(
        &cloud_name,
        &settings,
        quirks,
        motion,
        parcels,
        injectors,
        rng,
        fates_written,
        mppic,
    );
    if let (Some(m), Some(ps)) = (cloud.mppic.as_mut(), passes_state) {
        m.passes.restore(ps).map_err(|e| {
            FoamError::msg(format!(
                "{}: {e}",
                start_dir
                    .join(format!(
                        "uniform/lagrangian/{cloud_name}/{}",
                        crate::cloud::output::properties::STATE_FILE
                    ))
                    .display()
            ))
        })?;
    }
    let dt = control.delta_t;
    let mut write_index: i64 = 0;
    let mut summary = RunSummary {
        warnings,
        ..Default::default()
    };
    let mut written_names: Vec<String> = Vec::new();
    let is_wall: Vec<bool> = mesh.patches.iter().map(|p| p.kind == "wall").collect();
    let info_ctx = crate::cloud::output::properties::InfoContext {
        cloud: &cloud_name,
        patch_names: &patch_names,
        is_wall: &is_wall,
        interaction: &settings.interaction,
        cell_volumes: &geom.cell_volumes,
        precision: control.write_precision,
    };
    let mut info_scratch = crate::cloud::output::properties::InfoScratch::default();

    // The scene's decisions (made once, with their reasons): the forces beyond gravity, or a
    // solved carrier, move the parcels through `cloud::evolve` with the carrier's values.
    let forced = scene.forced();
    let coupled = scene.coupled();
    let is_mppic = scene.is_mppic();
    let tris = TetTris::new(&mesh, tracker.base_points());
    let needs_du_dt = settings.forces.iter().any(|f| {
        matches!(
            f,
            Force::PressureGradient { .. } | Force::VirtualMass { .. }
        )
    });
    let u_name = carrier.field("U");
    let alpha_name = carrier.field("alpha");
    check_force_fields(case, &cloud_name, &settings, &u_name, &alpha_name, forced)?;
    let (schemes, vpi) = carrier_schemes(&settings, carrier, &mesh, &geom, forced, needs_du_dt)?;
    // Parsed with the settings; an error only matters to a coupled cloud.
    let source_terms = if coupled {
        Some(settings.source_terms.clone()?)
    } else {
        None
    };
    let alpha_min = match (&flow, settings.alpha_max) {
        (Some(_), Some(a)) => 1.0 - a,
        (Some(_), None) => {
            return Err(FoamError::file(
                &case
                    .join("constant")
                    .join(format!("{cloud_name}Properties")),
                "constantProperties.alphaMax is required when the carrier is solved with the cloud \
                 (MPPICFoam: alpha_c = max(1 - theta, 1 - alphaMax))",
            ));
        }
        (None, _) => 0.0,
    };
    let mut carrier_state = CarrierState::default();
    if flow.is_none() && forced {
        carrier_state = frozen_carrier(carrier, mesh.n_cells(), needs_du_dt);
    }
    let mut theta = vec![0.0; mesh.n_cells()];
    let mut alpha_c = vec![1.0; mesh.n_cells()];
    let mut carrier_src = CarrierSource::default();
    cloud.coarse = coarse_smoother(&scene, &settings, &fv, min_cell, flow.is_some(), opts, &say)?;
    if let Some(f) = flow.as_mut() {
        // createFields: alpha_c from the start cloud; it is the old value of the first step.
        let all: Vec<usize> = (0..cloud.parcels.len()).collect();
        cloud.volume_fraction(Some(&all), &geom.cell_volumes, &mut theta)?;
        alpha_from_theta(&theta, alpha_min, &mut alpha_c);
        f.set_alpha_c(&fv, &alpha_c);
        if !quirks.restart_from_rounded {
            f.read_restart_state(&start_dir)?;
        }
    }
    // Indices of the parcels of a manual injection at the start instant (the first step only).
    let mut start_bed: Vec<usize> = Vec::new();
    let t_start = t;
    let clock = std::time::Instant::now();
    // OpenFOAM's Time::run: continue while t < endTime - dt/2.
    while t < control.end_time - 0.5 * dt {
        if let Some(f) = flow.as_ref() {
            // MPPICFoam logs the Courant numbers of the start-of-step flux before "Time = ".
            let next = time_name(t + dt, control.time_format, control.time_precision);
            f.log_courant(&fv, dt, &mut |s: &str| say(s))
                .map_err(|e| FoamError::msg(format!("Time = {next}: {e}")))?;
        }
        t += dt;
        index += 1;
        // Inject, then move: injected parcels move for the part of the step after injection
        // (v1912: a full injection move, then again in the step's move).
        let name = time_name(t, control.time_format, control.time_precision);
        let mut log = format!(
            "Time = {name}\n\nEvolving {cloud_name}\n\nSolving {n_dims}-D cloud {cloud_name}\n"
        );
        let first_step = index == first_index + 1;
        let n_old = cloud.inject(t, first_step, t_start, &locate, &mut log, &mut start_bed);
        if let Some(f) = flow.as_mut()
            && !start_bed.is_empty()
            && !quirks.first_ddt_alpha_zero
        {
            // The default mode's first ddt(alpha_c) sees the parcels' motion, not the start bed
            // appearing: alpha_c's old value includes the bed where it is injected.
            start_bed.splice(0..0, 0..n_old);
            cloud.volume_fraction(Some(&start_bed), &geom.cell_volumes, &mut theta)?;
            alpha_from_theta(&theta, alpha_min, &mut alpha_c);
            f.set_alpha_c(&fv, &alpha_c);
        }
        let t_move = std::time::Instant::now();
        if let (Some(f), Some((rs, us, ms, ds))) = (flow.as_ref(), schemes) {
            fill_carrier(
                &mut carrier_state,
                f,
                &fv,
                vpi.as_ref(),
                [rs, us, ms],
                ds,
                carrier.rho,
                dt,
                &quirks,
            )?;
        }
        let pf = ParcelForces {
            forces: &settings.forces,
            integration: settings.integration,
            g,
            carrier: &carrier_state,
            coupled,
            coupled_forces: settings.coupled
                || !(quirks.one_way_mppic_loses_drag && is_mppic && index > first_index + 1),
            cell_value_source_correction: settings.cell_value_source_correction,
            rho_min: settings.rho_min,
            tris: &tris,
            cell_volumes: &geom.cell_volumes,
        };
        cloud.evolve(
            &name,
            dt,
            n_old,
            forced.then_some(&pf),
            source_terms.map_or(1.0, |s| s.relax),
            &fv,
            &mut log,
        )?;
        summary.move_seconds += t_move.elapsed().as_secs_f64();
        summary.parcel_steps += cloud.parcels.len() as u64;
        // Write control (Time::operator++ in v1912).
        let write_now = control.write_now(index, t, start, dt, &mut write_index);
        let last = t >= control.end_time - 0.5 * dt;
        if opts.sort_every <= 1 || index.is_multiple_of(opts.sort_every) || write_now || last {
            let t_sort = std::time::Instant::now();
            cloud.sort_by_cell();
            summary.sort_seconds += t_sort.elapsed().as_secs_f64();
        }
        cloud.total_fates();
        // v1912 sums the log's totals and theta over the parcels in origId order: sorted once here,
        // after this step's moves and the sort by cell.
        if !opts.quiet || flow.is_some() {
            cloud.order_by_id();
        }
        if !opts.quiet {
            log.push_str(&crate::cloud::output::properties::cloud_info(
                &info_ctx,
                &cloud.parcels,
                cloud.sum_order(),
                &cloud.injectors,
                &cloud.fate_totals,
                &mut info_scratch,
            ));
            say(&log);
        }
        if let Some(f) = flow.as_mut() {
            // DPMFoam after evolve: alpha_c from the cloud, the cloud's source split, PIMPLE.
            cloud.volume_fraction(None, &geom.cell_volumes, &mut theta)?;
            if let Some(c) = cloud.coarse.as_mut() {
                c.take_class_news().iter().for_each(|l| say(l));
                // The cloud summary above gives the PCM (unsmoothed) extreme, as MPPICFoam does; this
                // is what the fluid sees.
                let max = theta.iter().copied().fold(0.0, f64::max);
                say(&format!(
                    "Coarse graining: max cell volume fraction after smoothing = {}",
                    crate::linalg::fmt_log(max)
                ));
            }
            if let Some(a_max) = settings.alpha_max {
                // Before this step's fields exist: the last complete time directory stays the last.
                crate::cloud::mppic::nonphysical::check_bounds(
                    &theta,
                    a_max,
                    cloud.coarse.is_some(),
                    &geom.cell_centres,
                )
                .map_err(|e| FoamError::msg(format!("Time = {name}: {e}")))?;
                crate::cloud::mppic::nonphysical::check_overpacked(
                    &theta,
                    a_max,
                    &mesh.owner,
                    &mesh.neighbour,
                    &geom.cell_centres,
                )
                .map_err(|e| FoamError::msg(format!("Time = {name}: {e}")))?;
            }
            alpha_from_theta(&theta, alpha_min, &mut alpha_c);
            f.set_alpha_c(&fv, &alpha_c);
            cloud.smooth_sources(&fv.v)?;
            f.cloud_source = match source_terms {
                Some(st) => {
                    cloud.sources.carrier_source(
                        st.scheme,
                        &f.u.internal,
                        &fv.v,
                        dt,
                        carrier.rho,
                        &mut carrier_src,
                    );
                    Some(carrier_src.clone())
                }
                None => None,
            };
            let mut log = |s: &str| say(s);
            f.advance(&fv, dt, &mut log)
                .map_err(|e| FoamError::msg(format!("Time = {name}: {e}")))?;
            let e = clock.elapsed().as_secs_f64();
            say(&format!(
                "ExecutionTime = {} s  ClockTime = {} s\n",
                crate::flow::execution_time(e),
                e.round() as u64
            ));
        }
        if write_now || last {
            cloud.fold_fates();
            let td = TimeDir::begin(case, &name)?;
            // The rounded files, then (default mode, ASCII below round-trip precision) the same
            // files exactly, for a restart (case::exact).
            let copy = (!quirks.restart_from_rounded && crate::case::exact::needs_copy(&wopts))
                .then(|| crate::case::exact::copy_dir(&td));
            let exact_opts = crate::case::exact::copy_options(&wopts);
            let dirs =
                std::iter::once((&td, &wopts)).chain(copy.as_ref().map(|c| (c, &exact_opts)));
            for (dir, o) in dirs {
                match flow.as_ref() {
                    Some(f) => {
                        write_carrier(dir, &name, o, &fv, f, carrier, &alpha_c)?;
                        if !quirks.restart_from_rounded {
                            f.write_restart_state(dir, &name)?;
                        }
                        write_sources(dir, &name, &cloud_name, &cloud.sources, o)?;
                    }
                    None => write_fields(&mut start_fields, dir, &name, o)?,
                }
                write_uniform_time(dir, &name, t, index, dt)?;
                cloud.write(dir, &name, o)?;
            }
            if copy.is_some() {
                crate::case::exact::write_manifest(&td, &name)?;
            }
            let dir = td.commit()?;
            summary.written.push(dir);
            written_names.push(name.clone());
            if control.purge_write > 0 && written_names.len() > control.purge_write {
                let old = written_names.remove(0);
                let _ = std::fs::remove_dir_all(case.join(old));
            }
        }
        progress.step(t);
    }
    progress.finish();
    summary.steps = index - first_index;
    summary.parcels = cloud.parcels.len();
    let esc = cloud.fates_written.removed() + cloud.fates.removed();
    say(&format!(
        "End: {} steps, {} parcels, {} escaped, {} parcel-steps",
        summary.steps, summary.parcels, esc, summary.parcel_steps
    ));
    Ok(summary)
}

/// alpha_c = max(1 - theta, alpha_min) per cell (MPPICFoam's clip at 1 - alphaMax).
fn alpha_from_theta(theta: &[f64], alpha_min: f64, alpha_c: &mut [f64]) {
    for (a, t) in alpha_c.iter_mut().zip(theta) {
        *a = (1.0 - t).max(alpha_min);
    }
}

/// A frozen carrier at rest as the forces read it: uniform density, velocity zero, viscosity,
/// alpha_c 1 (and DUcDt zero if a force needs it).
fn frozen_carrier(carrier: &Carrier, nc: usize, needs_du_dt: bool) -> CarrierState {
    CarrierState {
        rho: CarrierField::uniform(carrier.rho, nc),
        u: CarrierField::uniform(Vector3::zeros(), nc),
        mu: CarrierField::uniform(carrier.rho * carrier.nu, nc),
        alpha_c: vec![1.0; nc],
        du_dt: needs_du_dt.then(|| CarrierField::uniform(Vector3::zeros(), nc)),
    }
}

/// The triangles of patch `name` for patch injection (`None` if the mesh has no such patch).
fn patch_triangles(mesh: &PolyMesh, geom: &Geometry, name: &str) -> Option<PatchTriangles> {
    let patch = mesh.patches.iter().find(|p| p.name == name)?;
    let mut pt = PatchTriangles::default();
    let mut area = 0.0;
    for f in patch.start..patch.start + patch.size {
        let face = mesh.faces.get(f);
        let n = geom.face_areas[f] / geom.face_areas[f].norm().max(f64::MIN_POSITIVE);
        let cc = geom.cell_centres[mesh.owner[f]];
        let corners: Vec<[f64; 3]> = face
            .iter()
            .map(|&i| {
                let v = mesh.points[i];
                [v.x, v.y, v.z]
            })
            .collect();
        let sf = geom.face_areas[f];
        pt.area += sf.norm();
        for [i, j, k] in split_face(&corners, [sf.x, sf.y, sf.z]) {
            let (a, b, c) = (
                mesh.points[face[i]],
                mesh.points[face[j]],
                mesh.points[face[k]],
            );
            area += (0.5 * (b - a).cross(&(c - a))).norm();
            pt.tris.push([corners[i], corners[j], corners[k]]);
            pt.cell_centre.push([cc.x, cc.y, cc.z]);
            pt.normal.push([n.x, n.y, n.z]);
            pt.cum_area.push(area);
        }
    }
    Some(pt)
}

/// The MPPIC correction passes of the cloud (`None` if it selects none), with the averaging mesh
/// and the carrier density they need.
#[allow(clippy::too_many_arguments)]
fn mppic_passes<'m>(
    case: &Path,
    cloud_name: &str,
    settings: &CloudSettings,
    mesh: &'m PolyMesh,
    geom: &'m Geometry,
    tracker: &Tracker,
    fv: &crate::field::FvMesh,
    carrier: &Carrier,
    parcels: &Parcels,
    g: Vector3<f64>,
) -> FoamResult<Option<Mppic<'m>>> {
    if settings.mppic.is_none() {
        return Ok(None);
    }
    let kind = settings
        .averaging_method
        .as_deref()
        .and_then(crate::cloud::mppic::averaging::AveragingKind::from_name)
        .ok_or_else(|| {
            FoamError::msg("an MPPIC cloud needs solution.averagingMethod (basic, dual, moment)")
        })?;
    let averaging = crate::cloud::mppic::averaging::AveragingMesh::new(
        kind,
        mesh,
        geom,
        tracker.base_points(),
    )?;
    let rho_c = crate::field::VolField::uniform(
        fv,
        &carrier.field("rho"),
        foam::Dims::Numeric(vec![1.0, -3.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        carrier.rho,
        fv.patches
            .iter()
            .map(|_| crate::field::Bc::Calculated)
            .collect(),
    );
    let passes = crate::cloud::mppic::packing::CorrectionPasses::new(
        &settings.mppic,
        &averaging,
        fv,
        parcels,
        case,
        cloud_name,
        g,
    )?;
    Ok(Some(Mppic {
        averaging,
        rho_c,
        passes,
    }))
}

/// The solved carrier's fields of a time directory: the flow's, then alpha_c, rho and mu (the
/// derived fields MPPICFoam writes) and the continuity-error sum.
fn write_carrier(
    td: &TimeDir,
    name: &str,
    wopts: &WriteOptions,
    fv: &crate::field::FvMesh,
    f: &crate::flow::Flow,
    carrier: &Carrier,
    alpha_c: &[f64],
) -> FoamResult<()> {
    f.write(fv, td, name, wopts)?;
    let nc = fv.n_cells;
    let alpha_name = carrier.field("alpha");
    for (field, dims, cells) in [
        (&alpha_name, [0.0; 7], alpha_c),
        (
            &carrier.field("rho"),
            [1.0, -3.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            &vec![carrier.rho; nc][..],
        ),
        (
            &carrier.field("mu"),
            [1.0, -1.0, -1.0, 0.0, 0.0, 0.0, 0.0],
            &vec![carrier.rho * carrier.nu; nc][..],
        ),
    ] {
        derived_scalar(fv, field, dims, cells).write(fv, &td.path(field)?, name, wopts)?;
    }
    write_cumulative_cont_err(td, name, f.cumulative_cont_err)
}

/// The carrier solved with the cloud (MPPICFoam's loop): the flow of the start time in the
/// DPMFoam form, continuing a restart's continuity-error sum; refuses icoFoam/pimpleFoam forms
/// and adjustTimeStep.
fn solved_carrier(
    case: &Path,
    control: &Control,
    fv: &crate::field::FvMesh,
    carrier: &Carrier,
    start: f64,
    start_dir: &Path,
    quirks: &Quirks,
) -> FoamResult<crate::flow::Flow> {
    if carrier.phase.is_none() {
        return Err(FoamError::file(
            &case.join("constant/transportProperties"),
            "a cloud with a solved carrier needs `continuousPhase <name>;` (MPPICFoam/DPMFoam \
             cases)",
        ));
    }
    let mut f = crate::flow::Flow::read(case, start_dir, fv, carrier)?;
    f.time = start;
    f.first_ddt_alpha_zero = quirks.first_ddt_alpha_zero;
    // A restart continues MPPICFoam's running continuity-error sum from the start time.
    if let Some(e) = crate::cloud::output::carrier_fields::read_cumulative_cont_err(start_dir)? {
        f.cumulative_cont_err = e;
    }
    if f.form != crate::flow::Form::Dpm {
        return Err(FoamError::msg(
            "a cloud with a solved carrier needs the PIMPLE dictionary (MPPICFoam/DPMFoam form)",
        ));
    }
    if control.adjust_time_step {
        return Err(FoamError::file(
            &case.join("system").join("controlDict"),
            "adjustTimeStep yes: coarsefoam adjusts the time step for pimpleFoam cases only \
             so far; set adjustTimeStep no (fixed deltaT) for an MPPICFoam case",
        ));
    }
    Ok(f)
}

/// Checks that every start parcel names a tet of this mesh (a state read from a file must, before
/// the tracker may use it) and sets its position from its barycentric coordinates.
fn place_start_parcels(
    tracker: &Tracker,
    parcels: &mut Parcels,
    start_dir: &Path,
    cloud_name: &str,
) -> FoamResult<()> {
    let n_cells = tracker.mesh().n_cells();
    for i in 0..parcels.len() {
        let (c, f, t) = (parcels.cell[i], parcels.tet_face[i], parcels.tet_pt[i]);
        let ok = c < n_cells
            && tracker.cell_faces().get(c).contains(&f)
            && t >= 1
            && t + 1 < tracker.mesh().faces.get(f).len();
        if !ok {
            return Err(FoamError::file(
                &start_dir
                    .join("lagrangian")
                    .join(cloud_name)
                    .join("coordinates"),
                format!(
                    "parcel {i}: cell {c}, tetFace {f}, tetPt {t} is not a tet of this mesh                      ({n_cells} cells; tetFace must be a face of the cell, 1 <= tetPt < face size - 1)"
                ),
            ));
        }
    }
    for i in 0..parcels.len() {
        let b = crate::cloud::motion::track::Bary {
            coords: parcels.coords[i],
            cell: parcels.cell[i],
            tet_face: parcels.tet_face[i],
            tet_pt: parcels.tet_pt[i],
            face: None,
            step_fraction: 0.0,
        };
        parcels.x[i] = tracker.position(&b);
    }
    Ok(())
}

/// The interpolation schemes of the carrier fields the forces read: `(rho, U, mu, DUcDt)`.
type CarrierSchemes = Option<(
    Interpolation,
    Interpolation,
    Interpolation,
    Option<Interpolation>,
)>;

/// The carrier fields' interpolation schemes (`None` unless `forced`) and the point interpolation
/// if any of them is cellPoint.
fn carrier_schemes(
    settings: &CloudSettings,
    carrier: &Carrier,
    mesh: &PolyMesh,
    geom: &Geometry,
    forced: bool,
    needs_du_dt: bool,
) -> FoamResult<(CarrierSchemes, Option<VolPointInterpolation>)> {
    let schemes = if forced {
        Some((
            settings.interpolation.get(&carrier.field("rho"))?,
            settings.interpolation.get(&carrier.field("U"))?,
            settings.interpolation.get(&carrier.field("mu"))?,
            if needs_du_dt {
                Some(settings.interpolation.get("DUcDt")?)
            } else {
                None
            },
        ))
    } else {
        None
    };
    let vpi = match schemes {
        Some((a, b, c, d))
            if [Some(a), Some(b), Some(c), d].contains(&Some(Interpolation::CellPoint)) =>
        {
            Some(VolPointInterpolation::new(mesh, geom)?)
        }
        _ => None,
    };
    Ok((schemes, vpi))
}
