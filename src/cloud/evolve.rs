//! One cloud step with the carrier acting on the parcels (v1912's `MPPICCloud::evolve`, reference
//! section 2.1/2.2): the carrier values the forces read, the linear track with every force on, the
//! per-cell momentum exchange gathered in a fixed order, and the place where the MPPIC correction
//! passes run after the linear track.
//!
//! Determinism: parcels move in parallel blocks, but each parcel's exchange with the carrier is
//! recorded (one [`Contribution`] per sub-step) and added to the cells afterwards in one serial
//! sweep, in v1912's order (`--compat v1912`: injection moves first, then the step's moves, each
//! in `origId` order) or in storage order (default mode). The sums are then the same whatever the
//! thread count. With `cellValueSourceCorrection on` a parcel reads the exchange of the parcels
//! moved before it, so that case moves the parcels one after the other, as v1912 does.

use nalgebra::Vector3;

use crate::foam::FoamResult;

use super::coupling::Sources;
use super::forces::ForceModel;
use super::interpolation::{TetTris, VolPointInterpolation};
use super::motion::{Fates, Motion, MoveScratch};
use super::parcels::Parcels;
use super::settings::{Integration, Interpolation};
use super::track::TrackStats;

type V3 = Vector3<f64>;

/// A carrier field as the parcels see it: its interpolation scheme, cell values and (for
/// `cellPoint`) point values.
#[derive(Clone, Debug, Default)]
pub struct CarrierField<T> {
    /// `cell` or `cellPoint`.
    pub scheme: Option<Interpolation>,
    /// One value per cell.
    pub cells: Vec<T>,
    /// One value per mesh point (empty unless the scheme is `cellPoint`).
    pub points: Vec<T>,
}

impl<T: super::interpolation::FieldValue> CarrierField<T> {
    /// Sets the cell values and, for `cellPoint`, the point values from the cells and the boundary
    /// face values `patches` (one slice per patch; see [`VolPointInterpolation::interpolate`]).
    pub fn set(
        &mut self,
        scheme: Interpolation,
        vpi: &VolPointInterpolation,
        cells: &[T],
        patches: &[&[T]],
    ) -> FoamResult<()> {
        self.scheme = Some(scheme);
        self.cells.clear();
        self.cells.extend_from_slice(cells);
        if scheme == Interpolation::CellPoint {
            self.points.resize(vpi.n_points(), T::zero());
            vpi.interpolate(cells, patches, &mut self.points)?;
        } else {
            self.points.clear();
        }
        Ok(())
    }

    /// A uniform field read by `cell` interpolation (a frozen carrier).
    pub fn uniform(value: T, n_cells: usize) -> CarrierField<T> {
        CarrierField {
            scheme: Some(Interpolation::Cell),
            cells: vec![value; n_cells],
            points: Vec::new(),
        }
    }

    /// [`CarrierField::at`] with the parcel's tet triangle `tri` (`TetTris::tri_of`) looked up
    /// by the caller, once for several fields.
    #[inline]
    pub fn at_tri(&self, b: &super::track::Bary, tri: &[usize; 3]) -> T {
        match self.scheme {
            Some(Interpolation::CellPoint) => {
                let y = &b.coords;
                let pts = &self.points;
                self.cells[b.cell] * y[0]
                    + pts[tri[0]] * y[1]
                    + pts[tri[1]] * y[2]
                    + pts[tri[2]] * y[3]
            }
            _ => self.cells[b.cell],
        }
    }

    /// True if reading this field needs the parcel's tet triangle (`cellPoint`).
    #[inline]
    pub fn needs_tri(&self) -> bool {
        self.scheme == Some(Interpolation::CellPoint)
    }

    /// The value at a parcel in tet `b`.
    #[inline]
    pub fn at(&self, tris: &TetTris, b: &super::track::Bary) -> T {
        match self.scheme {
            Some(Interpolation::CellPoint) => {
                super::interpolation::cell_point(tris, &self.cells, &self.points, b)
            }
            _ => self.cells[b.cell],
        }
    }
}

