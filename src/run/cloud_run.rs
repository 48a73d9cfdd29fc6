//! The cloud in the run: its set-up from the case (parcels placed, injectors, a restart's state,
//! MPPIC passes, coarse graining, the carrier view the forces need) and its part of a time step
//! (inject, move, log; with a solved carrier alpha_c and the momentum sources handed to the flow).

use std::path::Path;

use nalgebra::Vector3;

use super::RunOptions;
use super::carrier::fill_from_flow;
use super::write::{read_start_fields, write_carrier, write_fields};
use crate::case::{Carrier, Case, TimeDir};
use crate::cloud::carrier::coupling::{CarrierSource, SourceTerms};
use crate::cloud::carrier::fill::{CarrierSchemes, check_force_fields, needs_du_dt};
use crate::cloud::carrier::interpolation::{TetTris, VolPointInterpolation};
use crate::cloud::carrier::{CarrierState, ParcelForces};
use crate::cloud::injection::{InjectorState, Located, PatchTriangles, split_face};
use crate::cloud::motion::track::Tracker;
use crate::cloud::motion::{Fates, Motion, Reduced};
use crate::cloud::output::carrier_fields::write_sources;
use crate::cloud::output::properties::{InfoContext, InfoScratch};
use crate::cloud::parcels::Parcels;
use crate::cloud::random::Rand48;
use crate::cloud::settings::CloudSettings;
use crate::cloud::state::{Cloud, Mppic};
use crate::field::FvMesh;
use crate::flow::Flow;
use crate::foam::write::WriteOptions;
use crate::foam::{self, FoamError, FoamResult};
use crate::mesh::{Geometry, PolyMesh};
use crate::scene::Scene;

/// A cloud with what its steps need beside it.
pub(super) struct CloudRun<'a> {
    /// The cloud.
    pub cloud: Cloud<'a, 'a, 'a>,
    settings: &'a CloudSettings,
    tracker: &'a Tracker<'a>,
    geom: &'a Geometry,
    mesh: &'a PolyMesh,
    carrier: &'a Carrier,
    g: Vector3<f64>,
    /// The scene's decisions: the carrier acts on the parcels (forces beyond gravity, or a
    /// solved carrier), the cloud acts on the carrier.
    forced: bool,
    coupled: bool,
    /// The carrier fields' schemes, when the carrier acts on the parcels.
    schemes: Option<CarrierSchemes>,
    vpi: Option<VolPointInterpolation>,
    patch_sizes: Vec<usize>,
    tris: TetTris<'a>,
    carrier_state: CarrierState,
    source_terms: Option<SourceTerms>,
    /// alpha_c's lower clip, 1 - alphaMax (0 with a frozen carrier).
    alpha_min: f64,
    theta: Vec<f64>,
    /// The continuous-phase fraction handed to the flow (and written).
    alpha_c: Vec<f64>,
    carrier_src: CarrierSource,
    /// The start fields, written unchanged while the carrier is frozen.
    start_fields: Vec<(String, foam::FoamFile)>,
    /// The parcels of a manual injection at the start instant (first step only).
    start_bed: Vec<usize>,
    t_start: f64,
    first_index: u64,
    n_dims: usize,
    sort_every: u64,
    quiet: bool,
    /// No per-step cloud summary in the log (`RunOptions::brief`).
    brief: bool,
    is_wall: Vec<bool>,
    precision: usize,
    info_scratch: InfoScratch,
    /// Wall-clock time spent moving parcels (s).
    pub move_seconds: f64,
    /// Wall-clock time spent sorting parcels by cell (s).
    pub sort_seconds: f64,
    /// Parcels moved summed over steps.
    pub parcel_steps: u64,
}

/// The parcel position of an injection point: v1912 finds the cell of the point as given, then
/// (on a 2-D mesh) moves it onto the centre plane before placing the parcel.
fn locate(tracker: &Tracker, reduced: Option<Reduced>, x: [f64; 3]) -> Option<Located> {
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
}

