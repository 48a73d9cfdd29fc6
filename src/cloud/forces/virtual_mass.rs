//! `virtualMass`: `Cvm` times the pressure-gradient force, Su = Cvm m (rho_c / rho_p) DUc/Dt, and
//! an added mass Cvm m rho_c / rho_p in the particle's effective mass (coupled).

use nalgebra::Vector3;

use super::Particle;

/// Su (N) on particle `p` where the carrier's DUc/Dt (m/s^2) is `du_dt`.
pub fn su(p: &Particle, du_dt: Vector3<f64>, cvm: f64) -> Vector3<f64> {
    p.mass * p.rho_c / p.rho_p * du_dt * cvm
}

/// The added mass (kg) of particle `p` (v1912's `massAdd`; it counts even when the coupled forces
/// are off).
pub fn mass_add(p: &Particle, cvm: f64) -> f64 {
    p.mass * p.rho_c / p.rho_p * cvm
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sphere's Cvm = 1/2: half the displaced carrier mass is added, and the force is half the
    /// pressure-gradient force.
    #[test]
    fn half_the_displaced_mass_for_a_sphere() {
        let mut p = Particle::test(3.0, 2500.0);
        p.rho_c = 1000.0;
        assert!((mass_add(&p, 0.5) - 0.6).abs() < 1e-15);
        let a = Vector3::new(0.0, 4.0, 0.0);
        let pg = super::super::pressure_gradient::su(&p, a);
        assert!((su(&p, a, 0.5) - pg * 0.5).norm() < 1e-14);
    }
}
