//! `pressureGradient`: the carrier's acceleration acting on the carrier volume the particle
//! displaces, Su = m (rho_c / rho_p) DUc/Dt (coupled).

use nalgebra::Vector3;

use super::Particle;

/// Su (N) on particle `p` where the carrier's DUc/Dt (m/s^2) is `du_dt`.
pub fn su(p: &Particle, du_dt: Vector3<f64>) -> Vector3<f64> {
    p.mass * p.rho_c / p.rho_p * du_dt
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The force is the displaced carrier mass times the carrier's acceleration.
    #[test]
    fn displaced_mass_times_acceleration() {
        let mut p = Particle::test(3.0, 2500.0);
        p.rho_c = 1000.0;
        let f = su(&p, Vector3::new(2.0, 0.0, -1.0));
        // displaced mass 3 * 1000 / 2500 = 1.2 kg
        assert!((f - Vector3::new(2.4, 0.0, -1.2)).norm() < 1e-14);
    }
}
