//! The cloud's momentum source on the carrier, and how the default mode makes the carrier receive
//! what the parcels lose.
//!
//! v1912's semi-implicit source (`KinematicCloud::SU`: `UTrans/Vdt - Sp(UCoeff/Vdt, U) +
//! UCoeff/Vdt U`, DPMFoam: the explicit part `cloudVolSUSu` to the pressure equation's faces, the
//! diagonal to UcEqn) loses momentum between the phases in two ways:
//!
//! * The carrier gets the drag at its new velocity U_new while the parcels felt it at the step's
//!   start U_old: per cell and step it receives `UCoeff/dt (U_old - U_new)` more than the parcels
//!   lost. Where parcels move through the cells (the carrier decelerates where they arrive) this
//!   does not average out: 2.7 % of the drag in the periodic riser (about 4 % of its wall
//!   friction).
//! * The face forces interpolate `rAUc cloudVolSUSu` and divide by the interpolated `rAUc`: a face
//!   leans to the cell of larger 1/A, so the forces the cells get back by `reconstruct` do not add
//!   up to the cloud's; and the explicit partner `UCoeff/Vdt U_old` of the implicit diagonal is
//!   spread over the faces while the diagonal acts in the cell, so the two no longer cancel where
//!   U_new = U_old. A parcel as heavy as its cell's fluid, crossing a periodic box, gives the
//!   carrier 55 % of its loss (12 % at ten times; tests/cloud_cyclic.rs).
//!
//! With `sourceTerms { conservative true; }` (coarsefoam's extension; the default mode only, v1912
//! ignores it: [`crate::compat::Quirks::semi_implicit_drag_unbalanced`]) the partner stays in the
//! cell's equation beside its diagonal, only the rest (UTrans/Vdt) goes to the faces, interpolated
//! as a force density and multiplied by `rAUcf` (as v1912 does with gravity), and the first
//! difference, reversed, is added to the next step's explicit source (the carry), so that over a run
//! the carrier receives what the parcels lost up to the last step's difference and PISO's own
//! round-off. The carry is restart state ([`super::restart`]). Not the default: on MPPICFoam's
//! column (a dense air-fluidized bed, UCoeff/dt thousands of times the cell's fluid inertia) it
//! stops at 0.57 s, the bed top's UTrans moved to faces with the freeboard's 1/A pushing the
//! freeboard; without the keyword the coupling is v1912's.

use super::{CouplingCarry, Flow, V3};
use crate::field::{FvMesh, SurfaceField};
use crate::fv::fvc;
use crate::fv::source::CarrierSource;

impl CouplingCarry {
    /// A carry the case may enable, with nothing carried yet (the default mode's).
    pub(super) fn new() -> Self {
        CouplingCarry {
            allowed: true,
            ..Default::default()
        }
    }
}

impl Flow {
    /// Sets the cloud's source for the coming step of length `dt` (`None` for no coupling); in the
    /// default mode its explicit part loses the diagonal's partner (kept for the cell's equation)
    /// and gains the last step's difference.
    pub fn set_cloud_source(&mut self, mesh: &FvMesh, source: Option<&CarrierSource>, dt: f64) {
        let Some(s) = source else {
            self.cloud_source = None;
            self.carry.diag.clear();
            return;
        };
        let mut s = s.clone();
        self.carry.enabled = self.carry.allowed && s.conservative;
        if self.carry.enabled {
            let carried = self.coupling_impulse();
            self.carry.restored = None;
            self.carry.u_at_source.clone_from(&self.u.internal);
            self.carry.diag.clone_from(&s.diag);
            self.carry.dt = dt;
            self.carry.pair = self
                .u
                .internal
                .iter()
                .zip(&s.diag)
                .map(|(u, d)| u * -d)
                .collect();
            for (c, su) in s.su.iter_mut().enumerate() {
                *su -= self.carry.pair[c] * (s.rho_c / mesh.v[c]);
                if let Some(i) = &carried {
                    *su += i[c] * (s.rho_c / (mesh.v[c] * dt));
                }
            }
        }
        self.cloud_source = Some(s);
    }

    /// The impulse per cell (m^4/s, kinematic, volume-integrated) the carrier received beyond the
    /// parcels' loss in the last coupled step, reversed: `UCoeff/rho_c (U_now - U_old)`; `None`
    /// before the first coupled step.
    pub(super) fn coupling_impulse(&self) -> Option<Vec<V3>> {
        if let Some(r) = &self.carry.restored {
            return Some(r.clone());
        }
        if self.carry.diag.len() != self.u.internal.len() {
            return None;
        }
        let dt = self.carry.dt;
        Some(
            self.u
                .internal
                .iter()
                .zip(&self.carry.u_at_source)
                .zip(&self.carry.diag)
                .map(|((u, u0), d)| (u - u0) * (-d * dt))
                .collect(),
        )
    }

    /// Gives the carry the impulse written by a restart state (one vector per cell).
    pub(super) fn restore_coupling_impulse(&mut self, impulse: Vec<V3>) {
        self.carry.restored = Some(impulse);
    }
}

/// The default mode's face forces of the cloud: `rAUcf (cloudVolSUSu / rhoc)_f . S_f`.
pub(super) fn conservative_face_forces(
    mesh: &FvMesh,
    cs: &CarrierSource,
    r_au_f: &SurfaceField,
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let cell: Vec<V3> = cs.su.iter().map(|s| s / cs.rho_c).collect();
    let (mut fi, mut fb) = face_fluxes(mesh, &cell);
    for (x, r) in fi.iter_mut().zip(&r_au_f.internal) {
        *x *= r;
    }
    for (p, rp) in fb.iter_mut().zip(&r_au_f.patches) {
        for (x, r) in p.iter_mut().zip(rp) {
            *x *= r;
        }
    }
    (fi, fb)
}

/// `(rAUc cloudVolSUSu / rhoc)_f . S_f` (v1912's face forces).
pub(super) fn cloud_face_forces(
    mesh: &FvMesh,
    cs: &crate::fv::source::CarrierSource,
    r_au: &[f64],
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let cell: Vec<V3> = cs
        .su
        .iter()
        .zip(r_au)
        .map(|(s, r)| s * *r / cs.rho_c)
        .collect();
    face_fluxes(mesh, &cell)
}

/// `cell_f . S_f` of a cell vector field: linear on internal faces; on the patches the cell value
/// (cloudVolSUSu is zeroGradient, rAUc extrapolated), reflected half-way on symmetry patches
/// (their constraint evaluation) and interpolated across cyclic ones.
fn face_fluxes(mesh: &FvMesh, cell: &[V3]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let fi = (0..mesh.n_internal)
        .map(|f| {
            let w = mesh.weights[f];
            let v = cell[mesh.owner[f] as usize] * w + cell[mesh.neighbour[f] as usize] * (1.0 - w);
            v.dot(&mesh.sf[f])
        })
        .collect();
    let fb = mesh
        .patches
        .iter()
        .map(|p| {
            let coupled = fvc::coupled_face_values(p, cell);
            (0..p.size)
                .map(|i| {
                    let c = cell[p.face_cells[i] as usize];
                    let v = match (&coupled, p.kind.as_str()) {
                        (Some(cv), _) => cv[i],
                        (None, "symmetry" | "symmetryPlane") => {
                            let n = p.nf[i];
                            (c + (c - n * (2.0 * n.dot(&c)))) / 2.0
                        }
                        _ => c,
                    };
                    v.dot(&mesh.sf[p.start + i])
                })
                .collect()
        })
        .collect();
    (fi, fb)
}
