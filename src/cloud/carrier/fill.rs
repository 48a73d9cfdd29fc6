//! The carrier fields at the parcels, filled once per step from plain values: a solved carrier's
//! cells and boundary faces (the run hands them over; the cloud never sees the flow), or a frozen
//! carrier at rest. Also the interpolation schemes the forces ask for and the check that the
//! fields they name exist.

use nalgebra::{Matrix3, Vector3};

use super::interpolation::VolPointInterpolation;
use super::{CarrierField, CarrierState};
use crate::case::Carrier;
use crate::cloud::settings::{CloudSettings, Force, Interpolation};
use crate::compat::Quirks;
use crate::foam::{FoamError, FoamResult};
use crate::mesh::{Geometry, PolyMesh};

type V3 = Vector3<f64>;

/// The interpolation schemes of the carrier fields the forces read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CarrierSchemes {
    /// Density, velocity and viscosity.
    pub rho: Interpolation,
    pub u: Interpolation,
    pub mu: Interpolation,
    /// `DUcDt`, when a pressureGradient or virtualMass force needs it.
    pub du_dt: Option<Interpolation>,
}

impl CarrierSchemes {
    /// The schemes `settings.interpolationSchemes` gives the carrier's fields, and the point
    /// interpolation if any of them is cellPoint.
    pub fn read(
        settings: &CloudSettings,
        carrier: &Carrier,
        mesh: &PolyMesh,
        geom: &Geometry,
    ) -> FoamResult<(CarrierSchemes, Option<VolPointInterpolation>)> {
        let s = CarrierSchemes {
            rho: settings.interpolation.get(&carrier.field("rho"))?,
            u: settings.interpolation.get(&carrier.field("U"))?,
            mu: settings.interpolation.get(&carrier.field("mu"))?,
            du_dt: if needs_du_dt(settings) {
                Some(settings.interpolation.get("DUcDt")?)
            } else {
                None
            },
        };
        let vpi = if [Some(s.rho), Some(s.u), Some(s.mu), s.du_dt]
            .contains(&Some(Interpolation::CellPoint))
        {
            Some(VolPointInterpolation::new(mesh, geom)?)
        } else {
            None
        };
        Ok((s, vpi))
    }
}

/// Whether a force reads `DUcDt` (pressureGradient, virtualMass).
pub fn needs_du_dt(settings: &CloudSettings) -> bool {
    settings.forces.iter().any(|f| {
        matches!(
            f,
            Force::PressureGradient { .. } | Force::VirtualMass { .. }
        )
    })
}

/// A solved carrier's fields of the previous step as plain values.
pub struct CarrierValues<'a> {
    /// Density (kg/m^3) and kinematic viscosity (m^2/s), uniform.
    pub rho: f64,
    pub nu: f64,
    /// The number of faces of each patch.
    pub patch_sizes: &'a [usize],
    /// Velocity (m/s): cells, then each patch's face values.
    pub u: &'a [V3],
    pub u_patches: &'a [&'a [V3]],
    /// Continuous-phase volume fraction per cell.
    pub alpha_c: &'a [f64],
    /// What `DUcDt` is made of, when a force needs it.
    pub du_dt: Option<DuDtInputs<'a>>,
    /// The step (s).
    pub dt: f64,
}

/// The parts of `DUcDt` = ddt(U) + U & grad(U): U's previous level and grad(U), cells and
/// patches.
pub struct DuDtInputs<'a> {
    pub u_old: &'a [V3],
    pub u_old_patches: &'a [&'a [V3]],
    pub grad: &'a [Matrix3<f64>],
    pub grad_patches: &'a [Vec<Matrix3<f64>>],
}

fn no_point_weights() -> FoamError {
    FoamError::msg("cellPoint interpolation without point weights")
}

/// Sets `f` to `cells`/`patches` with `scheme` (point values through `vpi` for cellPoint).
fn set_field(
    f: &mut CarrierField<V3>,
    scheme: Interpolation,
    vpi: Option<&VolPointInterpolation>,
    cells: &[V3],
    patches: &[&[V3]],
) -> FoamResult<()> {
    match (scheme, vpi) {
        (Interpolation::CellPoint, Some(v)) => f.set(scheme, v, cells, patches),
        (Interpolation::CellPoint, None) => Err(no_point_weights()),
        (s, _) => {
            f.scheme = Some(s);
            f.cells.clear();
            f.cells.extend_from_slice(cells);
            Ok(())
        }
    }
}

impl CarrierState {
    /// A frozen carrier at rest as the forces read it: uniform density, velocity zero, viscosity,
    /// alpha_c 1 (and DUcDt zero if a force needs it).
    pub fn frozen(carrier: &Carrier, nc: usize, needs_du_dt: bool) -> CarrierState {
        CarrierState {
            rho: CarrierField::uniform(carrier.rho, nc),
            u: CarrierField::uniform(Vector3::zeros(), nc),
            mu: CarrierField::uniform(carrier.rho * carrier.nu, nc),
            alpha_c: vec![1.0; nc],
            du_dt: needs_du_dt.then(|| CarrierField::uniform(Vector3::zeros(), nc)),
        }
    }

