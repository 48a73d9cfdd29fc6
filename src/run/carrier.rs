//! The carrier as the run gives it to the cloud: the fields the forces read at the parcels
//! (filled from the flow each step, or a frozen carrier at rest), their interpolation schemes, the
//! check that the fields the forces name exist, and the flow read for the run.

use std::path::Path;

use nalgebra::Vector3;

use crate::case::{Carrier, Case};
use crate::cloud::carrier::interpolation::VolPointInterpolation;
use crate::cloud::evolve::{CarrierField, CarrierState};
use crate::cloud::settings::{CloudSettings, Force, Interpolation};
use crate::compat::Quirks;
use crate::flow::{Flow, Form};
use crate::foam::{self, FoamError, FoamResult};
use crate::mesh::{Geometry, PolyMesh};

/// The carrier values the parcels read in this step (v1912 builds them when the step's tracking
/// data is made: the fields of the previous step): rho, U and mu by `schemes`, alpha_c, and DUcDt
/// = ddt(U) + U & grad(U) when `du_dt` names its scheme (`v1912`: ddt(U) is zero, as v1912
/// evaluates it).
#[allow(clippy::too_many_arguments)]
pub(super) fn fill_carrier(
    cs: &mut CarrierState,
    flow: &crate::flow::Flow,
    fv: &crate::field::FvMesh,
    vpi: Option<&VolPointInterpolation>,
    schemes: [Interpolation; 3],
    du_dt: Option<Interpolation>,
    rho: f64,
    dt: f64,
    quirks: &Quirks,
) -> FoamResult<()> {
    let nc = fv.n_cells;
    let none = || FoamError::msg("cellPoint interpolation without point weights");
    let set_scalar =
        |f: &mut CarrierField<f64>, scheme: Interpolation, value: f64| -> FoamResult<()> {
            let cells = vec![value; nc];
            let patches: Vec<Vec<f64>> = fv.patches.iter().map(|p| vec![value; p.size]).collect();
            let pr: Vec<&[f64]> = patches.iter().map(|v| v.as_slice()).collect();
            match (scheme, vpi) {
                (Interpolation::CellPoint, Some(v)) => f.set(scheme, v, &cells, &pr),
                (Interpolation::CellPoint, None) => Err(none()),
                _ => {
                    *f = CarrierField::uniform(value, nc);
                    Ok(())
                }
            }
        };
    if cs.rho.cells.len() != nc {
        set_scalar(&mut cs.rho, schemes[0], rho)?;
        set_scalar(&mut cs.mu, schemes[2], rho * flow.nu)?;
    }
    let u = &flow.u;
    let up: Vec<&[Vector3<f64>]> = u.patches.iter().map(|p| p.value.as_slice()).collect();
    match (schemes[1], vpi) {
        (Interpolation::CellPoint, Some(v)) => cs.u.set(schemes[1], v, &u.internal, &up)?,
        (Interpolation::CellPoint, None) => return Err(none()),
        (s, _) => {
            cs.u.scheme = Some(s);
            cs.u.cells.clone_from(&u.internal);
        }
    }
    cs.alpha_c.clone_from(&flow.alpha.internal);
    if let Some(scheme) = du_dt {
        let (g, gb) = crate::fv::fvc::grad_vector(fv, u);
        let old = &flow.u_old().internal;
        let r = 1.0 / dt;
        let cells: Vec<Vector3<f64>> = (0..nc)
            .map(|c| {
                let uc = u.internal[c];
                let conv = g[c].transpose() * uc;
                if quirks.du_dt_without_ddt {
                    // v1912 evaluates ddt(Uc) after the time increment has moved Uc's old value
                    // up to the current one: it is zero.
                    Vector3::zeros() + conv
                } else {
                    (uc - old[c]) * r + conv
                }
            })
            .collect();
        // The expression's patch values: ddt of the patch values plus U_b & grad(U)_b.
        let old_p = &flow.u_old().patches;
        let patches: Vec<Vec<Vector3<f64>>> = u
            .patches
            .iter()
            .zip(&gb)
            .zip(old_p)
            .map(|((up, gp), op)| {
                up.value
                    .iter()
                    .zip(gp)
                    .zip(&op.value)
                    .map(|((ub, gbf), ob)| {
                        let conv = gbf.transpose() * ub;
                        if quirks.du_dt_without_ddt {
                            Vector3::zeros() + conv
                        } else {
                            (ub - ob) * r + conv
                        }
                    })
                    .collect()
            })
            .collect();
        let pr: Vec<&[Vector3<f64>]> = patches.iter().map(|v| v.as_slice()).collect();
        let f = cs.du_dt.get_or_insert_with(CarrierField::default);
        match (scheme, vpi) {
            (Interpolation::CellPoint, Some(v)) => f.set(scheme, v, &cells, &pr)?,
            (Interpolation::CellPoint, None) => return Err(none()),
            (s, _) => {
                f.scheme = Some(s);
                f.cells = cells;
            }
        }
    }
    Ok(())
}

