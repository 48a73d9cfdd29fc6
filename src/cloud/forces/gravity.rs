//! `gravity`: the weight less the buoyancy, Su = m g (1 - rho_c / rho_p). Not coupled: it is no
//! exchange with the carrier.

use nalgebra::Vector3;

use super::Particle;

/// Su (N) of gravity `g` (m/s^2) on particle `p`.
pub fn su(p: &Particle, g: Vector3<f64>) -> Vector3<f64> {
    p.mass * g * (1.0 - p.rho_c / p.rho_p)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A particle as dense as the carrier neither sinks nor rises; one twice as dense feels half
    /// its weight.
    #[test]
    fn buoyancy_takes_the_displaced_carrier() {
        let mut p = Particle::test(2.0, 1000.0);
        p.rho_c = 1000.0;
        let g = Vector3::new(0.0, -9.81, 0.0);
        assert_eq!(su(&p, g), Vector3::zeros());
        p.rho_p = 2000.0;
        assert!((su(&p, g) - Vector3::new(0.0, -9.81, 0.0)).norm() < 1e-14);
    }
}