/// The carrier as the forces read it during one cloud step: the previous step's fields (v1912
/// builds its interpolators when the step's tracking data is made, before the carrier solve).
#[derive(Clone, Debug, Default)]
pub struct CarrierState {
    /// Density (kg/m^3).
    pub rho: CarrierField<f64>,
    /// Velocity (m/s).
    pub u: CarrierField<V3>,
    /// Dynamic viscosity (Pa s).
    pub mu: CarrierField<f64>,
    /// Carrier volume fraction per cell, read by the dense-phase drag models (cell values, as
    /// v1912's drag models read `alphac[cell]`).
    pub alpha_c: Vec<f64>,
    /// DUc/Dt = ddt(Uc) + Uc & grad(Uc) (m/s^2), when a pressureGradient or virtualMass force needs
    /// it (v1912's `DUcDt`, interpolated with the scheme given for `DUcDt`).
    pub du_dt: Option<CarrierField<V3>>,
}

/// What the forces need besides the parcels: the force list and how velocities are integrated,
/// the carrier values, and whether the exchange is accumulated.
pub struct ParcelForces<'a> {
    /// The forces, in `particleForces` order.
    pub forces: &'a [ForceModel],
    /// `integrationSchemes.U`.
    pub integration: Integration,
    /// Gravity (m/s^2), for the gravity force.
    pub g: V3,
    /// The carrier values.
    pub carrier: &'a CarrierState,
    /// `solution.coupled`: exchange momentum with the carrier.
    pub coupled: bool,
    /// The coupled forces (drag, pressure gradient, virtual mass) act. v1912's MPPIC cloud switches
    /// them to `solution.coupled` after its first step's motion, so a one-way MPPIC cloud has no
    /// drag from its second step on; `--compat v1912` reproduces that.
    pub coupled_forces: bool,
    /// `solution.cellValueSourceCorrection`.
    pub cell_value_source_correction: bool,
    /// `constantProperties.rhoMin` (kg/m^3): the interpolated carrier density is clipped to it.
    pub rho_min: f64,
    /// The tet triangles, for cellPoint interpolation.
    pub tris: &'a TetTris<'a>,
    /// Cell volumes (m^3).
    pub cell_volumes: &'a [f64],
}

/// One sub-step's momentum exchange of one parcel with its cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contribution {
    /// The parcel (storage index during the move).
    pub parcel: u32,
    /// 0 for the injection move of a parcel injected in this step (v1912), 1 for the step's move.
    pub pass: u8,
    /// The cell (the parcel's cell after the sub-step's track, as v1912).
    pub cell: u32,
    /// nParticle times the particle's dUTrans (kg m/s).
    pub u_trans: V3,
    /// nParticle times the particle's Spu (kg).
    pub u_coeff: f64,
}

/// Scratch space of [`evolve`], reused across steps.
#[derive(Default)]
pub struct EvolveScratch {
    /// Per-block contributions.
    pub(crate) blocks: Vec<Vec<Contribution>>,
    /// Start of each parcel's contributions in the concatenated list.
    offsets: Vec<usize>,
    flat: Vec<Contribution>,
    /// The motion's own scratch.
    pub moves: MoveScratch,
}

/// An error naming the first parcel (storage index, `origId`, cell and position) whose velocity or
/// position is not finite: the step has become non-physical.
pub fn check_finite(p: &Parcels) -> FoamResult<()> {
    for i in 0..p.len() {
        let (u, x) = (p.u[i], p.x[i]);
        if !(u.iter().all(|v| v.is_finite()) && x.iter().all(|v| v.is_finite())) {
            return Err(crate::foam::FoamError::msg(format!(
                "parcel {i} (origId {}, cell {}, position ({} {} {})) has velocity ({} {} {}): the \
                 cloud step is not physical (time step too large for the forces, or a diverging \
                 carrier); stopped, the time directories written so far are complete",
                p.orig_id[i], p.cell[i], x.x, x.y, x.z, u.x, u.y, u.z
            )));
        }
    }
    Ok(())
}