/// A frozen carrier at rest as the forces read it: uniform density, velocity zero, viscosity,
/// alpha_c 1 (and DUcDt zero if a force needs it).
pub(super) fn frozen_carrier(carrier: &Carrier, nc: usize, needs_du_dt: bool) -> CarrierState {
    CarrierState {
        rho: CarrierField::uniform(carrier.rho, nc),
        u: CarrierField::uniform(Vector3::zeros(), nc),
        mu: CarrierField::uniform(carrier.rho * carrier.nu, nc),
        alpha_c: vec![1.0; nc],
        du_dt: needs_du_dt.then(|| CarrierField::uniform(Vector3::zeros(), nc)),
    }
}

/// The interpolation schemes of the carrier fields the forces read: `(rho, U, mu, DUcDt)`.
pub(super) type CarrierSchemes = Option<(
    Interpolation,
    Interpolation,
    Interpolation,
    Option<Interpolation>,
)>;

/// The carrier fields' interpolation schemes (`None` unless `forced`) and the point interpolation
/// if any of them is cellPoint.
pub(super) fn carrier_schemes(
    settings: &CloudSettings,
    carrier: &Carrier,
    mesh: &PolyMesh,
    geom: &Geometry,
    forced: bool,
    needs_du_dt: bool,
) -> FoamResult<(CarrierSchemes, Option<VolPointInterpolation>)> {
    let schemes = if forced {
        Some((
            settings.interpolation.get(&carrier.field("rho"))?,
            settings.interpolation.get(&carrier.field("U"))?,
            settings.interpolation.get(&carrier.field("mu"))?,
            if needs_du_dt {
                Some(settings.interpolation.get("DUcDt")?)
            } else {
                None
            },
        ))
    } else {
        None
    };
    let vpi = match schemes {
        Some((a, b, c, d))
            if [Some(a), Some(b), Some(c), d].contains(&Some(Interpolation::CellPoint)) =>
        {
            Some(VolPointInterpolation::new(mesh, geom)?)
        }
        _ => None,
    };
    Ok((schemes, vpi))
}

/// Checks that the fields the forces name exist: a drag model's `alphac` must be the carrier's
/// volume fraction `alpha` (the only one a case has), a pressure-gradient or virtual-mass force's
/// `U` the carrier velocity. The error names the key's file and line.
pub(super) fn check_force_fields(
    case: &Path,
    cloud: &str,
    settings: &CloudSettings,
    u_name: &str,
    alpha_name: &str,
    forced: bool,
) -> FoamResult<()> {
    if !forced {
        return Ok(());
    }
    let file = case.join("constant").join(format!("{cloud}Properties"));
    for f in &settings.forces {
        let (key, name, want) = match f {
            Force::Drag(d) => match d.alphac_field() {
                Some(a) => ("alphac", a, alpha_name),
                None => continue,
            },
            Force::PressureGradient { u } | Force::VirtualMass { u, .. } => {
                ("U", u.as_str(), u_name)
            }
            Force::Gravity => continue,
        };
        if name == want {
            continue;
        }
        let pf = foam::read_file(&file)?;
        let forces = pf.body.dict("subModels")?.dict("particleForces")?;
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

/// The carrier's flow from `start_dir` (its time control starting at the case's start time):
/// with a cloud (`with_cloud`) in the DPMFoam form MPPICFoam solves, continuing a restart's
/// continuity-error sum, and refusing the icoFoam/pimpleFoam forms; alone in any form, its
/// turbulence model's banner logged.
pub(super) fn read_flow(
    case: &Case,
    start_dir: &Path,
    fv: &crate::field::FvMesh,
    with_cloud: bool,
    quirks: &Quirks,
    say: &dyn Fn(&str),
) -> FoamResult<Flow> {
    let carrier = &case.transport;
    if with_cloud && carrier.phase.is_none() {
        return Err(FoamError::file(
            &case.root.join("constant/transportProperties"),
            "a cloud with a solved carrier needs `continuousPhase <name>;` (MPPICFoam/DPMFoam \
             cases)",
        ));
    }
    let mut f = Flow::read(&case.root, start_dir, fv, carrier)?;
    f.time = case.start;
    if !with_cloud {
        for l in f.turbulence.banner() {
            say(l);
        }
        return Ok(f);
    }
    f.first_ddt_alpha_zero = quirks.first_ddt_alpha_zero;
    // A restart continues MPPICFoam's running continuity-error sum from the start time.
    if let Some(e) = crate::cloud::output::carrier_fields::read_cumulative_cont_err(start_dir)? {
        f.cumulative_cont_err = e;
    }
    if f.form != Form::Dpm {
        return Err(FoamError::msg(
            "a cloud with a solved carrier needs the PIMPLE dictionary (MPPICFoam/DPMFoam form)",
        ));
    }
    Ok(f)
}
