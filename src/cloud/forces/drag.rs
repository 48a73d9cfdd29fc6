//! Drag correlations: `sphereDrag`, `nonSphereDrag`, `WenYuDrag`, `ErgunWenYuDrag`,
//! `PlessisMasliyahDrag`. A drag force has only the implicit part Sp (kg/s) of `F = Sp (Uc - U)`.

use crate::constants::{ROOTVSMALL, SMALL};

use super::Particle;

/// A drag correlation.
#[derive(Clone, Debug, PartialEq)]
pub enum Drag {
    /// Single sphere (Putnam): CdRe = 24 (1 + Re^(2/3) / 6), 0.424 Re above Re = 1000.
    Sphere,
    /// Haider and Levenspiel's non-spherical particle correlation with sphericity `phi`; `a..d` are its
    /// coefficients, computed once from `phi`.
    NonSphere {
        /// Sphericity: surface of the volume-equivalent sphere over the particle's surface.
        phi: f64,
        /// Coefficients a, b, c, d of the correlation.
        coeffs: [f64; 4],
    },
    /// Wen and Yu, with the carrier volume fraction field named `alphac`.
    WenYu {
        /// Name of the carrier volume fraction field (e.g. `alpha.air`).
        alphac: String,
    },
    /// Ergun below a carrier volume fraction of 0.8, Wen and Yu above.
    ErgunWenYu {
        /// Name of the carrier volume fraction field.
        alphac: String,
    },
    /// Du Plessis and Masliyah.
    PlessisMasliyah {
        /// Name of the carrier volume fraction field.
        alphac: String,
    },
}

/// Wen and Yu's CdRe (also used by the Ergun and Plessis-Masliyah models' dilute branch).
fn cd_re_wen_yu(re: f64) -> f64 {
    if re > 1000.0 {
        0.44 * re
    } else {
        24.0 * (1.0 + 0.15 * re.powf(0.687))
    }
}

impl Drag {
    /// The non-sphere model for sphericity `phi`; `phi` outside (0, 1] is refused.
    pub fn non_sphere(phi: f64) -> Result<Drag, String> {
        if !(phi > 0.0 && phi <= 1.0) {
            return Err(format!(
                "nonSphereDrag: phi = {phi}; the sphericity must be greater than 0 and at most 1"
            ));
        }
        let (p2, p3) = (phi * phi, phi * phi * phi);
        let coeffs = [
            (2.3288 - 6.4581 * phi + 2.4486 * p2).exp(),
            0.0964 + 0.5565 * phi,
            (4.9050 - 13.8944 * phi + 18.4222 * p2 - 10.2599 * p3).exp(),
            (1.4681 + 12.2584 * phi - 20.7322 * p2 + 15.8855 * p3).exp(),
        ];
        Ok(Drag::NonSphere { phi, coeffs })
    }

    /// Name of the carrier volume-fraction field the model reads, if any.
    pub fn alphac_field(&self) -> Option<&str> {
        match self {
            Drag::WenYu { alphac }
            | Drag::ErgunWenYu { alphac }
            | Drag::PlessisMasliyah { alphac } => Some(alphac),
            Drag::Sphere | Drag::NonSphere { .. } => None,
        }
    }

    /// The implicit coefficient Sp (kg/s) of the drag on one particle.
    pub fn sp(&self, x: &Particle) -> f64 {
        let d2 = x.d * x.d;
        match self {
            Drag::Sphere => {
                let cd_re = if x.re > 1000.0 {
                    0.424 * x.re
                } else {
                    24.0 * (1.0 + 1.0 / 6.0 * x.re.powf(2.0 / 3.0))
                };
                x.mass * 0.75 * x.mu_c * cd_re / (x.rho_p * d2)
            }
            Drag::NonSphere {
                coeffs: [a, b, c, d],
                ..
            } => {
                let cd_re =
                    24.0 * (1.0 + a * x.re.powf(*b)) + x.re * c / (1.0 + d / (x.re + ROOTVSMALL));
                x.mass * 0.75 * x.mu_c * cd_re / (x.rho_p * d2)
            }
            Drag::WenYu { .. } => wen_yu(x),
            Drag::ErgunWenYu { .. } => {
                let a = x.alpha_c;
                if a < 0.8 {
                    (x.mass / x.rho_p) * (150.0 * (1.0 - a) / a + 1.75 * x.re) * x.mu_c / (a * d2)
                } else {
                    wen_yu(x)
                }
            }
            Drag::PlessisMasliyah { .. } => {
                let a = x.alpha_c;
                let c = (1.0 - a).cbrt();
                let one_c2 = 1.0 - c * c;
                let big_a = 26.8 * (a * a * a) / ((c * c) * (1.0 - c) * (one_c2 * one_c2) + SMALL);
                let big_b = (a * a) / (one_c2 * one_c2);
                (x.mass / x.rho_p) * (big_a * (1.0 - a) / a + big_b * x.re) * x.mu_c / (a * d2)
            }
        }
    }
}