/// Adds the recorded contributions to `sources`: injection moves first, then the step's moves,
/// each in the parcel order `order` (storage indices; `None`: storage order). Within a parcel its
/// sub-steps are added in the order they happened.
pub fn gather(
    scratch: &mut EvolveScratch,
    n_parcels: usize,
    order: Option<&[usize]>,
    sources: &mut Sources,
) {
    // Storage order with no injection moves (the default mode records none): the blocks already
    // hold the sub-steps parcel after parcel, in order, so they are added as they stand.
    if order.is_none() && scratch.blocks.iter().flatten().all(|c| c.pass == 1) {
        for c in scratch.blocks.iter().flatten() {
            sources.u_trans[c.cell as usize] += c.u_trans;
            sources.u_coeff[c.cell as usize] += c.u_coeff;
        }
        return;
    }
    scratch.flat.clear();
    for b in &scratch.blocks {
        scratch.flat.extend_from_slice(b);
    }
    scratch.offsets.clear();
    scratch.offsets.resize(n_parcels + 1, 0);
    for c in &scratch.flat {
        scratch.offsets[c.parcel as usize + 1] += 1;
    }
    for i in 0..n_parcels {
        scratch.offsets[i + 1] += scratch.offsets[i];
    }
    let flat = &scratch.flat;
    let offsets = &scratch.offsets;
    let mut add = |i: usize, pass: u8| {
        for c in &flat[offsets[i]..offsets[i + 1]] {
            if c.pass == pass {
                sources.u_trans[c.cell as usize] += c.u_trans;
                sources.u_coeff[c.cell as usize] += c.u_coeff;
            }
        }
    };
    for pass in 0..2u8 {
        match order {
            Some(o) => o.iter().for_each(|&i| add(i, pass)),
            None => (0..n_parcels).for_each(|i| add(i, pass)),
        }
    }
}

/// The hook of the MPPIC correction passes (damping, packing, isotropy; reference section 2.2,
/// steps 2-5), called once per step right after the linear track, with the forces switched off.
/// It may move parcels (`Motion::move_corrected`), change their velocities, and remove parcels by
/// setting `keep[i]` false; it must not touch `sources` (v1912 adds nothing to UTrans/UCoeff in
/// these passes).
pub struct CorrectionInput<'a, 't, 'm> {
    /// The motion (forces off in its own passes).
    pub motion: &'a mut Motion<'t, 'm>,
    /// The parcels after the linear track (leavers already removed).
    pub parcels: &'a mut Parcels,
    /// The step (s).
    pub dt: f64,
    /// The carrier values of this step.
    pub carrier: &'a CarrierState,
    /// Out: parcels to keep after the passes (filled by the passes when they move parcels).
    pub keep: &'a mut Vec<bool>,
    /// Fates of the passes' wall hits.
    pub fates: &'a mut Fates,
    /// Tracking counters.
    pub stats: &'a mut TrackStats,
    /// The motion's scratch.
    pub scratch: &'a mut MoveScratch,
}

/// A correction pass: given the step's state after the linear track.
pub type CorrectionHook<'h> = dyn FnMut(&mut CorrectionInput) -> FoamResult<()> + 'h;

/// Everything a step's cloud evolution reads besides the parcels.
pub struct EvolveInput<'a> {
    /// The step (s).
    pub dt: f64,
    /// Parcels `n_old..` were injected in this step.
    pub n_old: usize,
    /// Time between injection and the end of the step, per injected parcel (s).
    pub since_inj: &'a [f64],
    /// v1912's list order (storage indices in `origId` order), for v1912's summation order; `None`
    /// in the default mode.
    pub order: Option<&'a [usize]>,
}