/// Where the cloud starts: the start directory and its time, the start parcels.
pub(super) struct CloudStart<'s> {
    /// The directory the run starts from (a restart's exact copy, if valid).
    pub dir: &'s Path,
    /// The start time value (s) and time index.
    pub t: f64,
    pub index: u64,
    /// The parcels read from it.
    pub parcels: Parcels,
}

impl<'a> CloudRun<'a> {
    /// Sets up the cloud of `settings` in `case` from `start`, with the solved carrier `flow` if
    /// any (whose alpha_c is set from the start cloud, createFields' value).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        case: &'a Case,
        opts: &RunOptions,
        settings: &'a CloudSettings,
        mesh: &'a PolyMesh,
        geom: &'a Geometry,
        fv: &FvMesh,
        tracker: &'a Tracker<'a>,
        scene: &Scene,
        start: CloudStart,
        flow: Option<&mut Flow>,
        min_cell: f64,
        say: &dyn Fn(&str),
    ) -> FoamResult<CloudRun<'a>> {
        let quirks = opts.mode.quirks();
        let cloud_name = settings.name.as_str();
        let (carrier, g) = (&case.transport, case.g);
        // A cloud needs gravity: MPPICFoam stops too (`cannot find file "<case>/constant/g"`).
        crate::case::require_g(&case.root)?;
        let motion = Motion::new(
            tracker,
            &geom.cell_volumes,
            settings,
            g,
            carrier.rho,
            opts.mode,
        )?;
        let mut parcels = start.parcels;
        place_start_parcels(tracker, &mut parcels, start.dir, cloud_name)?;
        let mut rng = Rand48::new(opts.seed);
        let reduced = motion.reduced;
        let locate = |x: [f64; 3]| locate(tracker, reduced, x);
        let mut injectors = settings
            .injectors
            .iter()
            .map(|s| {
                InjectorState::new(s.clone(), start.t, &mut rng, &locate, &|name: &str| {
                    patch_triangles(mesh, geom, name)
                })
            })
            .collect::<FoamResult<Vec<_>>>()?;
        let mut fates_written = Fates::new(mesh.patches.len());
        let patch_names: Vec<String> = mesh.patches.iter().map(|p| p.name.clone()).collect();
        // A restart continues the injectors and fate counters from the start time's
        // OutputProperties, as v1912 does. v1912 restarts the cloud's random stream at its seed
        // (0; here `--seed`); the default mode continues the stream (and the injectors' delayed
        // volumes) from coarsefoam's own state file, so that a run of 2T equals T plus a restart
        // for T.
        crate::cloud::output::properties::read_output_properties(
            start.dir,
            cloud_name,
            &mut injectors,
            &mut fates_written,
            &patch_names,
            &settings.interaction,
        )?;
        let mut passes_state = None;
        if let Some(r) = crate::cloud::output::properties::restart_state(
            start.dir,
            cloud_name,
            &mut injectors,
            &quirks,
        )? {
            rng = r.rng;
            passes_state = Some(r.passes);
        }
        let start_fields = read_start_fields(start.dir)?;
        let mppic = mppic_passes(case, settings, mesh, geom, tracker, fv, &parcels, &quirks)?;
        let n_dims = motion.reduced.map_or(3, |r| r.n_solved());
        let mut cloud = Cloud::new(
            cloud_name,
            settings,
            quirks,
            motion,
            parcels,
            injectors,
            rng,
            fates_written,
            mppic,
        );
        cloud.mppic_model = scene.is_mppic();
        if let (Some(m), Some(ps)) = (cloud.mppic.as_mut(), passes_state) {
            m.passes.restore(ps).map_err(|e| {
                FoamError::msg(format!(
                    "{}: {e}",
                    start
                        .dir
                        .join(format!(
                            "uniform/lagrangian/{cloud_name}/{}",
                            crate::cloud::output::properties::STATE_FILE
                        ))
                        .display()
                ))
            })?;
        }
        let is_wall: Vec<bool> = mesh.patches.iter().map(|p| p.kind == "wall").collect();
        let forced = scene.forced();
        let coupled = scene.coupled();
        let tris = TetTris::new(mesh, tracker.base_points());
        let (schemes, vpi) = if forced {
            check_force_fields(settings, carrier)?;
            let (s, vpi) = CarrierSchemes::read(settings, carrier, mesh, geom)?;
            (Some(s), vpi)
        } else {
            (None, None)
        };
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
                        .root
                        .join("constant")
                        .join(format!("{cloud_name}Properties")),
                    "constantProperties.alphaMax is required when the carrier is solved with the \
                     cloud (MPPICFoam: alpha_c = max(1 - theta, 1 - alphaMax))",
                ));
            }
            (None, _) => 0.0,
        };
        let mut carrier_state = CarrierState::default();
        if flow.is_none() && forced {
            carrier_state = CarrierState::frozen(carrier, mesh.n_cells(), needs_du_dt(settings));
        }
        let mut run = CloudRun {
            cloud,
            settings,
            tracker,
            geom,
            mesh,
            carrier,
            g,
            forced,
            coupled,
            schemes,
            vpi,
            patch_sizes: fv.patches.iter().map(|p| p.size).collect(),
            tris,
            carrier_state,
            source_terms,
            alpha_min,
            theta: vec![0.0; mesh.n_cells()],
            alpha_c: vec![1.0; mesh.n_cells()],
            carrier_src: CarrierSource::default(),
            start_fields,
            start_bed: Vec::new(),
            t_start: start.t,
            first_index: start.index,
            n_dims,
            sort_every: opts.sort_every,
            quiet: opts.quiet,
            brief: opts.brief,
            is_wall,
            precision: case.control.write_precision,
            info_scratch: InfoScratch::default(),
            move_seconds: 0.0,
            sort_seconds: 0.0,
            parcel_steps: 0,
        };
        if flow.is_some() && scene.coarse_graining.needed() {
            run.cloud.coarse = crate::cloud::fraction::coarse_smoother(
                settings,
                fv,
                scene.d_max,
                min_cell,
                &quirks,
                say,
            )?;
        }
        if let Some(f) = flow {
            // createFields: alpha_c from the start cloud; it is the old value of the first step.
            let all: Vec<usize> = (0..run.cloud.parcels.len()).collect();
            run.cloud
                .volume_fraction(Some(&all), &geom.cell_volumes, &mut run.theta)?;
            alpha_from_theta(&run.theta, alpha_min, &mut run.alpha_c);
            f.set_alpha_c(fv, &run.alpha_c);
            f.read_restart_state(start.dir)?;
        }
        Ok(run)
    }

    /// The cloud's part of the step to time `t` (s, named `name`, step `index` of length `dt`):
    /// inject, move through the carrier's previous fields, sort (every `sort_every` steps and
    /// before a write, `write_due`), log the cloud summary; with a solved carrier, alpha_c from
    /// the cloud and the momentum sources handed to it for its step.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        name: &str,
        t: f64,
        dt: f64,
        index: u64,
        write_due: bool,
        mut flow: Option<&mut Flow>,
        fv: &FvMesh,
        say: &dyn Fn(&str),
    ) -> FoamResult<()> {
        let cloud_name = self.settings.name.as_str();
        let n_dims = self.n_dims;
        // Inject, then move: injected parcels move for the part of the step after injection
        // (v1912: a full injection move, then again in the step's move).
        let mut log = format!(
            "Time = {name}\n\nEvolving {cloud_name}\n\nSolving {n_dims}-D cloud {cloud_name}\n"
        );
        let first_step = index == self.first_index + 1;
        let (tracker, reduced) = (self.tracker, self.cloud.motion.reduced);
        let locate = |x: [f64; 3]| locate(tracker, reduced, x);
        let n_old = self.cloud.inject(
            t,
            first_step,
            self.t_start,
            &locate,
            &mut log,
            &mut self.start_bed,
        );
        let volumes = &self.geom.cell_volumes;
        if let Some(f) = flow.as_deref_mut()
            && !self.start_bed.is_empty()
            && f.old_alpha_counts_start_bed()
        {
            // The first ddt(alpha_c) sees the parcels' motion, not the start bed appearing:
            // alpha_c's old value includes the bed where it is injected.
            self.start_bed.splice(0..0, 0..n_old);
            self.cloud
                .volume_fraction(Some(&self.start_bed), volumes, &mut self.theta)?;
            alpha_from_theta(&self.theta, self.alpha_min, &mut self.alpha_c);
            f.set_alpha_c(fv, &self.alpha_c);
        }
        let t_move = std::time::Instant::now();
        if let (Some(f), Some(schemes)) = (flow.as_deref(), self.schemes.as_ref()) {
            fill_from_flow(
                &mut self.carrier_state,
                f,
                fv,
                &self.patch_sizes,
                schemes,
                self.vpi.as_ref(),
                self.carrier.rho,
                dt,
                &self.cloud.quirks,
            )?;
        }
        let settings = self.settings;
        let pf = ParcelForces {
            forces: &settings.forces,
            integration: settings.integration,
            g: self.g,
            carrier: &self.carrier_state,
            coupled: self.coupled,
            coupled_forces: true,
            cell_value_source_correction: settings.cell_value_source_correction,
            rho_min: settings.rho_min,
            tris: &self.tris,
            cell_volumes: volumes,
        };
        self.cloud.evolve(
            name,
            dt,
            n_old,
            self.forced.then_some(&pf),
            self.source_terms.map_or(1.0, |s| s.relax),
            fv,
            &mut log,
        )?;
        self.move_seconds += t_move.elapsed().as_secs_f64();
        self.parcel_steps += self.cloud.parcels.len() as u64;
        if self.sort_every <= 1 || index.is_multiple_of(self.sort_every) || write_due {
            let t_sort = std::time::Instant::now();
            self.cloud.sort_by_cell();
            self.sort_seconds += t_sort.elapsed().as_secs_f64();
        }
        self.cloud.total_fates();
        // v1912 sums the log's totals and theta over the parcels in origId order: sorted once
        // here, after this step's moves and the sort by cell.
        if !self.quiet || flow.is_some() {
            self.cloud.order_by_id();
        }
        if self.brief {
            // The time line alone: the cloud's block (evolve, injection, summary) is left out.
            say(&format!("Time = {name}\n"));
        } else if !self.quiet {
            let ctx = InfoContext {
                cloud: cloud_name,
                patch_names: &self.cloud.patch_names,
                is_wall: &self.is_wall,
                interaction: &settings.interaction,
                cell_volumes: volumes,
                precision: self.precision,
            };
            log.push_str(&crate::cloud::output::properties::cloud_info(
                &ctx,
                &self.cloud.parcels,
                self.cloud.sum_order(),
                &self.cloud.injectors,
                &self.cloud.fate_totals,
                &mut self.info_scratch,
            ));
            say(&log);
        }
        match flow {
            Some(f) => self.couple(f, name, dt, fv, say),
            None => Ok(()),
        }
    }

    /// DPMFoam after evolve: alpha_c from the cloud (smoothed with coarse graining; stopped if
    /// over-packed) and the cloud's momentum source, set on the flow for its step.
    fn couple(
        &mut self,
        f: &mut Flow,
        name: &str,
        dt: f64,
        fv: &FvMesh,
        say: &dyn Fn(&str),
    ) -> FoamResult<()> {
        let (geom, cloud) = (self.geom, &mut self.cloud);
        cloud.volume_fraction(None, &geom.cell_volumes, &mut self.theta)?;
        let theta = &self.theta;
        if let Some(c) = cloud.coarse.as_mut() {
            let news = c.take_class_news();
            if !self.brief {
                news.iter().for_each(|l| say(l));
                // The cloud summary above gives the PCM (unsmoothed) extreme, as MPPICFoam does;
                // this is what the fluid sees.
                let max = theta.iter().copied().fold(0.0, f64::max);
                say(&format!(
                    "Coarse graining: max cell volume fraction after smoothing = {}",
                    crate::linalg::fmt_log(max)
                ));
            }
        }
        if let Some(a_max) = self.settings.alpha_max {
            // Before this step's fields exist: the last complete time directory stays the last.
            crate::cloud::mppic::nonphysical::check_bounds(
                theta,
                a_max,
                cloud.coarse.is_some(),
                &geom.cell_centres,
            )
            .map_err(|e| FoamError::msg(format!("Time = {name}: {e}")))?;
            crate::cloud::mppic::nonphysical::check_overpacked(
                theta,
                a_max,
                &self.mesh.owner,
                &self.mesh.neighbour,
                &geom.cell_centres,
            )
            .map_err(|e| FoamError::msg(format!("Time = {name}: {e}")))?;
        }
        alpha_from_theta(theta, self.alpha_min, &mut self.alpha_c);
        f.set_alpha_c(fv, &self.alpha_c);
        cloud.smooth_sources(&fv.v)?;
        match self.source_terms {
            Some(st) => {
                cloud.sources.carrier_source(
                    st.scheme,
                    &f.u.internal,
                    &fv.v,
                    dt,
                    self.carrier.rho,
                    &mut self.carrier_src,
                );
                self.carrier_src.conservative = st.conservative;
                f.set_cloud_source(fv, Some(&self.carrier_src), dt);
            }
            None => f.set_cloud_source(fv, None, dt),
        }
        Ok(())
    }

    /// Writes the cloud's files into `td` named `name` with `o`: the parcels and their
    /// properties, with a solved carrier `flow` its fields, the derived ones and the momentum
    /// sources, else the frozen start fields.
    pub fn write(
        &mut self,
        td: &TimeDir,
        name: &str,
        o: &WriteOptions,
        flow: Option<&Flow>,
        fv: &FvMesh,
    ) -> FoamResult<()> {
        match flow {
            Some(f) => {
                write_carrier(td, name, o, fv, f, self.carrier, &self.alpha_c)?;
                f.write_restart_state(td, name)?;
                write_sources(td, name, &self.settings.name, &self.cloud.sources, o)?;
            }
            None => write_fields(&mut self.start_fields, td, name, o)?,
        }
        self.cloud.write(td, name, o)
    }
}

