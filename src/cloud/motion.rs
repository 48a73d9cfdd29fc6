//! Moving parcels through a time step: sub-stepping, forces, velocity integration and walls.
//!
//! Two modes:
//! * [`Mode::Accurate`] (the default): each sub-step moves a parcel along the exact trajectory of
//!   constant acceleration, `s = U h + a h^2 / 2`, `U += a h`, so a parcel under gravity alone lands
//!   exactly on its parabola; each parcel is moved once per step, injected parcels for the part of the
//!   step after their injection.
//! * [`Mode::V1912`]: MPPICFoam v1912's `KinematicParcel::move` step for step (section 2.3 of
//!   `reference/mppicfoam-v1912.md`): move with the velocity at the start of the sub-step, then update
//!   it; parcels injected in a step are moved in the injection and again for the whole step.

use nalgebra::Vector3;

use super::parcels::Parcels;
use super::settings::{CloudSettings, Force, Interaction, PatchInteraction};
use super::track::{Bary, TrackStats, Tracker, rebound};

/// OpenFOAM's `SMALL`.
const SMALL: f64 = 1e-15;
/// OpenFOAM's `ROOTVSMALL`.
const ROOTVSMALL: f64 = 1e-150;

/// How parcels are integrated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// Exact for constant acceleration, each parcel moved once per step.
    #[default]
    Accurate,
    /// MPPICFoam v1912's integration, for regression against it.
    V1912,
}

/// Per-patch parcel fates, as MPPICFoam counts them.
#[derive(Clone, Debug, Default)]
pub struct Fates {
    /// Parcels escaped through each patch.
    pub n_escape: Vec<u64>,
    /// Mass escaped through each patch (kg).
    pub mass_escape: Vec<f64>,
    /// Parcels stuck on each patch.
    pub n_stick: Vec<u64>,
    /// Mass stuck on each patch (kg).
    pub mass_stick: Vec<f64>,
}

/// What the motion needs besides the parcels: the tracker, the per-patch interactions and the
/// carrier properties the forces use.
pub struct Motion<'t, 'm> {
    /// The tracker of the mesh.
    pub tracker: &'t Tracker<'m>,
    /// Interaction per patch.
    pub interaction: Vec<Interaction>,
    /// Wall patches.
    pub is_wall: Vec<bool>,
    /// `maxCo`.
    pub max_co: f64,
    /// Length scale of each cell, cbrt(V) (m).
    pub cell_length: Vec<f64>,
    /// Gravity (m/s^2), if the gravity force is on.
    pub gravity: Option<Vector3<f64>>,
    /// Carrier density (kg/m^3), uniform while the carrier is frozen.
    pub rho_c: f64,
    /// Integration mode.
    pub mode: Mode,
}

impl<'t, 'm> Motion<'t, 'm> {
    /// Prepares the motion of a cloud on the tracker's mesh.
    pub fn new(
        tracker: &'t Tracker<'m>,
        cell_volumes: &[f64],
        settings: &CloudSettings,
        g: Vector3<f64>,
        rho_c: f64,
        mode: Mode,
    ) -> Self {
        let mesh = tracker.mesh();
        let is_wall: Vec<bool> = mesh.patches.iter().map(|p| p.kind == "wall").collect();
        let interaction = mesh
            .patches
            .iter()
            .zip(&is_wall)
            .map(|(p, &w)| match &settings.interaction {
                PatchInteraction::None => Interaction::None,
                pi => pi.for_patch(&p.name, w),
            })
            .collect();
        Motion {
            tracker,
            interaction,
            is_wall,
            max_co: settings.max_co,
            cell_length: cell_volumes.iter().map(|v| v.cbrt()).collect(),
            gravity: settings.forces.contains(&Force::Gravity).then_some(g),
            rho_c,
            mode,
        }
    }

    /// The acceleration of a parcel of density `rho_p` from the non-coupled forces (m/s^2).
    fn accel(&self, rho_p: f64) -> Vector3<f64> {
        match self.gravity {
            Some(g) => g * (1.0 - self.rho_c / rho_p),
            None => Vector3::zeros(),
        }
    }

    /// Applies a boundary hit to velocity `u`: returns `(keep, active, new velocity)`, counting fates.
    fn hit_patch(
        &self,
        patch: usize,
        normal: Vector3<f64>,
        u: Vector3<f64>,
        mass: f64,
        fates: &mut Fates,
    ) -> (bool, bool, Vector3<f64>) {
        let mesh = self.tracker.mesh();
        let kind = mesh.patches.get(patch).map_or("patch", |p| p.kind.as_str());
        match self
            .interaction
            .get(patch)
            .copied()
            .unwrap_or(Interaction::None)
        {
            Interaction::Rebound { e, mu } => (true, true, rebound(u, normal, e, mu)),
            Interaction::Stick => {
                fates.n_stick[patch] += 1;
                fates.mass_stick[patch] += mass;
                (true, false, Vector3::zeros())
            }
            Interaction::Escape => {
                fates.n_escape[patch] += 1;
                fates.mass_escape[patch] += mass;
                (false, false, Vector3::zeros())
            }
            Interaction::None => match kind {
                "symmetry" | "symmetryPlane" => (true, true, u - 2.0 * u.dot(&normal) * normal),
                "wall" => (true, true, u),
                _ => {
                    if let Some(n) = fates.n_escape.get_mut(patch) {
                        *n += 1;
                        fates.mass_escape[patch] += mass;
                    }
                    (false, false, u)
                }
            },
        }
    }

