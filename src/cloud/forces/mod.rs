//! Particle force models of `particleForces`, as v1912 evaluates them for one particle.
//!
//! A force acting on one particle is written `F = Su + Sp (Uc - U)`: `Su` (N) is the explicit part and
//! `Sp` (kg/s) the coefficient of the relative velocity, which the velocity integration treats
//! implicitly. Drag models only have `Sp`. The expressions keep v1912's order of operations so that
//! `--compat v1912` reproduces MPPICFoam's numbers to the last bit (`pow` and `cbrt` are the C library's
//! in both codes).
//!
//! Keywords (each force is an entry of `particleForces`, with its coefficients in its own dictionary):
//!
//! | force | keys | coupled |
//! |---|---|---|
//! | `gravity` | none | no |
//! | `sphereDrag` | none | yes |
//! | `nonSphereDrag` | `phi` (sphericity, 0 < phi <= 1) | yes |
//! | `WenYuDrag`, `ErgunWenYuDrag`, `PlessisMasliyahDrag` | `alphac` (name of the carrier volume-fraction field) | yes |
//! | `pressureGradient` | `U` (carrier velocity field name, default `U`) | yes |
//! | `virtualMass` | `Cvm` (required), `U` (default `U`) | yes |

//!
//! A force is a file here (its Su, Sp and added mass for one particle, in v1912's order of
//! operations), a variant of [`ForceModel`] read by [`read_particle_forces`], and an arm of
//! [`sum`]: the motion integrates what [`sum`] returns and never looks at a force itself.

pub mod drag;
pub mod gravity;
pub mod particle;
pub mod pressure_gradient;
pub mod virtual_mass;

use nalgebra::Vector3;

use crate::foam::{Dict, FoamError, FoamResult};

pub use drag::Drag;
pub use particle::Particle;

/// The names accepted in `particleForces`.
pub const FORCE_NAMES: &[&str] = &[
    "gravity",
    "sphereDrag",
    "nonSphereDrag",
    "WenYuDrag",
    "ErgunWenYuDrag",
    "PlessisMasliyahDrag",
    "pressureGradient",
    "virtualMass",
];

/// One entry of `particleForces`.
#[derive(Clone, Debug, PartialEq)]
pub enum ForceModel {
    /// Gravity with buoyancy: Su = m g (1 - rho_c / rho_p). Not coupled to the carrier.
    Gravity,
    /// A drag correlation (coupled).
    Drag(Drag),
    /// Su = m (rho_c / rho_p) DUc/Dt, with DUc/Dt of the carrier velocity field named `u` (coupled).
    PressureGradient {
        /// Carrier velocity field name.
        u: String,
    },
    /// Cvm times the pressure-gradient force, and an added mass Cvm m rho_c / rho_p (coupled).
    VirtualMass {
        /// Carrier velocity field name.
        u: String,
        /// Virtual-mass coefficient.
        cvm: f64,
    },
}

impl ForceModel {
    /// Whether the force exchanges momentum with the carrier (counted in UTrans/UCoeff).
    pub fn coupled(&self) -> bool {
        !matches!(self, ForceModel::Gravity)
    }
}

/// Reads the `particleForces` dictionary: each entry is a force name, alone (`gravity;`) or with its
/// coefficients (`WenYuDrag { alphac alpha.air; }`). Unknown names are refused with the accepted list.
pub fn read_particle_forces(dict: &Dict) -> FoamResult<Vec<ForceModel>> {
    let mut out = Vec::new();
    for e in &dict.entries {
        let name = e.key.as_str();
        let empty = Dict::new(e.pos.clone());
        let coeffs = e.as_dict().unwrap_or(&empty);
        let need_dict = |what: &str| -> FoamResult<&Dict> {
            e.as_dict().ok_or_else(|| {
                FoamError::at(
                    &e.pos,
                    format!(
                        "particle force `{name}` needs its coefficients: `{name} {{ {what} }}`"
                    ),
                )
            })
        };
        let alphac = || -> FoamResult<String> {
            Ok(need_dict("alphac alpha.<phase>;")?
                .word("alphac")?
                .to_string())
        };
        let force = match name {
            "gravity" => ForceModel::Gravity,
            "sphereDrag" => ForceModel::Drag(Drag::Sphere),
            "nonSphereDrag" => {
                let phi = need_dict("phi <sphericity>;")?.scalar("phi")?;
                let pos = &need_dict("phi <sphericity>;")?.require("phi")?.pos;
                ForceModel::Drag(Drag::non_sphere(phi).map_err(|m| FoamError::at(pos, m))?)
            }
            "WenYuDrag" => ForceModel::Drag(Drag::WenYu { alphac: alphac()? }),
            "ErgunWenYuDrag" => ForceModel::Drag(Drag::ErgunWenYu { alphac: alphac()? }),
            "PlessisMasliyahDrag" => ForceModel::Drag(Drag::PlessisMasliyah { alphac: alphac()? }),
            "pressureGradient" => ForceModel::PressureGradient {
                u: coeffs.word_or("U", "U")?.to_string(),
            },
            "virtualMass" => ForceModel::VirtualMass {
                u: coeffs.word_or("U", "U")?.to_string(),
                cvm: need_dict("Cvm <coefficient>;")?.scalar("Cvm")?,
            },
            _ => {
                return Err(FoamError::at(
                    &e.pos,
                    format!(
                        "unknown particle force `{name}`; accepted: {}",
                        FORCE_NAMES.join(", ")
                    ),
                ));
            }
        };
        out.push(force);
    }
    Ok(out)
}

