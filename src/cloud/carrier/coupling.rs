//! Two-way coupling between the cloud and the carrier, as v1912's KinematicCloud does it: the per-cell
//! momentum accumulators `UTrans` and `UCoeff`, their relaxation, the split of the cloud's momentum
//! source into what DPMFoam puts in the pressure equation and what stays implicit in the momentum
//! equation, and the particle volume fraction `theta` with the carrier's `alpha_c`.
//!
//! Signs and units follow v1912 (reference section 1.4): `UTrans` (kg m/s) is the momentum the parcels
//! lose to the carrier in one step, `UCoeff` (kg) the implicit drag coefficient times the step.

use nalgebra::Vector3;

use crate::foam::{Dict, FoamError, FoamResult};
pub use crate::fv::source::CarrierSource;

/// How the cloud's momentum source enters the carrier's momentum equation
/// (`solution.sourceTerms.schemes.U <scheme> <relax>`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SourceScheme {
    /// Everything explicit: source UTrans/dt.
    Explicit,
    /// Drag split: explicit UTrans + UCoeff U*, implicit -UCoeff U.
    SemiImplicit,
}

/// `solution.sourceTerms.schemes.U`: the scheme and the relaxation coefficient applied to the sources
/// once per step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SourceTerms {
    /// The scheme.
    pub scheme: SourceScheme,
    /// Scale factor applied to UTrans and UCoeff after tracking.
    pub relax: f64,
    /// `sourceTerms.conservative` (coarsefoam's extension, default off; v1912 ignores it): the
    /// carrier receives the momentum the parcels lose (`flow::coupling`).
    pub conservative: bool,
}

impl SourceTerms {
    /// Reads `sourceTerms { schemes { U semiImplicit 1; } }` from the cloud's `solution` dictionary.
    pub fn read(solution: &Dict) -> FoamResult<SourceTerms> {
        let terms = solution.dict("sourceTerms")?;
        let conservative = terms.switch_or("conservative", false)?;
        let schemes = terms.dict("schemes")?;
        let e = schemes.require("U")?;
        let items = e.stream()?;
        let bad = || {
            FoamError::at(
                &e.pos,
                "sourceTerms.schemes.U: expected `explicit <relax>` or `semiImplicit <relax>`",
            )
        };
        let scheme = match items.first().and_then(|i| i.as_word()) {
            Some("explicit") => SourceScheme::Explicit,
            Some("semiImplicit") => SourceScheme::SemiImplicit,
            _ => return Err(bad()),
        };
        let relax = items.get(1).and_then(|i| i.as_f64()).ok_or_else(bad)?;
        Ok(SourceTerms {
            scheme,
            relax,
            conservative,
        })
    }
}

/// The per-cell momentum accumulators of a coupled cloud.
#[derive(Clone, Debug, Default)]
pub struct Sources {
    /// Momentum transferred to the carrier per cell in this step (kg m/s).
    pub u_trans: Vec<Vector3<f64>>,
    /// Implicit drag coefficient times the time step, per cell (kg).
    pub u_coeff: Vec<f64>,
}

impl Sources {
    /// Zeroed accumulators for `n_cells` cells.
    pub fn new(n_cells: usize) -> Sources {
        Sources {
            u_trans: vec![Vector3::zeros(); n_cells],
            u_coeff: vec![0.0; n_cells],
        }
    }

    /// Zeroes the accumulators (start of a step).
    pub fn reset(&mut self) {
        self.u_trans.fill(Vector3::zeros());
        self.u_coeff.fill(0.0);
    }

    /// Scales both accumulators by the relaxation coefficient (after tracking, transient runs).
    pub fn scale(&mut self, relax: f64) {
        for u in &mut self.u_trans {
            *u *= relax;
        }
        for c in &mut self.u_coeff {
            *c *= relax;
        }
    }

    /// The cloud's momentum source as DPMFoam splits it, for carrier velocity `uc` (the value before the
    /// carrier solve), cell volumes `v` (m^3) and time step `dt` (s). Returns `(cloudVolSUSu, sp)`:
    /// the explicit force density that goes into the pressure equation (N/m^3), and the implicit
    /// diagonal coefficient per cell that stays in the momentum matrix (kg/s, the matrix diagonal gets
    /// `+sp/rho_c` with the momentum equation's sign convention of `fvm::Sp`).
    pub fn split(
        &self,
        scheme: SourceScheme,
        uc: &[Vector3<f64>],
        v: &[f64],
        dt: f64,
    ) -> (Vec<Vector3<f64>>, Vec<f64>) {
        match scheme {
            SourceScheme::Explicit => (
                self.u_trans
                    .iter()
                    .zip(v)
                    .map(|(t, vol)| t / (vol * dt))
                    .collect(),
                vec![0.0; v.len()],
            ),
            SourceScheme::SemiImplicit => (
                self.u_trans
                    .iter()
                    .zip(&self.u_coeff)
                    .zip(uc)
                    .zip(v)
                    .map(|(((t, c), u), vol)| (t + u * *c) / (vol * dt))
                    .collect(),
                self.u_coeff.iter().map(|c| c / dt).collect(),
            ),
        }
    }
}

