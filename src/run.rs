//! The time loop: read the case, decide the scene, inject and move parcels, write time directories.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use crate::case::{Control, TimeDir, list_times, time_name};
use crate::cloud::injection::{InjectorState, Located, NewParcel, PatchTriangles, split_face};
use crate::cloud::motion::{Fates, Mode, Motion, MoveScratch};
use crate::cloud::parcels::{Parcel, Parcels, SortScratch};
use crate::cloud::random::Rand48;
use crate::cloud::settings::CloudSettings;
use crate::cloud::track::{TrackStats, Tracker};
use crate::foam::write::{Format, WriteOptions, write_file};
use crate::foam::{self, FoamError, FoamResult, Item, Value};
use crate::mesh::{Geometry, read_polymesh};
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
    /// Re-sort the parcels by cell every this many steps (and before every write); 0 or 1: every
    /// step.
    pub sort_every: u64,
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
}

fn read_g(case: &Path) -> FoamResult<Vector3<f64>> {
    let path = case.join("constant/g");
    if !path.exists() && !path.with_extension("gz").exists() {
        return Ok(Vector3::zeros());
    }
    let f = foam::read_file(&path)?;
    let v = f.body.vector("value")?;
    Ok(Vector3::new(v[0], v[1], v[2]))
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

/// Runs a case. Prints the scene and a per-write log line unless quiet.
pub fn run(case: &Path, opts: &RunOptions) -> FoamResult<RunSummary> {
    // Log lines; a closed pipe (`| head`) must not abort the run.
    let say = |s: &str| {
        if !opts.quiet {
            let _ = writeln!(std::io::stdout(), "{s}");
        }
    };
    let control = Control::read(case)?;
    let start = control.start_time(case)?;
    let start_name = list_times(case)?
        .into_iter()
        .find(|(t, _)| (t - start).abs() <= 1e-12 * start.abs().max(1.0))
        .map(|(_, n)| n)
        .unwrap_or_else(|| time_name(start, control.time_format, control.time_precision));
    let mesh_dir = case.join("constant/polyMesh");
    if !mesh_dir.join("owner").exists() && !mesh_dir.join("owner.gz").exists() {
        return Err(FoamError::file(
            &mesh_dir,
            "no mesh: run `coarsefoam mesh CASE` (or OpenFOAM's blockMesh) first",
        ));
    }
    let mesh = read_polymesh(&mesh_dir)?;
    let geom = Geometry::new(&mesh);
    let carrier = Carrier::read(case)?;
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
    let min_cell = geom
        .cell_volumes
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .cbrt();
    let scene = Scene::decide(case, &start_name, &carrier, settings.as_ref(), min_cell)?;
    say(&format!("{scene}"));
    if let CarrierMode::Solve(why) = &scene.carrier {
        if settings.as_ref().is_none_or(|c| !c.active) {
            // The carrier alone (icoFoam/pimpleFoam cases, or a cloud-free DPMFoam case).
            let fv = crate::field::FvMesh::try_new(&mesh, &geom)?;
            let mut log = |s: &str| say(s);
            let s = crate::flow::run(
                case,
                &control,
                &fv,
                &carrier,
                start,
                &start_name,
                &mut log,
                &write_uniform_time,
            )?;
            return Ok(RunSummary {
                steps: s.steps,
                written: s.written,
                ..Default::default()
            });
        }
        return Err(FoamError::msg(format!(
            "{}: the carrier phase must be solved ({why}), and coarsefoam cannot yet couple a cloud with a solved carrier (issue 5)",
            case.display()
        )));
    }
    let Some(settings) = settings else {
        return Err(FoamError::msg("no cloud to move"));
    };
    let g = read_g(case)?;
    let tracker = Tracker::new(&mesh, &geom);
    let mut motion = Motion::new(
        &tracker,
        &geom.cell_volumes,
        &settings,
        g,
        carrier.rho,
        opts.mode,
    )?;

    // Parcels: from the start time's lagrangian files, else empty.
    let start_dir = case.join(&start_name);
    let mut parcels = Parcels::read(&start_dir, &cloud_name)?;
    // A state read from a file must name a tet of this mesh before the tracker may use it.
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
                    .join(&cloud_name)
                    .join("coordinates"),
                format!(
                    "parcel {i}: cell {c}, tetFace {f}, tetPt {t} is not a tet of this mesh                      ({n_cells} cells; tetFace must be a face of the cell, 1 <= tetPt < face size - 1)"
                ),
            ));
        }
    }
    for i in 0..parcels.len() {
        let b = crate::cloud::track::Bary {
            coords: parcels.coords[i],
            cell: parcels.cell[i],
            tet_face: parcels.tet_face[i],
            tet_pt: parcels.tet_pt[i],
            face: None,
            step_fraction: 0.0,
        };
        parcels.x[i] = tracker.position(&b);
    }
    let mut next_id = parcels
        .orig_id
        .iter()
        .copied()
        .max()
        .map_or(0, |m| m + 1)
        .max(parcels.particle_count);
    let mut rng = Rand48::new(0);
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
    let patch_triangles = |name: &str| -> Option<PatchTriangles> {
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
    };
    // A restart continues from the exact time value and index v1912 keeps in uniform/time (the
    // directory name is rounded).
    let (mut t, mut index) = read_uniform_time(&start_dir, start)?;
    let first_index = index;
    let mut injectors = settings
        .injectors
        .iter()
        .map(|s| InjectorState::new(s.clone(), t, &mut rng, &locate, &patch_triangles))
        .collect::<FoamResult<Vec<_>>>()?;
    let n_patches = mesh.patches.len();
    // Fates since the last write; `fates_written` holds the totals at the last write (restored at
    // a restart). v1912 prints and writes their sum and folds them at write times, so its sums are
    // grouped that way.
    let mut fates = Fates::new(n_patches);
    let mut fates_written = Fates::new(n_patches);
    let wopts = control.write_options();
    let patch_names: Vec<String> = mesh.patches.iter().map(|p| p.name.clone()).collect();
    // A restart continues the injectors and fate counters from the start time's OutputProperties,
    // as v1912 does. v1912 restarts the cloud's random stream at its seed (0); the default mode
    // continues the stream (and the injectors' delayed volumes) from coarsefoam's own state file,
    // so that a run of 2T equals T plus a restart for T.
    crate::cloud::output::read_output_properties(
        &start_dir,
        &cloud_name,
        &mut injectors,
        &mut fates_written,
        &patch_names,
        &settings.interaction,
    )?;
    if opts.mode == Mode::Accurate
        && let Some(r) =
            crate::cloud::output::read_state_file(&start_dir, &cloud_name, &mut injectors)?
    {
        rng = r;
    }
    let mut start_fields = read_start_fields(&start_dir)?;
    // The MPPIC correction passes (damping, packing, isotropy) and what they need: the averaging
    // mesh, the carrier mesh and the (frozen, uniform) carrier density.
    let mut mppic = if settings.mppic.is_none() {
        None
    } else {
        let kind = settings
            .averaging_method
            .as_deref()
            .and_then(crate::cloud::averaging::AveragingKind::from_name)
            .ok_or_else(|| {
                FoamError::msg(
                    "an MPPIC cloud needs solution.averagingMethod (basic, dual, moment)",
                )
            })?;
        let am =
            crate::cloud::averaging::AveragingMesh::new(kind, &mesh, &geom, tracker.base_points())?;
        let fv = crate::field::FvMesh::try_new(&mesh, &geom)?;
        let rho_c = crate::field::VolField::uniform(
            &fv,
            &carrier.field("rho"),
            foam::Dims::Numeric(vec![1.0, -3.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            carrier.rho,
            fv.patches
                .iter()
                .map(|_| crate::field::Bc::Calculated)
                .collect(),
        );
        let passes = crate::cloud::packing::CorrectionPasses::new(
            &settings.mppic,
            &am,
            &fv,
            &parcels,
            case,
            &cloud_name,
            g,
        )?;
        Some((am, fv, rho_c, passes))
    };
    let dt = control.delta_t;
    let mut write_index: i64 = 0;
    let mut summary = RunSummary::default();
    let mut stats = TrackStats::default();
    let mut new = Vec::<NewParcel>::new();
    let mut keep: Vec<bool> = Vec::new();
    let mut since_inj: Vec<f64> = Vec::new();
    let mut move_scratch = MoveScratch::default();
    let mut sort_scratch = SortScratch::default();
    // v1912's list order (origId order in a serial run), for summing the log's totals as it does.
    let mut by_id: Vec<usize> = Vec::new();
    let mut written_names: Vec<String> = Vec::new();
    let is_wall: Vec<bool> = mesh.patches.iter().map(|p| p.kind == "wall").collect();
    let info_ctx = crate::cloud::output::InfoContext {
        cloud: &cloud_name,
        patch_names: &patch_names,
        is_wall: &is_wall,
        interaction: &settings.interaction,
        cell_volumes: &geom.cell_volumes,
        precision: control.write_precision,
    };
    let mut info_scratch = crate::cloud::output::InfoScratch::default();
    let mut fate_totals = Fates::new(n_patches);
    let n_dims = motion.reduced.map_or(3, |r| r.n_solved());
    // OpenFOAM's Time::run: continue while t < endTime - dt/2.
    while t < control.end_time - 0.5 * dt {
        t += dt;
        index += 1;
        // Inject, then move: injected parcels move for the part of the step after injection
        // (v1912: a full injection move, then again in the step's move).
        new.clear();
        let name = time_name(t, control.time_format, control.time_precision);
        let mut log = format!(
            "Time = {name}\n\nEvolving {cloud_name}\n\nSolving {n_dims}-D cloud {cloud_name}\n"
        );
        for inj in &mut injectors {
            let before = new.len();
            inj.inject(t, settings.rho0, &mut rng, &locate, &mut new);
            if new.len() > before {
                log.push_str(&format!(
                    "\nCloud: {cloud_name} injector: {}\n    Added {} new parcels\n\n",
                    inj.settings.name,
                    new.len() - before
                ));
            }
        }
        let n_old = parcels.len();
        for np in &new {
            parcels.push(Parcel {
                x: Vector3::new(np.at.x[0], np.at.x[1], np.at.x[2]),
                coords: np.at.coords,
                cell: np.at.cell,
                tet_face: np.at.tet_face,
                tet_pt: np.at.tet_pt,
                u: motion.constrain_direction(Vector3::new(np.u[0], np.u[1], np.u[2])),
                d: np.d,
                rho: np.rho,
                n_particle: np.n_particle,
                type_id: np.type_id,
                orig_id: next_id,
            });
            next_id += 1;
        }
        since_inj.clear();
        since_inj.extend(new.iter().map(|np| t - np.time_inj));
        let t_move = std::time::Instant::now();
        motion.move_all(
            &mut parcels,
            dt,
            n_old,
            &since_inj,
            &mut keep,
            &mut fates,
            &mut stats,
            &mut move_scratch,
        );
        summary.move_seconds += t_move.elapsed().as_secs_f64();
        summary.parcel_steps += parcels.len() as u64;
        if keep.iter().any(|k| !k) {
            parcels.retain(&keep);
        }
        if let Some((am, fv, rho_c, passes)) = mppic.as_mut() {
            let t_pass = std::time::Instant::now();
            let perf = passes.correction_passes(
                &mut parcels,
                &mut motion,
                am,
                fv,
                dt,
                rho_c,
                &mut rng,
                &mut keep,
                &mut fates,
                &mut stats,
                &mut move_scratch,
            )?;
            summary.move_seconds += t_pass.elapsed().as_secs_f64();
            if let Some(perf) = perf {
                log.push_str(&format!("{perf}\n"));
            }
        }
        // Write control (Time::operator++ in v1912).
        let write_now = control.write_now(index, t, start, dt, &mut write_index);
        let last = t >= control.end_time - 0.5 * dt;
        if opts.sort_every <= 1 || index.is_multiple_of(opts.sort_every) || write_now || last {
            let t_sort = std::time::Instant::now();
            parcels.sort_by_cell(mesh.n_cells(), &mut sort_scratch);
            summary.sort_seconds += t_sort.elapsed().as_secs_f64();
        }
        fate_totals.clone_from(&fates_written);
        fate_totals.add(&fates);
        if !opts.quiet {
            let order = if opts.mode == Mode::V1912 {
                by_id.clear();
                by_id.extend(0..parcels.len());
                by_id.sort_unstable_by_key(|&i| parcels.orig_id[i]);
                Some(by_id.as_slice())
            } else {
                None
            };
            log.push_str(&crate::cloud::output::cloud_info(
                &info_ctx,
                &parcels,
                order,
                &injectors,
                &fate_totals,
                &mut info_scratch,
            ));
            say(&log);
        }
        if write_now || last {
            fates_written.clone_from(&fate_totals);
            fates.clear();
            let td = TimeDir::begin(case, &name)?;
            write_fields(&mut start_fields, &td, &name, &wopts)?;
            write_uniform_time(&td, &name, t, index, dt)?;
            parcels.particle_count = next_id;
            parcels.write(&td, &cloud_name, &name, &wopts)?;
            let out = crate::cloud::output::output_properties(
                &cloud_name,
                &name,
                &injectors,
                &fate_totals,
                &patch_names,
                &settings.interaction,
            )?;
            let ascii = WriteOptions {
                format: Format::Ascii,
                precision: 0,
                compress: false,
            };
            write_file(
                &td.path(&format!(
                    "uniform/lagrangian/{cloud_name}/{cloud_name}OutputProperties"
                ))?,
                &out,
                &ascii,
            )?;
            let state = crate::cloud::output::state_file(&cloud_name, &name, &rng, &injectors)?;
            write_file(
                &td.path(&format!(
                    "uniform/lagrangian/{cloud_name}/{}",
                    crate::cloud::output::STATE_FILE
                ))?,
                &state,
                &ascii,
            )?;
            let dir = td.commit()?;
            summary.written.push(dir);
            written_names.push(name.clone());
            if control.purge_write > 0 && written_names.len() > control.purge_write {
                let old = written_names.remove(0);
                let _ = std::fs::remove_dir_all(case.join(old));
            }
        }
    }
    summary.steps = index - first_index;
    summary.parcels = parcels.len();
    let esc = fates_written.removed() + fates.removed();
    say(&format!(
        "End: {} steps, {} parcels, {} escaped, {} parcel-steps",
        summary.steps, summary.parcels, esc, summary.parcel_steps
    ));
    Ok(summary)
}
