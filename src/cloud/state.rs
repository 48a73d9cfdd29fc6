//! The cloud of a run: its parcels, injectors, random stream, fate counters, MPPIC passes and the
//! scratch space of its steps, with the step's operations (inject, evolve, theta, write). The
//! carrier is given to [`Cloud::evolve`] as a [`CarrierState`] (plain values at the parcels): the
//! cloud never sees the flow.

use nalgebra::Vector3;

use crate::case::TimeDir;
use crate::coarse::SizeSmoother;
use crate::compat::Quirks;
use crate::field::{FvMesh, VolField};
use crate::foam::write::{Format, WriteOptions, write_file};
use crate::foam::{FoamError, FoamResult};

use super::carrier::ParcelForces;
use super::carrier::coupling::Sources;
use super::evolve::{CorrectionHook, CorrectionInput, EvolveInput, EvolveScratch, evolve};
pub use super::fraction::{cell_theta, volume_fraction};
use super::injection::{InjectorState, Located, NewParcel};
use super::motion::track::TrackStats;
use super::motion::{Fates, Motion, MoveScratch};
use super::mppic::averaging::AveragingMesh;
use super::mppic::packing::CorrectionPasses;
use super::parcels::{Parcel, Parcels, SortScratch};
use super::random::Rand48;
use super::settings::{CloudSettings, InjectorKind};

/// The MPPIC correction passes (damping, packing, isotropy) and what they need: the averaging mesh
/// and the carrier density field (uniform, as DPMFoam's rhoc).
pub struct Mppic<'m> {
    /// The averaging mesh of `solution.averagingMethod`.
    pub averaging: AveragingMesh<'m>,
    /// The carrier density (kg/m^3).
    pub rho_c: VolField<f64>,
    /// The passes and their state between steps.
    pub passes: CorrectionPasses,
}

/// A cloud during a run.
pub struct Cloud<'a, 't, 'm> {
    /// The cloud's name (`kinematicCloud`).
    pub name: String,
    /// Its settings (`<name>Properties`).
    pub settings: &'a CloudSettings,
    /// The run mode's v1912 behaviours.
    pub quirks: Quirks,
    /// How parcels move on the mesh.
    pub motion: Motion<'t, 'm>,
    /// The parcels.
    pub parcels: Parcels,
    /// The injectors' state.
    pub injectors: Vec<InjectorState>,
    /// The cloud's random stream (injection, stochastic isotropy).
    pub rng: Rand48,
    /// The next parcel's origId.
    pub next_id: i64,
    /// Fates since the last write; `fates_written` holds the totals at the last write (restored at
    /// a restart), `fate_totals` their sum. v1912 prints and writes their sum and folds them at
    /// write times, so its sums are grouped that way.
    pub fates: Fates,
    /// Fate totals at the last write.
    pub fates_written: Fates,
    /// `fates_written + fates`, set by [`Cloud::total_fates`].
    pub fate_totals: Fates,
    /// The MPPIC passes, if the cloud selects any.
    pub mppic: Option<Mppic<'m>>,
    /// The cloud is an MPPIC cloud (MPPICFoam, or an averaging method: the scene's decision);
    /// v1912's one-way MPPIC cloud loses its coupled forces after its first step
    /// ([`Quirks::one_way_mppic_loses_drag`]).
    pub mppic_model: bool,
    /// Steps evolved in this run.
    pub steps: u64,
    /// CoarseMP-PIC's smoothing of the volume fraction and the momentum sources, per size class;
    /// set by the run where the scene needs it (the MPPIC passes then read the smoothed fraction).
    pub coarse: Option<SizeSmoother>,
    /// The step's momentum exchange with the carrier.
    pub sources: Sources,
    /// Tracking statistics.
    pub stats: TrackStats,
    /// The parcel indices in origId order (v1912's list order), when [`Quirks::orig_id_order`].
    pub by_id: Vec<usize>,
    /// The patch names, in mesh order.
    pub patch_names: Vec<String>,
    new: Vec<NewParcel>,
    keep: Vec<bool>,
    since_inj: Vec<f64>,
    move_scratch: MoveScratch,
    sort_scratch: SortScratch,
    evolve_scratch: EvolveScratch,
}