impl Sources {
    /// Fills `out` with the carrier source of these accumulators for scheme `scheme`, carrier
    /// velocity `uc` before the solve (m/s), cell volumes `v` (m^3), step `dt` (s) and carrier
    /// density `rho_c` (kg/m^3).
    pub fn carrier_source(
        &self,
        scheme: SourceScheme,
        uc: &[Vector3<f64>],
        v: &[f64],
        dt: f64,
        rho_c: f64,
        out: &mut CarrierSource,
    ) {
        out.rho_c = rho_c;
        out.su.clear();
        out.diag.clear();
        let inv_rho = 1.0 / rho_c;
        match scheme {
            SourceScheme::Explicit => {
                // fvMatrix source = -UTrans/dt; cloudVolSUSu = -source/V.
                for (t, vol) in self.u_trans.iter().zip(v) {
                    let source = -(t / dt);
                    out.su.push(-source / *vol);
                    out.diag.push(0.0);
                }
            }
            SourceScheme::SemiImplicit => {
                // UTrans/Vdt - fvm::Sp(UCoeff/Vdt, U) + UCoeff/Vdt U, Vdt = V dt.
                for (((t, c), u), vol) in self.u_trans.iter().zip(&self.u_coeff).zip(uc).zip(v) {
                    let vdt = vol * dt;
                    let b = c / vdt;
                    let source = -(t / vdt * *vol) - (u * b) * *vol;
                    out.su.push(-source / *vol);
                    out.diag.push(-(vol * b) * inv_rho);
                }
            }
        }
    }
}

/// The cell-based particle volume fraction: theta_c = sum over the cell's parcels of
/// n pi d^3 / 6, over V_c. `cells`, `n` and `d` are per parcel; the sum runs in parcel order.
pub fn theta(cells: &[usize], n: &[f64], d: &[f64], volumes: &[f64]) -> Vec<f64> {
    let mut t = vec![0.0; volumes.len()];
    for ((&c, &np), &dp) in cells.iter().zip(n).zip(d) {
        // v1912: nParticle*volume, volume = pi/6 d^3.
        t[c] += np * (std::f64::consts::PI / 6.0 * (dp * dp * dp));
    }
    for (x, v) in t.iter_mut().zip(volumes) {
        *x /= v;
    }
    t
}

/// The carrier volume fraction alpha_c = max(1 - theta, 1 - alphaMax).
pub fn alpha_c(theta: &[f64], alpha_max: f64) -> Vec<f64> {
    let min = 1.0 - alpha_max;
    theta.iter().map(|t| (1.0 - t).max(min)).collect()
}

/// Checks `constantProperties.alphaMax`: a volume fraction in (0, 1].
pub fn check_alpha_max(alpha_max: f64, dict: &Dict) -> FoamResult<()> {
    if alpha_max > 0.0 && alpha_max <= 1.0 {
        return Ok(());
    }
    let pos = dict
        .get("alphaMax")
        .map_or_else(|| dict.pos.clone(), |e| e.pos.clone());
    Err(FoamError::at(
        &pos,
        format!("alphaMax = {alpha_max}: the largest particle volume fraction must be in (0, 1]"),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foam;

    fn dict(text: &str) -> Dict {
        foam::parse_str(text, None).unwrap().body
    }

    #[test]
    fn reads_source_terms() {
        let s =
            SourceTerms::read(&dict("sourceTerms { schemes { U semiImplicit 0.5; } }")).unwrap();
        assert_eq!(
            s,
            SourceTerms {
                scheme: SourceScheme::SemiImplicit,
                relax: 0.5,
                conservative: false,
            }
        );
        let s = SourceTerms::read(&dict(
            "sourceTerms { conservative true; schemes { U semiImplicit 1; } }",
        ))
        .unwrap();
        assert!(s.conservative);
        let e = SourceTerms::read(&dict("sourceTerms { schemes { U implicit 1; } }")).unwrap_err();
        assert!(e.to_string().contains("semiImplicit <relax>"), "{e}");
        let e = SourceTerms::read(&dict("sourceTerms { schemes { U explicit; } }")).unwrap_err();
        assert!(e.to_string().contains("explicit <relax>"), "{e}");
    }

    #[test]
    fn split_keeps_the_net_drag() {
        // One cell: UTrans = (2, 0, 0) kg m/s, UCoeff = 4 kg, U* = (1, 0, 0), V = 2, dt = 0.5.
        let s = Sources {
            u_trans: vec![Vector3::new(2.0, 0.0, 0.0)],
            u_coeff: vec![4.0],
        };
        let uc = [Vector3::new(1.0, 0.0, 0.0)];
        let (su, sp) = s.split(SourceScheme::SemiImplicit, &uc, &[2.0], 0.5);
        assert_eq!(su[0], Vector3::new(6.0, 0.0, 0.0));
        assert_eq!(sp[0], 8.0);
        // At U = U* the implicit part cancels UCoeff U* / (V dt): the net force density is UTrans/(V dt).
        let net = su[0] - uc[0] * sp[0] / 2.0;
        assert_eq!(net, Vector3::new(2.0, 0.0, 0.0));
        let (su, sp) = s.split(SourceScheme::Explicit, &uc, &[2.0], 0.5);
        assert_eq!((su[0], sp[0]), (Vector3::new(2.0, 0.0, 0.0), 0.0));
    }

    #[test]
    fn theta_and_alpha_c() {
        // Two parcels in cell 1 of volume pi/6: n = 1, d = 1 and n = 2, d = 0.5 -> theta = 1.25.
        let t = theta(
            &[1, 1],
            &[1.0, 2.0],
            &[1.0, 0.5],
            &[1.0, std::f64::consts::PI / 6.0],
        );
        assert_eq!(t[0], 0.0);
        assert!((t[1] - 1.25).abs() < 1e-15);
        let a = alpha_c(&t, 0.99);
        assert_eq!(a[0], 1.0);
        assert!((a[1] - 0.01).abs() < 1e-15);
        let d = dict("alphaMax 1.5;");
        assert!(
            check_alpha_max(1.5, &d)
                .unwrap_err()
                .to_string()
                .contains("(0, 1]")
        );
        assert!(check_alpha_max(0.99, &d).is_ok());
    }
}
