//! The momentum source a dispersed phase puts into the carrier's equations, in the form the
//! carrier's solver reads it (the cloud fills it, the flow consumes it; neither knows the other).

use nalgebra::Vector3;

/// The cloud's momentum source in the carrier's (kinematic) momentum equation, as v1912's DPMFoam
/// builds it (`KinematicCloud::SU`, `cloudVolSUSu`, `(1/rhoc)*cloudSU`) in its order of operations.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CarrierSource {
    /// cloudVolSUSu: the explicit force density per cell (N/m^3), which DPMFoam moves into the
    /// face forces of the pressure equation.
    pub su: Vec<Vector3<f64>>,
    /// What `(1/rho_c) cloudSU` puts on the momentum matrix diagonal per cell (m^3/s, volume
    /// integrated; the equation `UcEqn == (1/rho_c) cloudSU` subtracts it).
    pub diag: Vec<f64>,
    /// Carrier density (kg/m^3), dividing cloudVolSUSu in the face forces.
    pub rho_c: f64,
    /// The case asks for the conserving coupling (`sourceTerms.conservative`, coarsefoam's
    /// extension; `flow::coupling`).
    pub conservative: bool,
}