impl<'a, 't, 'm> Cloud<'a, 't, 'm> {
    /// A cloud of `parcels` (the start time's) with `injectors` and random stream `rng`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: &str,
        settings: &'a CloudSettings,
        quirks: Quirks,
        motion: Motion<'t, 'm>,
        parcels: Parcels,
        injectors: Vec<InjectorState>,
        rng: Rand48,
        fates_written: Fates,
        mppic: Option<Mppic<'m>>,
    ) -> Cloud<'a, 't, 'm> {
        let mesh = motion.tracker.mesh();
        let n_patches = mesh.patches.len();
        let n_cells = mesh.n_cells();
        let patch_names = mesh.patches.iter().map(|p| p.name.clone()).collect();
        let next_id = parcels
            .orig_id
            .iter()
            .copied()
            .max()
            .map_or(0, |m| m + 1)
            .max(parcels.particle_count);
        Cloud {
            name: name.to_string(),
            settings,
            quirks,
            motion,
            parcels,
            injectors,
            rng,
            next_id,
            fates: Fates::new(n_patches),
            fates_written,
            fate_totals: Fates::new(n_patches),
            mppic,
            mppic_model: false,
            steps: 0,
            coarse: None,
            sources: Sources::new(n_cells),
            stats: TrackStats::default(),
            by_id: Vec::new(),
            patch_names,
            new: Vec::new(),
            keep: Vec::new(),
            since_inj: Vec::new(),
            move_scratch: MoveScratch::default(),
            sort_scratch: SortScratch::default(),
            evolve_scratch: EvolveScratch::default(),
        }
    }

    /// Injects the parcels due at time `t` (s) and appends them; logs each injector's count into
    /// `log`. In the run's first step (`first_step`) the parcels of a manual injection at or
    /// before the start time `t_start` are listed in `start_bed` (their storage indices). Returns
    /// the number of parcels before the injection.
    pub fn inject(
        &mut self,
        t: f64,
        first_step: bool,
        t_start: f64,
        locate: &dyn Fn([f64; 3]) -> Option<Located>,
        log: &mut String,
        start_bed: &mut Vec<usize>,
    ) -> usize {
        self.new.clear();
        start_bed.clear();
        let n_old = self.parcels.len();
        for inj in &mut self.injectors {
            let before = self.new.len();
            inj.inject(t, self.settings.rho0, &mut self.rng, locate, &mut self.new);
            if first_step
                && matches!(inj.settings.kind, InjectorKind::Manual { .. })
                && inj.settings.soi <= t_start
            {
                // A manual injection at (or before) the start time is the start bed (the column's).
                start_bed.extend((before..self.new.len()).map(|k| n_old + k));
            }
            if self.new.len() > before {
                log.push_str(&format!(
                    "\nCloud: {} injector: {}\n    Added {} new parcels\n\n",
                    self.name,
                    inj.settings.name,
                    self.new.len() - before
                ));
            }
        }
        for np in &self.new {
            self.parcels.push(Parcel {
                x: Vector3::new(np.at.x[0], np.at.x[1], np.at.x[2]),
                coords: np.at.coords,
                cell: np.at.cell,
                tet_face: np.at.tet_face,
                tet_pt: np.at.tet_pt,
                u: self
                    .motion
                    .constrain_direction(Vector3::new(np.u[0], np.u[1], np.u[2])),
                d: np.d,
                rho: np.rho,
                n_particle: np.n_particle,
                type_id: np.type_id,
                orig_id: self.next_id,
            });
            self.next_id += 1;
        }
        self.since_inj.clear();
        self.since_inj
            .extend(self.new.iter().map(|np| t - np.time_inj));
        n_old
    }

    /// Moves the parcels through a step of `dt` (s) (`n_old`: the parcels before this step's
    /// injection): with the carrier acting on them (`forces`, through `cloud::evolve`, the MPPIC
    /// passes right after the linear track) or under gravity alone, then the MPPIC passes. `relax`
    /// is the source relaxation; the passes' solver performance goes into `log`. `name` (the
    /// time's) prefixes the errors of the forced move.
    #[allow(clippy::too_many_arguments)]
    pub fn evolve(
        &mut self,
        name: &str,
        dt: f64,
        n_old: usize,
        forces: Option<&ParcelForces>,
        relax: f64,
        fv: &FvMesh,
        log: &mut String,
    ) -> FoamResult<()> {
        let order_v1912 = if self.quirks.orig_id_order {
            sort_by_orig_id(&mut self.by_id, &self.parcels);
            true
        } else {
            false
        };
        // v1912's one-way MPPIC cloud switches its coupled forces to `solution.coupled` after
        // its first step's motion.
        let without_coupled_forces;
        let forces = match forces {
            Some(pf)
                if self.quirks.one_way_mppic_loses_drag
                    && self.mppic_model
                    && !self.settings.coupled
                    && self.steps > 0 =>
            {
                without_coupled_forces = ParcelForces {
                    coupled_forces: false,
                    ..*pf
                };
                Some(&without_coupled_forces)
            }
            f => f,
        };
        self.steps += 1;
        let rng = &mut self.rng;
        let mppic = &mut self.mppic;
        let coarse = &mut self.coarse;
        let perf = if let Some(pf) = forces {
            let input = EvolveInput {
                dt,
                n_old,
                since_inj: &self.since_inj,
                order: order_v1912.then_some(self.by_id.as_slice()),
            };
            // The correction passes run inside the cloud step, right after the linear track.
            let has_passes = mppic.is_some();
            let mut pass_perf = None;
            let mut hook = |ci: &mut CorrectionInput| -> FoamResult<()> {
                if let Some(m) = mppic.as_mut() {
                    pass_perf = m.passes.correction_passes(
                        ci.parcels,
                        ci.motion,
                        &m.averaging,
                        fv,
                        ci.dt,
                        &m.rho_c,
                        rng,
                        ci.keep,
                        ci.fates,
                        ci.stats,
                        ci.scratch,
                        ci.coarse.as_deref_mut(),
                    )?;
                }
                Ok(())
            };
            evolve(
                &mut self.motion,
                &mut self.parcels,
                &input,
                pf,
                relax,
                &mut self.sources,
                coarse.as_mut(),
                has_passes.then_some(&mut hook as &mut CorrectionHook),
                &mut self.keep,
                &mut self.fates,
                &mut self.stats,
                &mut self.evolve_scratch,
            )
            .map_err(|e| FoamError::msg(format!("Time = {name}: {e}")))?;
            pass_perf
        } else {
            self.motion
                .move_all(
                    &mut self.parcels,
                    dt,
                    n_old,
                    &self.since_inj,
                    &mut self.keep,
                    &mut self.fates,
                    &mut self.stats,
                    &mut self.move_scratch,
                )
                .map_err(|e| FoamError::msg(format!("Time = {name}: {e}")))?;
            if self.keep.iter().any(|k| !k) {
                self.parcels.retain(&self.keep);
            }
            match mppic.as_mut() {
                Some(m) => m.passes.correction_passes(
                    &mut self.parcels,
                    &mut self.motion,
                    &m.averaging,
                    fv,
                    dt,
                    &m.rho_c,
                    rng,
                    &mut self.keep,
                    &mut self.fates,
                    &mut self.stats,
                    &mut self.move_scratch,
                    coarse.as_mut(),
                )?,
                None => None,
            }
        };
        if let Some(perf) = perf {
            log.push_str(&format!("{perf}\n"));
        }
        Ok(())
    }

    /// Sorts the parcels by cell.
    pub fn sort_by_cell(&mut self) {
        let n_cells = self.motion.tracker.mesh().n_cells();
        self.parcels.sort_by_cell(n_cells, &mut self.sort_scratch);
    }

    /// Sets [`Cloud::fate_totals`] to the fates at the last write plus those since.
    pub fn total_fates(&mut self) {
        self.fate_totals.clone_from(&self.fates_written);
        self.fate_totals.add(&self.fates);
    }

    /// Puts the parcels in v1912's list order into [`Cloud::by_id`] (for the log's sums and
    /// theta), when [`Quirks::orig_id_order`].
    pub fn order_by_id(&mut self) {
        if self.quirks.orig_id_order {
            sort_by_orig_id(&mut self.by_id, &self.parcels);
        }
    }

    /// The order v1912 sums over the parcels in (after [`Cloud::order_by_id`]), `None` for
    /// storage order.
    pub fn sum_order(&self) -> Option<&[usize]> {
        self.quirks.orig_id_order.then_some(self.by_id.as_slice())
    }

    /// theta per cell (the parcels' volume fraction, before any smoothing) in the sum order.
    pub fn theta(&self, volumes: &[f64], theta: &mut [f64]) {
        cell_theta(&self.parcels, self.sum_order(), volumes, theta);
    }

    /// The volume fraction the carrier sees, per cell: theta of the parcels `subset` (storage
    /// indices, in that order; `None`: every parcel in the sum order), smoothed per size class if
    /// the cloud is coarse-grained.
    pub fn volume_fraction(
        &mut self,
        subset: Option<&[usize]>,
        volumes: &[f64],
        out: &mut [f64],
    ) -> FoamResult<()> {
        let order = subset.or(self.quirks.orig_id_order.then_some(self.by_id.as_slice()));
        volume_fraction(self.coarse.as_mut(), &self.parcels, order, volumes, out)
    }

    /// Smooths this step's momentum sources per size class, if the cloud is coarse-grained with
    /// `smoothSources` on.
    pub fn smooth_sources(&mut self, volumes: &[f64]) -> FoamResult<()> {
        match self.coarse.as_mut() {
            Some(c) if c.smooths_sources() => c
                .smooth_sources(
                    volumes,
                    &mut self.sources.u_trans,
                    &mut self.sources.u_coeff,
                )
                .map_err(|e| FoamError::msg(format!("coarse graining: {e}"))),
            _ => Ok(()),
        }
    }

    /// Folds the fates into the written totals (at a write time).
    pub fn fold_fates(&mut self) {
        self.fates_written.clone_from(&self.fate_totals);
        self.fates.clear();
    }

    /// Writes the parcels, the injectors' and fates' OutputProperties and coarsefoam's state file
    /// into time directory `td` named `name`.
    pub fn write(&mut self, td: &TimeDir, name: &str, wopts: &WriteOptions) -> FoamResult<()> {
        let cloud_name = &self.name;
        self.parcels.particle_count = self.next_id;
        self.parcels.write(td, cloud_name, name, wopts)?;
        let out = super::output::properties::output_properties(
            cloud_name,
            name,
            &self.injectors,
            &self.fate_totals,
            &self.patch_names,
            &self.settings.interaction,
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
        let passes = self.mppic.as_ref().map(|m| m.passes.state());
        let state = super::output::properties::state_file(
            cloud_name,
            name,
            &self.rng,
            &self.injectors,
            passes.as_ref(),
        )?;
        write_file(
            &td.path(&format!(
                "uniform/lagrangian/{cloud_name}/{}",
                super::output::properties::STATE_FILE
            ))?,
            &state,
            &ascii,
        )?;
        Ok(())
    }
}

/// The parcel indices in origId order (v1912's list order) into `by_id`.
fn sort_by_orig_id(by_id: &mut Vec<usize>, parcels: &Parcels) {
    by_id.clear();
    by_id.extend(0..parcels.len());
    by_id.sort_unstable_by_key(|&i| parcels.orig_id[i]);
}
