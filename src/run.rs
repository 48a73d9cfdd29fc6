//! The time loop: read the case, decide the scene, inject and move parcels, write time directories.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use crate::case::{Control, TimeDir, WriteControl, list_times, time_name};
use crate::cloud::injection::{InjectorState, Located, NewParcel, PatchTriangles, split_face};
use crate::cloud::motion::{Fates, Mode, Motion};
use crate::cloud::parcels::{Parcel, Parcels};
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
            let fv = crate::field::FvMesh::new(&mesh, &geom);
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
    let motion = Motion::new(
        &tracker,
        &geom.cell_volumes,
        &settings,
        g,
        carrier.rho,
        opts.mode,
    );

    // Parcels: from the start time's lagrangian files, else empty.
    let start_dir = case.join(&start_name);
    let mut parcels = Parcels::read(&start_dir, &cloud_name)?;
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
    let mut next_id = parcels.orig_id.iter().copied().max().map_or(0, |m| m + 1);
    let mut rng = Rand48::new(0);
    let locate = |x: [f64; 3]| -> Option<Located> {
        tracker
            .locate(Vector3::new(x[0], x[1], x[2]), None)
            .map(|b| Located {
                x,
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
    let mut injectors = settings
        .injectors
        .iter()
        .map(|s| InjectorState::new(s.clone(), start, &mut rng, &locate, &patch_triangles))
        .collect::<FoamResult<Vec<_>>>()?;
    let n_patches = mesh.patches.len();
    let mut fates = Fates {
        n_escape: vec![0; n_patches],
        mass_escape: vec![0.0; n_patches],
        n_stick: vec![0; n_patches],
        mass_stick: vec![0.0; n_patches],
    };
    let wopts = control.write_options();
    let patch_names: Vec<String> = mesh.patches.iter().map(|p| p.name.clone()).collect();
    let mut start_fields = read_start_fields(&start_dir)?;
    let dt = control.delta_t;
    let mut t = start;
    let mut index: u64 = 0;
    let mut write_index: i64 = 0;
    let mut summary = RunSummary::default();
    let mut stats = TrackStats::default();
    let mut new = Vec::<NewParcel>::new();
    let mut keep: Vec<bool> = Vec::new();
    let mut written_names: Vec<String> = Vec::new();
    // OpenFOAM's Time::run: continue while t < endTime - dt/2.
    while t < control.end_time - 0.5 * dt {
        t += dt;
        index += 1;
        // Inject, then move: injected parcels move for the part of the step after injection
        // (v1912: a full injection move, then again in the step's move).
        new.clear();
        for inj in &mut injectors {
            inj.inject(t, settings.rho0, &mut rng, &locate, &mut new);
        }
        let n_old = parcels.len();
        for np in &new {
            parcels.push(Parcel {
                x: Vector3::new(np.at.x[0], np.at.x[1], np.at.x[2]),
                coords: np.at.coords,
                cell: np.at.cell,
                tet_face: np.at.tet_face,
                tet_pt: np.at.tet_pt,
                u: Vector3::new(np.u[0], np.u[1], np.u[2]),
                d: np.d,
                rho: np.rho,
                n_particle: np.n_particle,
                type_id: np.type_id,
                orig_id: next_id,
            });
            next_id += 1;
        }
        keep.clear();
        keep.resize(parcels.len(), true);
        for (i, k) in keep.iter_mut().enumerate() {
            let mut track_time = dt;
            if i >= n_old {
                let t_inj = new[i - n_old].time_inj;
                if opts.mode == Mode::V1912 {
                    // The injection move (trackTime t - t_inj from stepFraction (dt - that)/dt),
                    // before the step's move of all parcels.
                    let tt = t - t_inj;
                    let sf0 = (dt - tt) / dt;
                    *k = motion.move_parcel(&mut parcels, i, tt, sf0, &mut fates, &mut stats);
                    if !*k {
                        continue;
                    }
                } else {
                    track_time = t - t_inj;
                }
            }
            *k = motion.move_parcel(&mut parcels, i, track_time, 0.0, &mut fates, &mut stats);
        }
        summary.parcel_steps += parcels.len() as u64;
        if keep.iter().any(|k| !k) {
            parcels.retain(&keep);
        }
        // Write control (Time::operator++ in v1912).
        let write_now = match control.write_control {
            WriteControl::TimeStep(n) => index.is_multiple_of(n),
            WriteControl::RunTime(w) | WriteControl::AdjustableRunTime(w) => {
                let wi = (((t - start) + 0.5 * dt) / w) as i64;
                if wi > write_index {
                    write_index = wi;
                    true
                } else {
                    false
                }
            }
        };
        let last = t >= control.end_time - 0.5 * dt;
        if write_now || last {
            let name = time_name(t, control.time_format, control.time_precision);
            let td = TimeDir::begin(case, &name)?;
            write_fields(&mut start_fields, &td, &name, &wopts)?;
            write_uniform_time(&td, &name, t, index, dt)?;
            parcels.write(&td, &cloud_name, &name, &wopts)?;
            let out = crate::cloud::output::output_properties(
                &cloud_name,
                &name,
                &injectors,
                &fates,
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
            let dir = td.commit()?;
            summary.written.push(dir);
            written_names.push(name.clone());
            if control.purge_write > 0 && written_names.len() > control.purge_write {
                let old = written_names.remove(0);
                let _ = std::fs::remove_dir_all(case.join(old));
            }
            say(&format!(
                "Time = {name}\n\nCloud: {cloud_name}\n{}\n",
                parcels.totals()
            ));
        }
    }
    summary.steps = index;
    summary.parcels = parcels.len();
    let esc: u64 = fates.n_escape.iter().sum();
    say(&format!(
        "End: {} steps, {} parcels, {} escaped, {} parcel-steps",
        index, summary.parcels, esc, summary.parcel_steps
    ));
    Ok(summary)
}
