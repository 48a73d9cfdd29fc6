//! The motion of a run, set up once: the patch interactions, the cell lengths, gravity and the
//! velocity integration its quirks choose (exact.rs or v1912.rs).

use nalgebra::Vector3;

use super::budget::WorkBudget;
use super::exact::Exact;
use super::reduced::Reduced;
use super::track::Tracker;
use super::v1912::V1912;
use super::{Integrate, Motion};
use crate::cloud::settings::{CloudSettings, Force, Interaction, PatchInteraction};
use crate::compat::{Mode, Quirks};
use crate::foam::FoamResult;

/// The integration of a run with `quirks`: v1912's with [`Quirks::explicit_sub_steps`], else the
/// exact one.
pub fn integration_for(quirks: &Quirks) -> &'static dyn Integrate {
    if quirks.explicit_sub_steps {
        &V1912
    } else {
        &Exact
    }
}

impl<'t, 'm> Motion<'t, 'm> {
    /// Prepares the motion of a cloud on the tracker's mesh (refuses wedge meshes, see
    /// [`Reduced::from_mesh`]).
    pub fn new(
        tracker: &'t Tracker<'m>,
        cell_volumes: &[f64],
        settings: &CloudSettings,
        g: Vector3<f64>,
        rho_c: f64,
        mode: Mode,
    ) -> FoamResult<Self> {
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
        Ok(Motion {
            tracker,
            interaction,
            is_wall,
            max_co: settings.max_co,
            cell_length: cell_volumes.iter().map(|v| v.cbrt()).collect(),
            gravity: settings.forces.contains(&Force::Gravity).then_some(g),
            rho_c,
            integration: integration_for(&mode.quirks()),
            quirks: mode.quirks(),
            reduced: Reduced::from_mesh(mesh)?,
            budget: WorkBudget::default(),
        })
    }
}