    /// Moves parcel `i` for `trackTime` `dt` (s), from step fraction `sf0` (v1912 mode; 0 for a normal
    /// move). Returns false if the parcel leaves the domain.
    #[allow(clippy::too_many_arguments)]
    pub fn move_parcel(
        &self,
        p: &mut Parcels,
        i: usize,
        dt: f64,
        sf0: f64,
        fates: &mut Fates,
        stats: &mut TrackStats,
    ) -> bool {
        let mut b = Bary {
            coords: p.coords[i],
            cell: p.cell[i],
            tet_face: p.tet_face[i],
            tet_pt: p.tet_pt[i],
            face: None,
            step_fraction: sf0,
        };
        let keep = match self.mode {
            Mode::V1912 => self.move_v1912(p, i, &mut b, dt, fates, stats),
            Mode::Accurate => self.move_accurate(p, i, &mut b, dt, fates, stats),
        };
        p.coords[i] = b.coords;
        p.cell[i] = b.cell;
        p.tet_face[i] = b.tet_face;
        p.tet_pt[i] = b.tet_pt;
        p.x[i] = self.tracker.position(&b);
        keep
    }

    /// v1912's `hitFace` for a parcel standing on a face: crosses an internal face, applies the patch
    /// interaction on a boundary face. Returns false if the parcel leaves the domain.
    fn hit_face(&self, p: &mut Parcels, i: usize, b: &mut Bary, fates: &mut Fates) -> bool {
        let Some(face) = b.face else {
            return true;
        };
        if self.tracker.on_internal_face(b) {
            self.tracker.cross_internal_face(b);
            return true;
        }
        let patch = self.tracker.patch_of_face(face).unwrap_or(usize::MAX);
        let n = self.tracker.tri_normal(b);
        let (keep, active, u) = self.hit_patch(patch, n, p.u[i], p.parcel_mass(i), fates);
        p.u[i] = u;
        p.active[i] = active;
        keep
    }

    /// v1912's `KinematicParcel::move` with `stepFraction` starting at `b.step_fraction`.
    fn move_v1912(
        &self,
        p: &mut Parcels,
        i: usize,
        b: &mut Bary,
        dt: f64,
        fates: &mut Fates,
        stats: &mut TrackStats,
    ) -> bool {
        let a = self.accel(p.rho[i]);
        let mut guard = 0usize;
        while b.step_fraction < 1.0 {
            guard += 1;
            if guard > 100_000 {
                break;
            }
            let s = dt * p.u[i];
            let l = self.cell_length[b.cell];
            let f = (1.0 - b.step_fraction)
                .min(self.max_co)
                .min(self.max_co * l / (SMALL * l).max(s.norm()));
            let sf0 = b.step_fraction;
            if p.active[i] {
                self.tracker.track_to_face_stats(b, f * s, f, stats);
            } else {
                b.step_fraction += f;
            }
            let h = (b.step_fraction - sf0) * dt;
            if h > ROOTVSMALL {
                // Euler with no coupled force: dtEff = dt, U += a dt.
                p.u[i] += a * h;
            }
            p.age[i] += h;
            if !self.hit_face(p, i, b, fates) {
                return false;
            }
        }
        true
    }

    /// Exact constant-acceleration sub-steps; a wall hit at a fraction of the chord is taken at that
    /// fraction of the sub-step.
    fn move_accurate(
        &self,
        p: &mut Parcels,
        i: usize,
        b: &mut Bary,
        dt: f64,
        fates: &mut Fates,
        stats: &mut TrackStats,
    ) -> bool {
        let a = self.accel(p.rho[i]);
        let mut t = 0.0;
        let mut guard = 0usize;
        while dt - t > 1e-12 * dt && guard < 100_000 {
            guard += 1;
            let mut h = dt - t;
            let u = p.u[i];
            if !p.active[i] {
                p.age[i] += h;
                break;
            }
            let l = self.cell_length[b.cell];
            // Limit the sub-step so the chord crosses at most maxCo of a cell.
            for _ in 0..3 {
                let s = u * h + 0.5 * h * h * a;
                let ls = s.norm();
                if ls <= self.max_co * l {
                    break;
                }
                h *= self.max_co * l / ls;
            }
            let s = u * h + 0.5 * h * h * a;
            let r = self.tracker.track(b, s, h / dt, stats);
            let done = if r == 0.0 { h } else { (1.0 - r) * h };
            t += done;
            p.age[i] += done;
            p.u[i] = u + a * done;
            if r > 0.0 && !self.hit_face(p, i, b, fates) {
                return false;
            }
        }
        true
    }
}