/// Wen and Yu's Sp: the overall alpha_c exponent is -3.65.
fn wen_yu(x: &Particle) -> f64 {
    let a = x.alpha_c;
    (x.mass / x.rho_p) * 0.75 * cd_re_wen_yu(a * x.re) * x.mu_c * a.powf(-2.65) / (a * (x.d * x.d))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(re: f64, alpha_c: f64) -> Particle {
        Particle {
            mass: 2.0,
            d: 0.01,
            rho_p: 2500.0,
            re,
            mu_c: 1.8e-5,
            alpha_c,
            rho_c: 1.2,
        }
    }

    /// Stokes limit: Sp -> 3 pi mu d for a sphere of mass m = rho_p pi d^3 / 6.
    #[test]
    fn sphere_drag_tends_to_stokes() {
        let d = 1e-3;
        let rho_p = 2500.0;
        let mass = rho_p * std::f64::consts::PI * d * d * d / 6.0;
        let x = Particle {
            mass,
            d,
            rho_p,
            re: 1e-12,
            mu_c: 1e-3,
            alpha_c: 1.0,
            rho_c: 1e3,
        };
        let stokes = 3.0 * std::f64::consts::PI * 1e-3 * d;
        assert!((Drag::Sphere.sp(&x) / stokes - 1.0).abs() < 1e-7);
    }

    /// Values worked by hand from the correlations' published forms.
    #[test]
    fn correlations_match_their_formulas() {
        let x = input(10.0, 0.6);
        let base = 2.0 * 0.75 * 1.8e-5 / (2500.0 * 1e-4);
        let sphere = base * 24.0 * (1.0 + 10f64.powf(2.0 / 3.0) / 6.0);
        assert!((Drag::Sphere.sp(&x) / sphere - 1.0).abs() < 1e-14);
        let high = input(2000.0, 0.6);
        assert!((Drag::Sphere.sp(&high) / (base * 0.424 * 2000.0) - 1.0).abs() < 1e-14);
        // Wen-Yu at alpha 0.6: Re' = 6, alpha^-3.65 overall.
        let wy =
            base / 2500.0 * 2500.0 * 24.0 * (1.0 + 0.15 * 6f64.powf(0.687)) * 0.6f64.powf(-3.65);
        let m = Drag::WenYu {
            alphac: "alpha.air".into(),
        };
        assert!((m.sp(&x) / wy - 1.0).abs() < 1e-13);
        // Ergun below 0.8: (m / rho_p) (150 (1 - a) / a + 1.75 Re) mu / (a d^2).
        let ergun = 2.0 / 2500.0 * (150.0 * 0.4 / 0.6 + 17.5) * 1.8e-5 / (0.6 * 1e-4);
        let m = Drag::ErgunWenYu {
            alphac: "alpha.air".into(),
        };
        assert!((m.sp(&x) / ergun - 1.0).abs() < 1e-14);
        // ... and Wen-Yu above.
        let x9 = input(10.0, 0.9);
        let wy9 = base * 24.0 * (1.0 + 0.15 * 9f64.powf(0.687)) * 0.9f64.powf(-3.65);
        assert!((m.sp(&x9) / wy9 - 1.0).abs() < 1e-13);
        // Plessis-Masliyah at alpha 0.6.
        let c = 0.4f64.cbrt();
        let a = 26.8 * 0.216 / (c * c * (1.0 - c) * (1.0 - c * c).powi(2));
        let b = 0.36 / (1.0 - c * c).powi(2);
        let pm = 2.0 / 2500.0 * (a * 0.4 / 0.6 + b * 10.0) * 1.8e-5 / (0.6 * 1e-4);
        let m = Drag::PlessisMasliyah {
            alphac: "alpha.air".into(),
        };
        assert!((m.sp(&x) / pm - 1.0).abs() < 1e-12);
    }

    /// Haider-Levenspiel with phi = 1 is close to the sphere correlation at moderate Re.
    #[test]
    fn non_sphere_with_unit_sphericity_is_nearly_a_sphere() {
        let m = Drag::non_sphere(1.0).unwrap();
        let x = input(50.0, 1.0);
        let r = m.sp(&x) / Drag::Sphere.sp(&x);
        assert!((r - 1.0).abs() < 0.1, "ratio {r}");
        assert!(Drag::non_sphere(0.0).is_err());
        assert!(Drag::non_sphere(1.5).is_err());
    }
}
