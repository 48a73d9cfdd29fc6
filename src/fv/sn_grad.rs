//! The face-normal gradient of a scalar field (`fvc::snGrad`), whose non-orthogonal correction
//! takes the cell gradient of `grad.rs` (kept out of `fvc.rs`, which `grad.rs` builds on).

use crate::field::{FvMesh, VolField};

/// The face-normal gradient of a scalar field times the face area, `snGrad(p) |S_f|` (internal
/// faces, then patches), with the given scheme; `corrected` adds the non-orthogonal part from the
/// Gauss linear gradient.
pub fn sn_grad_mag_sf(
    mesh: &FvMesh,
    p: &VolField<f64>,
    scheme: crate::case::schemes::SnGrad,
    grad_scheme: crate::case::schemes::GradScheme,
) -> crate::foam::FoamResult<(Vec<f64>, Vec<Vec<f64>>)> {
    use crate::case::schemes::SnGrad;
    let dc = match scheme {
        SnGrad::Orthogonal => &mesh.delta_coeffs,
        // Limited is a laplacian-only scheme (never from snGradSchemes); taken as corrected here.
        SnGrad::Corrected | SnGrad::Uncorrected | SnGrad::Limited(_) => &mesh.non_orth_delta_coeffs,
    };
    // The correction's gradient is `grad(p)`'s scheme.
    let gp = if matches!(scheme, SnGrad::Corrected | SnGrad::Limited(_)) {
        Some(super::grad::scalar(mesh, p, grad_scheme)?)
    } else {
        None
    };
    let fi = (0..mesh.n_internal)
        .map(|f| {
            let (o, n) = (mesh.owner[f] as usize, mesh.neighbour[f] as usize);
            let mut sn = dc[f] * (p.internal[n] - p.internal[o]);
            if let Some(g) = &gp {
                let w = mesh.weights[f];
                sn += mesh.non_orth_corr[f].dot(&(g[o] * w + g[n] * (1.0 - w)));
            }
            sn * mesh.mag_sf[f]
        })
        .collect();
    let mut sn = Vec::new();
    let fb = mesh
        .patches
        .iter()
        .zip(&p.patches)
        .map(|(pa, pf)| {
            pf.sn_grad(pa, &p.internal, &mut sn);
            sn.iter()
                .enumerate()
                .map(|(i, g)| g * mesh.mag_sf[pa.start + i])
                .collect()
        })
        .collect();
    Ok((fi, fb))
}
