//! One particle and the carrier at its position: what every force reads.

/// One particle and the carrier at its position, as the forces read them.
#[derive(Clone, Copy, Debug)]
pub struct Particle {
    /// Mass of one particle (kg).
    pub mass: f64,
    /// Particle diameter (m).
    pub d: f64,
    /// Particle density (kg/m^3).
    pub rho_p: f64,
    /// Particle Reynolds number rho_c |U - Uc| d / mu_c.
    pub re: f64,
    /// Carrier dynamic viscosity (Pa s).
    pub mu_c: f64,
    /// Carrier volume fraction in the particle's cell (only the dense-phase drag correlations use
    /// it).
    pub alpha_c: f64,
    /// Carrier density (kg/m^3).
    pub rho_c: f64,
}

#[cfg(test)]
impl Particle {
    /// A particle of `mass` (kg) and density `rho_p` in water at rest (Re 0, alpha_c 1).
    pub(crate) fn test(mass: f64, rho_p: f64) -> Particle {
        Particle {
            mass,
            d: 1e-3,
            rho_p,
            re: 0.0,
            mu_c: 1e-3,
            alpha_c: 1.0,
            rho_c: 1e3,
        }
    }
}
