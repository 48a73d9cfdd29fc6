//! pimpleFoam (laminar) against Debian's pimpleFoam on `foam-cases/skewed-channel`: a graded,
//! skewed duct (non-orthogonality up to 43 degrees, so the corrected laplacians and the
//! non-orthogonal correctors matter) with a fixed-value inlet, a zero-gradient outlet at fixed
//! pressure and no-slip walls. Every solver at tolerance 1e-12, relTol 0; U, p and phi at every
//! written time within 1e-8 of OpenFOAM's, relative to each field's maximum.

mod carrier_common;

use std::path::Path;

use carrier_common::{compare, prepare, run_both, scratch};

#[test]
fn skewed_channel_equals_pimplefoam_at_tight_tolerances() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/skewed-channel");
    let base = scratch("carrier_pimplefoam_skewed");
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    prepare(&src, &a, true);
    prepare(&src, &b, true);
    run_both(&a, &b, "pimpleFoam");
    let w = compare(&a, &b, "skewed channel, tolerance 1e-12", 5);
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}