/// alpha_c = max(1 - theta, alpha_min) per cell (MPPICFoam's clip at 1 - alphaMax).
pub(super) fn alpha_from_theta(theta: &[f64], alpha_min: f64, alpha_c: &mut [f64]) {
    for (a, t) in alpha_c.iter_mut().zip(theta) {
        *a = (1.0 - t).max(alpha_min);
    }
}

/// The triangles of patch `name` for patch injection (`None` if the mesh has no such patch).
pub(super) fn patch_triangles(
    mesh: &PolyMesh,
    geom: &Geometry,
    name: &str,
) -> Option<PatchTriangles> {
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
/// and the carrier density they need (the averages take the run's `quirks`).
#[allow(clippy::too_many_arguments)]
pub(super) fn mppic_passes<'m>(
    case: &Case,
    settings: &CloudSettings,
    mesh: &'m PolyMesh,
    geom: &'m Geometry,
    tracker: &Tracker,
    fv: &FvMesh,
    parcels: &Parcels,
    quirks: &crate::compat::Quirks,
) -> FoamResult<Option<Mppic<'m>>> {
    if settings.mppic.is_none() {
        return Ok(None);
    }
    let carrier = &case.transport;
    let kind = settings
        .averaging_method
        .as_deref()
        .and_then(crate::cloud::mppic::averaging::AveragingKind::from_name)
        .ok_or_else(|| {
            FoamError::msg("an MPPIC cloud needs solution.averagingMethod (basic, dual, moment)")
        })?;
    let mut averaging = crate::cloud::mppic::averaging::AveragingMesh::new(
        kind,
        mesh,
        geom,
        tracker.base_points(),
    )?;
    averaging.set_quirks(quirks);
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
        &settings.name,
    )?;
    Ok(Some(Mppic {
        averaging,
        rho_c,
        passes,
    }))
}

/// Checks that every start parcel names a tet of this mesh (a state read from a file must, before
/// the tracker may use it) and sets its position from its barycentric coordinates.
pub(super) fn place_start_parcels(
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
