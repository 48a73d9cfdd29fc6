//! MPPIC sub-model closures, as v1912 evaluates them: particle stress, correction limiting and
//! collision time scales. These are the per-value formulas; the packing, damping and isotropy models
//! apply them to the averaged fields (volume fraction, density, velocity variance, radius, frequency).
//!
//! Dictionaries (inside `<model>Coeffs` of `kinematicCloudProperties`):
//!
//! | dictionary | `type` | keys |
//! |---|---|---|
//! | `particleStressModel` | `HarrisCrighton` | `alphaPacked`, `pSolid`, `beta`, `eps` |
//! | | `Lun` | `alphaPacked`, `e`, `eps` (no dtau/dalpha: explicit packing only) |
//! | | `exponential` | `alphaPacked`, `preExp`, `expMax`, `g0` |
//! | `correctionLimitingMethod` | `noCorrection`, `absolute`, `relative` | `e` (absolute, relative) |
//! | `timeScaleModel` | `equilibrium`, `nonEquilibrium`, `isotropic` | `alphaPacked`, `e` |

use nalgebra::Vector3;

use crate::constants::SMALL;
use crate::foam::{Dict, FoamError, FoamResult};

/// A particle normal stress closure tau(alpha) (Pa), alpha the particle volume fraction.
#[derive(Clone, Debug, PartialEq)]
pub enum StressModel {
    /// Harris and Crighton: tau = pSolid alpha^beta / max(alphaPacked - alpha, max(eps (1 - alpha), SMALL)).
    HarrisCrighton {
        /// Close-packed volume fraction.
        alpha_packed: f64,
        /// Stress scale (Pa).
        p_solid: f64,
        /// Exponent.
        beta: f64,
        /// Regularisation of the denominator near packing.
        eps: f64,
    },
    /// Lun et al.'s kinetic-theory stress; v1912 has no derivative for it.
    Lun {
        /// Close-packed volume fraction.
        alpha_packed: f64,
        /// Restitution coefficient.
        e: f64,
        /// Regularisation of the radial distribution function.
        eps: f64,
    },
    /// dtau/dalpha = g0 min(exp(preExp (alpha - alphaPacked)), expMax); tau = dtau/dalpha / preExp.
    Exponential {
        /// Close-packed volume fraction.
        alpha_packed: f64,
        /// Exponent coefficient.
        pre_exp: f64,
        /// Upper bound of the exponential.
        exp_max: f64,
        /// Stress scale (Pa).
        g0: f64,
    },
}

impl StressModel {
    /// Reads a `particleStressModel` dictionary.
    pub fn read(dict: &Dict) -> FoamResult<StressModel> {
        let alpha_packed = dict.scalar("alphaPacked")?;
        Ok(match dict.word("type")? {
            "HarrisCrighton" => StressModel::HarrisCrighton {
                alpha_packed,
                p_solid: dict.scalar("pSolid")?,
                beta: dict.scalar("beta")?,
                eps: dict.scalar("eps")?,
            },
            "Lun" => StressModel::Lun {
                alpha_packed,
                e: dict.scalar("e")?,
                eps: dict.scalar("eps")?,
            },
            "exponential" => StressModel::Exponential {
                alpha_packed,
                pre_exp: dict.scalar("preExp")?,
                exp_max: dict.scalar("expMax")?,
                g0: dict.scalar("g0")?,
            },
            other => {
                return Err(FoamError::at(
                    &dict.require("type")?.pos,
                    format!(
                        "unknown particle stress model `{other}`; accepted: HarrisCrighton, Lun, exponential"
                    ),
                ));
            }
        })
    }

    /// The close-packed volume fraction.
    pub fn alpha_packed(&self) -> f64 {
        match self {
            StressModel::HarrisCrighton { alpha_packed, .. }
            | StressModel::Lun { alpha_packed, .. }
            | StressModel::Exponential { alpha_packed, .. } => *alpha_packed,
        }
    }