    /// The carrier values the parcels read in this step (v1912 builds them when the step's
    /// tracking data is made: the fields of the previous step): rho, U and mu by `schemes`,
    /// alpha_c, and DUcDt = ddt(U) + U & grad(U) when `schemes.du_dt` names its scheme
    /// ([`Quirks::du_dt_without_ddt`]: ddt(U) is zero, as v1912 evaluates it).
    pub fn fill(
        &mut self,
        v: &CarrierValues,
        schemes: &CarrierSchemes,
        vpi: Option<&VolPointInterpolation>,
        quirks: &Quirks,
    ) -> FoamResult<()> {
        let nc = v.u.len();
        let set_scalar =
            |f: &mut CarrierField<f64>, scheme: Interpolation, value: f64| -> FoamResult<()> {
                let cells = vec![value; nc];
                let patches: Vec<Vec<f64>> =
                    v.patch_sizes.iter().map(|&n| vec![value; n]).collect();
                let pr: Vec<&[f64]> = patches.iter().map(|v| v.as_slice()).collect();
                match (scheme, vpi) {
                    (Interpolation::CellPoint, Some(w)) => f.set(scheme, w, &cells, &pr),
                    (Interpolation::CellPoint, None) => Err(no_point_weights()),
                    _ => {
                        *f = CarrierField::uniform(value, nc);
                        Ok(())
                    }
                }
            };
        if self.rho.cells.len() != nc {
            set_scalar(&mut self.rho, schemes.rho, v.rho)?;
            set_scalar(&mut self.mu, schemes.mu, v.rho * v.nu)?;
        }
        set_field(&mut self.u, schemes.u, vpi, v.u, v.u_patches)?;
        self.alpha_c.clear();
        self.alpha_c.extend_from_slice(v.alpha_c);
        if let (Some(scheme), Some(d)) = (schemes.du_dt, v.du_dt.as_ref()) {
            let r = 1.0 / v.dt;
            let zero_ddt = quirks.du_dt_without_ddt;
            // v1912 evaluates ddt(Uc) after the time increment has moved Uc's old value up to the
            // current one: it is zero there.
            let du_dt = |u: &V3, old: &V3, g: &Matrix3<f64>| {
                let conv = g.transpose() * u;
                if zero_ddt {
                    Vector3::zeros() + conv
                } else {
                    (u - old) * r + conv
                }
            };
            let cells: Vec<V3> = (0..nc)
                .map(|c| du_dt(&v.u[c], &d.u_old[c], &d.grad[c]))
                .collect();
            // The expression's patch values: ddt of the patch values plus U_b & grad(U)_b.
            let patches: Vec<Vec<V3>> = v
                .u_patches
                .iter()
                .zip(d.grad_patches)
                .zip(d.u_old_patches)
                .map(|((up, gp), op)| {
                    up.iter()
                        .zip(gp)
                        .zip(op.iter())
                        .map(|((ub, gbf), ob)| du_dt(ub, ob, gbf))
                        .collect()
                })
                .collect();
            let pr: Vec<&[V3]> = patches.iter().map(|v| v.as_slice()).collect();
            let f = self.du_dt.get_or_insert_with(CarrierField::default);
            set_field(f, scheme, vpi, &cells, &pr)?;
        }
        Ok(())
    }
}

/// Checks that the fields the forces name exist: a drag model's `alphac` must be the carrier's
/// volume fraction `alpha` (the only one a case has), a pressure-gradient or virtual-mass force's
/// `U` the carrier velocity. The error names the key's file and line.
pub fn check_force_fields(settings: &CloudSettings, carrier: &Carrier) -> FoamResult<()> {
    let (u_name, alpha_name) = (carrier.field("U"), carrier.field("alpha"));
    for f in &settings.forces {
        let (key, name, want) = match f {
            Force::Drag(d) => match d.alphac_field() {
                Some(a) => ("alphac", a, alpha_name.as_str()),
                None => continue,
            },
            Force::PressureGradient { u } | Force::VirtualMass { u, .. } => {
                ("U", u.as_str(), u_name.as_str())
            }
            Force::Gravity => continue,
        };
        if name == want {
            continue;
        }
        let forces = &settings.forces_dict;
        let pos = forces
            .entries
            .iter()
            .filter_map(|e| e.as_dict())
            .find_map(|d| {
                d.get(key).filter(|e| {
                    e.stream()
                        .ok()
                        .and_then(|s| s.first().and_then(|i| i.as_word()))
                        == Some(name)
                })
            })
            .map_or_else(|| forces.pos.clone(), |e| e.pos.clone());
        return Err(FoamError::at(
            &pos,
            format!(
                "`{key} {name}`: the case has no field '{name}'; the carrier fields are '{alpha_name}' \
                 (volume fraction) and '{u_name}' (velocity)"
            ),
        ));
    }
    Ok(())
}
