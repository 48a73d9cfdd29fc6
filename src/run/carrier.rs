//! The carrier in the run: the flow read for it, and its fields handed to the cloud's carrier view
//! as plain values each step.

use std::path::Path;

use nalgebra::Vector3;

use crate::case::Case;
use crate::cloud::carrier::CarrierState;
use crate::cloud::carrier::fill::{CarrierSchemes, CarrierValues, DuDtInputs};
use crate::cloud::carrier::interpolation::VolPointInterpolation;
use crate::compat::Quirks;
use crate::flow::{Flow, Form};
use crate::foam::{FoamError, FoamResult};

/// The cloud's carrier view filled from the flow's previous-step fields: plain cell and patch
/// values (`grad(U)` computed only if a force reads DUcDt).
#[allow(clippy::too_many_arguments)]
pub(super) fn fill_from_flow(
    cs: &mut CarrierState,
    f: &Flow,
    fv: &crate::field::FvMesh,
    patch_sizes: &[usize],
    schemes: &CarrierSchemes,
    vpi: Option<&VolPointInterpolation>,
    rho: f64,
    dt: f64,
    quirks: &Quirks,
) -> FoamResult<()> {
    let (u_patches, old_patches) = (patch_values(&f.u), patch_values(f.u_old()));
    let grad = schemes.du_dt.map(|_| crate::fv::fvc::grad_vector(fv, &f.u));
    let du_dt = grad.as_ref().map(|(g, gb)| DuDtInputs {
        u_old: &f.u_old().internal,
        u_old_patches: &old_patches,
        grad: g,
        grad_patches: gb,
    });
    let values = CarrierValues {
        rho,
        nu: f.nu,
        patch_sizes,
        u: &f.u.internal,
        u_patches: &u_patches,
        alpha_c: &f.alpha.internal,
        du_dt,
        dt,
    };
    cs.fill(&values, schemes, vpi, quirks)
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
    let mut f = Flow::read(case, start_dir, fv)?;
    f.time = case.start;
    f.set_quirks(quirks);
    if !with_cloud {
        for l in f.turbulence.banner() {
            say(l);
        }
        return Ok(f);
    }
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

/// The boundary-face values of a field, one slice per patch.
fn patch_values(v: &crate::field::VolField<Vector3<f64>>) -> Vec<&[Vector3<f64>]> {
    v.patches.iter().map(|p| p.value.as_slice()).collect()
}