    /// Particle stress (Pa) at volume fraction `alpha`, particle density `rho` (kg/m^3) and velocity
    /// variance `u_sqr` (m^2/s^2).
    pub fn tau(&self, alpha: f64, rho: f64, u_sqr: f64) -> f64 {
        match *self {
            StressModel::HarrisCrighton { p_solid, beta, .. } => {
                p_solid * alpha.powf(beta) / self.hc_denominator(alpha)
            }
            StressModel::Lun {
                alpha_packed,
                e,
                eps,
            } => {
                let g0 = 0.6
                    / (1.0 - (alpha / alpha_packed).powf(1.0 / 3.0))
                        .max((eps * (1.0 - alpha)).max(SMALL));
                let gt = u_sqr / 3.0;
                alpha * rho * (1.0 + alpha * (1.0 + e) * g0) * gt
            }
            StressModel::Exponential { pre_exp, .. } => {
                self.d_tau_d_alpha(alpha, rho, u_sqr).unwrap_or(0.0) / pre_exp
            }
        }
    }

    /// d tau / d alpha (Pa), `None` for Lun (v1912 has none, so the implicit packing model refuses it).
    pub fn d_tau_d_alpha(&self, alpha: f64, _rho: f64, _u_sqr: f64) -> Option<f64> {
        match *self {
            StressModel::HarrisCrighton { p_solid, beta, .. } => {
                let d = self.hc_denominator(alpha);
                Some(p_solid * alpha.powf(beta) / d * (beta / alpha + 1.0 / d))
            }
            StressModel::Lun { .. } => None,
            StressModel::Exponential {
                alpha_packed,
                pre_exp,
                exp_max,
                g0,
            } => Some(g0 * (pre_exp * (alpha - alpha_packed)).exp().min(exp_max)),
        }
    }

    /// Harris-Crighton's regularised distance to packing.
    fn hc_denominator(&self, alpha: f64) -> f64 {
        match *self {
            StressModel::HarrisCrighton {
                alpha_packed, eps, ..
            } => (alpha_packed - alpha).max((eps * (1.0 - alpha)).max(SMALL)),
            _ => 1.0,
        }
    }
}

/// Limits a packing velocity correction.
#[derive(Clone, Debug, PartialEq)]
pub enum CorrectionLimiting {
    /// The correction as computed.
    NoCorrection,
    /// Bounded by (1 + e) times the relative velocity, rescaled to the parcel's speed.
    Absolute {
        /// Restitution coefficient.
        e: f64,
    },
    /// Bounded by (1 + e) times the relative velocity.
    Relative {
        /// Restitution coefficient.
        e: f64,
    },
}

/// Component-wise: the value of smaller magnitude, `b` on ties (v1912's minMod, no sign test).
fn min_mod(a: Vector3<f64>, b: Vector3<f64>) -> Vector3<f64> {
    Vector3::from_fn(|i, _| if a[i].abs() < b[i].abs() { a[i] } else { b[i] })
}

impl CorrectionLimiting {
    /// Reads a `correctionLimitingMethod` dictionary.
    pub fn read(dict: &Dict) -> FoamResult<CorrectionLimiting> {
        Ok(match dict.word("type")? {
            "noCorrection" => CorrectionLimiting::NoCorrection,
            "absolute" => CorrectionLimiting::Absolute {
                e: dict.scalar("e")?,
            },
            "relative" => CorrectionLimiting::Relative {
                e: dict.scalar("e")?,
            },
            other => {
                return Err(FoamError::at(
                    &dict.require("type")?.pos,
                    format!(
                        "unknown correction limiting method `{other}`; accepted: noCorrection, absolute, relative"
                    ),
                ));
            }
        })
    }

    /// The limited correction of `du` for a parcel of velocity `u_p` where the mean particle velocity is
    /// `u_mean` (all m/s).
    pub fn limited(
        &self,
        u_p: Vector3<f64>,
        du: Vector3<f64>,
        u_mean: Vector3<f64>,
    ) -> Vector3<f64> {
        match *self {
            CorrectionLimiting::NoCorrection => du,
            CorrectionLimiting::Absolute { e } => {
                let rel = u_p - u_mean;
                let scale = u_p.norm() / rel.norm().max(SMALL);
                min_mod(du, rel.map(|x| -(1.0 + e) * x * scale))
            }
            CorrectionLimiting::Relative { e } => {
                let rel = u_p - u_mean;
                min_mod(du, rel.map(|x| -(1.0 + e) * x))
            }
        }
    }
}