/// The sums of v1912's force loop for one particle (`KinematicParcel::calcVelocity`): F = Su +
/// Sp (Uc - U) with Su split into the parts exchanged with the carrier and not.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceSums {
    /// Su of the coupled forces (N).
    pub su_coupled: Vector3<f64>,
    /// Sp of the coupled forces (kg/s).
    pub sp: f64,
    /// Su of the non-coupled forces (N).
    pub su_non_coupled: Vector3<f64>,
    /// The particle's mass plus the added masses (kg).
    pub mass_eff: f64,
}

/// The forces `forces` on particle `p`, in their order (v1912 sums in dictionary order), with
/// gravity `g` (m/s^2) and the carrier's DUc/Dt from `du_dt` (evaluated only by the forces that
/// read it). Without `coupled_forces` (v1912's one-way MPPIC cloud after its first step) the
/// coupled forces are left out, their added masses still counted.
#[inline]
pub fn sum(
    forces: &[ForceModel],
    p: &Particle,
    g: Vector3<f64>,
    coupled_forces: bool,
    du_dt: impl Fn() -> Vector3<f64>,
) -> ForceSums {
    let mut s = ForceSums {
        su_coupled: Vector3::zeros(),
        sp: 0.0,
        su_non_coupled: Vector3::zeros(),
        mass_eff: p.mass,
    };
    for f in forces {
        if !coupled_forces && f.coupled() {
            if let ForceModel::VirtualMass { cvm, .. } = f {
                s.mass_eff += virtual_mass::mass_add(p, *cvm);
            }
            continue;
        }
        match f {
            ForceModel::Gravity => s.su_non_coupled += gravity::su(p, g),
            ForceModel::Drag(drag) => s.sp += drag.sp(p),
            ForceModel::PressureGradient { .. } => {
                s.su_coupled += pressure_gradient::su(p, du_dt())
            }
            ForceModel::VirtualMass { cvm, .. } => {
                s.su_coupled += virtual_mass::su(p, du_dt(), *cvm);
                s.mass_eff += virtual_mass::mass_add(p, *cvm);
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foam;

    fn forces(text: &str) -> FoamResult<Vec<ForceModel>> {
        let f = foam::parse_str(&format!("particleForces {{ {text} }}"), None)?;
        read_particle_forces(f.body.dict("particleForces")?)
    }

    #[test]
    fn reads_the_tutorial_forms() {
        let f = forces("ErgunWenYuDrag { alphac alpha.air; } gravity; pressureGradient { U U.air; } virtualMass { Cvm 0.5; }")
            .unwrap();
        assert_eq!(
            f,
            vec![
                ForceModel::Drag(Drag::ErgunWenYu {
                    alphac: "alpha.air".into()
                }),
                ForceModel::Gravity,
                ForceModel::PressureGradient { u: "U.air".into() },
                ForceModel::VirtualMass {
                    u: "U".into(),
                    cvm: 0.5
                },
            ]
        );
        assert!(!f[1].coupled() && f[0].coupled());
    }

    #[test]
    fn bad_forces_are_explained() {
        let e = forces("WenYuDrag;").unwrap_err().to_string();
        assert!(e.contains("alphac"), "{e}");
        let e = forces("WenYuDrag { }").unwrap_err().to_string();
        assert!(e.contains("alphac"), "{e}");
        let e = forces("magicDrag;").unwrap_err().to_string();
        assert!(e.contains("accepted") && e.contains("sphereDrag"), "{e}");
        let e = forces("nonSphereDrag { phi 2; }").unwrap_err().to_string();
        assert!(e.contains("sphericity") && e.contains(":1:"), "{e}");
        let e = forces("virtualMass;").unwrap_err().to_string();
        assert!(e.contains("Cvm"), "{e}");
    }

    /// Off, the coupled forces drop out of the sums but the added mass stays (v1912's one-way
    /// MPPIC cloud after its first step).
    #[test]
    fn without_coupled_forces_only_gravity_and_added_mass_remain() {
        let f = forces("sphereDrag; gravity; virtualMass { Cvm 0.5; } pressureGradient;").unwrap();
        let mut p = Particle::test(2.0, 2000.0);
        p.re = 5.0;
        let g = Vector3::new(0.0, 0.0, -10.0);
        let a = || Vector3::new(1.0, 0.0, 0.0);
        let on = sum(&f, &p, g, true, a);
        let off = sum(&f, &p, g, false, a);
        assert!(on.sp > 0.0 && on.su_coupled.x > 0.0);
        assert_eq!((off.sp, off.su_coupled), (0.0, Vector3::zeros()));
        assert_eq!(off.su_non_coupled, on.su_non_coupled);
        // 2 kg + 0.5 * 2 * 1000 / 2000 kg
        assert_eq!((on.mass_eff, off.mass_eff), (2.5, 2.5));
        assert_eq!(on.su_non_coupled, Vector3::new(0.0, 0.0, -10.0));
    }
}