/// One cloud step after injection: resets the sources, moves every parcel with all forces
/// (`tpLinearTrack`), gathers the momentum exchange into `sources` in a fixed order, removes the
/// parcels that left, runs the MPPIC correction passes (`corrections`; none yet: this is where
/// they go), then scales the sources by the relaxation coefficient `relax` (`scaleSources`).
#[allow(clippy::too_many_arguments)]
pub fn evolve(
    motion: &mut Motion,
    parcels: &mut Parcels,
    input: &EvolveInput,
    pf: &ParcelForces,
    relax: f64,
    sources: &mut Sources,
    corrections: Option<&mut CorrectionHook>,
    keep: &mut Vec<bool>,
    fates: &mut Fates,
    stats: &mut TrackStats,
    scratch: &mut EvolveScratch,
) -> FoamResult<()> {
    sources.reset();
    if pf.cell_value_source_correction && pf.coupled {
        motion.move_all_serial(
            parcels,
            input.dt,
            input.n_old,
            input.since_inj,
            input.order,
            pf,
            sources,
            keep,
            fates,
            stats,
            &mut scratch.moves,
        );
    } else {
        motion.move_all_forced(
            parcels,
            input.dt,
            input.n_old,
            input.since_inj,
            pf,
            keep,
            fates,
            stats,
            &mut scratch.moves,
            &mut scratch.blocks,
        );
        if pf.coupled {
            // The order is of the parcels as they were moved (before leavers are removed).
            gather(scratch, parcels.len(), input.order, sources);
        }
    }
    check_finite(parcels)?;
    if keep.iter().any(|k| !k) {
        parcels.retain(keep);
    }
    // ---- MPPIC correction passes go here (damping, packing, isotropy; forces off). ----
    if let Some(hook) = corrections {
        keep.clear();
        let mut ci = CorrectionInput {
            motion,
            parcels,
            dt: input.dt,
            carrier: pf.carrier,
            keep,
            fates,
            stats,
            scratch: &mut scratch.moves,
        };
        hook(&mut ci)?;
        let CorrectionInput { parcels, keep, .. } = ci;
        check_finite(parcels)?;
        if keep.len() == parcels.len() && keep.iter().any(|k| !k) {
            parcels.retain(keep);
        }
    }
    if pf.coupled {
        sources.scale(relax);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nan_velocity_is_an_error_naming_the_parcel() {
        let mut p = Parcels::default();
        for (id, u) in [
            (7, V3::new(0.0, 0.0, -1.0)),
            (9, V3::new(f64::NAN, 0.0, 0.0)),
        ] {
            p.push(super::super::parcels::Parcel {
                x: V3::new(0.5, 0.5, 0.5),
                coords: [0.25; 4],
                cell: 3,
                tet_face: 0,
                tet_pt: 1,
                u,
                d: 1e-3,
                rho: 2500.0,
                n_particle: 1.0,
                type_id: -1,
                orig_id: id,
            });
        }
        let e = check_finite(&p).unwrap_err().to_string();
        assert!(
            e.contains("parcel 1 (origId 9, cell 3") && e.contains("NaN"),
            "{e}"
        );
        p.u[1] = V3::zeros();
        assert!(check_finite(&p).is_ok());
    }

    #[test]
    fn gather_adds_injection_moves_first_then_in_the_given_order() {
        let c = |parcel: u32, pass: u8, cell: u32, x: f64| Contribution {
            parcel,
            pass,
            cell,
            u_trans: V3::new(x, 0.0, 0.0),
            u_coeff: x,
        };
        // Parcel 1 was injected in this step (pass 0 then 1); values whose sum depends on the
        // order: 1 + 1e-16 + 1e-16 differs from 1e-16 + 1e-16 + 1.
        let mut s = EvolveScratch {
            blocks: vec![
                vec![c(0, 1, 0, 1.0)],
                vec![c(1, 0, 0, 1e-16), c(1, 1, 0, 1e-16)],
            ],
            ..Default::default()
        };
        let mut src = Sources::new(1);
        gather(&mut s, 2, Some(&[1, 0]), &mut src);
        // Order: (1, pass 0), then pass 1 in order [1, 0]: 1e-16 + 1e-16 + 1.
        assert_eq!(src.u_coeff[0], (1e-16 + 1e-16) + 1.0);
        let mut src = Sources::new(1);
        gather(&mut s, 2, None, &mut src);
        // Pass 0 of parcel 1 first, then parcel 0's and parcel 1's pass-1 steps: 1e-16 + 1 + 1e-16.
        assert_eq!(src.u_coeff[0], (1e-16 + 1.0) + 1e-16);
        assert_eq!(src.u_trans[0].x, src.u_coeff[0]);
    }
}