/// A collision time-scale model: 1/tau (1/s) from the averaged fields.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeScale {
    /// Which model.
    pub kind: TimeScaleKind,
    /// Close-packed volume fraction.
    pub alpha_packed: f64,
    /// Restitution coefficient.
    pub e: f64,
}

/// The time-scale models of v1912.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeScaleKind {
    /// a alpha sqrt(u^2) / r32 with a = 16 / sqrt(3 pi) (1 - e^2) / 4.
    Equilibrium,
    /// a f with a = 8 sqrt(2) / (3 pi) (1 - e^2) / 4.
    NonEquilibrium,
    /// a f with a = 8 sqrt(2) / (5 pi) (3 - e)(1 + e) / 4.
    Isotropic,
}

impl TimeScale {
    /// Reads a `timeScaleModel` dictionary.
    pub fn read(dict: &Dict) -> FoamResult<TimeScale> {
        let kind = match dict.word("type")? {
            "equilibrium" => TimeScaleKind::Equilibrium,
            "nonEquilibrium" => TimeScaleKind::NonEquilibrium,
            "isotropic" => TimeScaleKind::Isotropic,
            other => {
                return Err(FoamError::at(
                    &dict.require("type")?.pos,
                    format!(
                        "unknown time scale model `{other}`; accepted: equilibrium, nonEquilibrium, isotropic"
                    ),
                ));
            }
        };
        Ok(TimeScale {
            kind,
            alpha_packed: dict.scalar("alphaPacked")?,
            e: dict.scalar("e")?,
        })
    }

    /// The model constant. (v1912 keeps it in a function-local static set by the first call, so two
    /// models of one type with different `e` in one run share the first one's; here each has its own.)
    pub fn a(&self) -> f64 {
        let pi = std::f64::consts::PI;
        let e = self.e;
        match self.kind {
            TimeScaleKind::Equilibrium => 16.0 / (3.0 * pi).sqrt() * 0.25 * (1.0 - e * e),
            TimeScaleKind::NonEquilibrium => 8.0 * 2f64.sqrt() / (3.0 * pi) * 0.25 * (1.0 - e * e),
            TimeScaleKind::Isotropic => {
                8.0 * 2f64.sqrt() / (5.0 * pi) * 0.25 * (3.0 - e) * (1.0 + e)
            }
        }
    }

    /// 1/tau (1/s) at volume fraction `alpha`, Sauter radius `r32` (m), velocity variance `u_sqr`
    /// (m^2/s^2) and collision frequency `f` (1/s).
    pub fn one_by_tau(&self, alpha: f64, r32: f64, u_sqr: f64, f: f64) -> f64 {
        let a = self.a();
        let ap = self.alpha_packed;
        match self.kind {
            TimeScaleKind::Equilibrium => {
                a * alpha * u_sqr.max(0.0).sqrt() / r32.max(SMALL) * ap / (ap - alpha).max(SMALL)
            }
            TimeScaleKind::NonEquilibrium | TimeScaleKind::Isotropic => {
                a * f * ap / (ap - alpha).max(SMALL)
            }
        }
    }
}

/// The relaxation damping correction: (u_mean - u_p) x / (x + 2) with x = dt / tau.
pub fn relaxation_correction(
    u_p: Vector3<f64>,
    u_mean: Vector3<f64>,
    dt_by_tau: f64,
) -> Vector3<f64> {
    (u_mean - u_p) * dt_by_tau / (dt_by_tau + 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foam;

    fn dict(text: &str) -> Dict {
        foam::parse_str(text, None).unwrap().body
    }

    #[test]
    fn harris_crighton_and_its_derivative() {
        let m = StressModel::read(&dict(
            "type HarrisCrighton; alphaPacked 0.6; pSolid 10; beta 2; eps 1e-7;",
        ))
        .unwrap();
        // Away from packing: tau = 10 a^2 / (0.6 - a).
        let a = 0.3;
        assert!((m.tau(a, 0.0, 0.0) - 10.0 * 0.09 / 0.3).abs() < 1e-13);
        // The derivative agrees with a central difference.
        let h = 1e-6;
        let fd = (m.tau(a + h, 0.0, 0.0) - m.tau(a - h, 0.0, 0.0)) / (2.0 * h);
        let d = m.d_tau_d_alpha(a, 0.0, 0.0).unwrap();
        assert!((d / fd - 1.0).abs() < 1e-8, "{d} {fd}");
        // Beyond packing the eps branch bounds the denominator.
        let m2 = StressModel::read(&dict(
            "type HarrisCrighton; alphaPacked 0.6; pSolid 10; beta 2; eps 1e-2;",
        ))
        .unwrap();
        assert!((m2.tau(0.7, 0.0, 0.0) - 10.0 * 0.49 / (1e-2 * 0.3)).abs() < 1e-9);
    }

    #[test]
    fn exponential_and_lun() {
        let m = StressModel::read(&dict(
            "type exponential; alphaPacked 0.6; preExp 500; expMax 1000; g0 1;",
        ))
        .unwrap();
        assert!((m.d_tau_d_alpha(0.59, 0.0, 0.0).unwrap() - (-5f64).exp()).abs() < 1e-15);
        assert_eq!(m.d_tau_d_alpha(0.7, 0.0, 0.0), Some(1000.0));
        assert!((m.tau(0.59, 0.0, 0.0) - (-5f64).exp() / 500.0).abs() < 1e-17);
        let l = StressModel::read(&dict("type Lun; alphaPacked 0.6; e 0.9; eps 0.01;")).unwrap();
        assert!(l.d_tau_d_alpha(0.3, 1.0, 1.0).is_none());
        // g0 = 0.6 / (1 - (0.5)^(1/3)); tau = a rho (1 + a (1 + e) g0) u^2 / 3.
        let g0 = 0.6 / (1.0 - 0.5f64.cbrt());
        let want = 0.3 * 2500.0 * (1.0 + 0.3 * 1.9 * g0) * 0.04 / 3.0;
        assert!((l.tau(0.3, 2500.0, 0.04) / want - 1.0).abs() < 1e-12);
    }

    #[test]
    fn limiting_takes_the_smaller_component() {
        let abs = CorrectionLimiting::Absolute { e: 0.9 };
        let up = Vector3::new(0.0, 0.0, -2.0);
        let mean = Vector3::new(0.0, 0.0, -1.0);
        // rel = (0,0,-1), |up| = 2: bound = -(1.9) rel 2 = (0, 0, 3.8).
        let du = Vector3::new(1.0, -0.5, 10.0);
        assert_eq!(abs.limited(up, du, mean), Vector3::new(0.0, 0.0, 3.8));
        let rel = CorrectionLimiting::Relative { e: 0.9 };
        assert_eq!(rel.limited(up, du, mean), Vector3::new(0.0, 0.0, 1.9));
        assert_eq!(CorrectionLimiting::NoCorrection.limited(up, du, mean), du);
        let e = CorrectionLimiting::read(&dict("type clamp;"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("accepted: noCorrection, absolute, relative"),
            "{e}"
        );
    }

    #[test]
    fn time_scales() {
        let t = TimeScale::read(&dict("type isotropic; alphaPacked 0.6; e 0.9;")).unwrap();
        let a = 8.0 * 2f64.sqrt() / (5.0 * std::f64::consts::PI) * 0.25 * 2.1 * 1.9;
        assert!((t.one_by_tau(0.3, 1e-3, 1.0, 50.0) - a * 50.0 * 2.0).abs() < 1e-12);
        let q = TimeScale::read(&dict("type equilibrium; alphaPacked 0.6; e 0.9;")).unwrap();
        let a = 16.0 / (3.0 * std::f64::consts::PI).sqrt() * 0.25 * (1.0 - 0.81);
        assert!((q.one_by_tau(0.3, 1e-3, 4.0, 0.0) - a * 0.3 * 2.0 / 1e-3 * 2.0).abs() < 1e-9);
        let r = relaxation_correction(Vector3::new(1.0, 0.0, 0.0), Vector3::zeros(), 2.0);
        assert_eq!(r, Vector3::new(-0.5, 0.0, 0.0));
    }
}
