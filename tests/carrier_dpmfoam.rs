//! DPMFoam's continuous phase against Debian's DPMFoam with an inactive cloud (alpha_c = 1): the
//! skewed channel of `foam-cases/skewed-channel` rewritten in DPMFoam's form (`U.air`, `phi.air`,
//! `continuousPhase air`, gravity across the duct, fixedFluxPressure walls). Gravity enters only
//! through the face-force flux, so p turns hydrostatic across the duct while the flow develops.
//! Every solver at tolerance 1e-12, relTol 0; U.air, p and phi.air at every written time within 1e-8
//! of OpenFOAM's, relative to each field's maximum.

mod carrier_common;

use carrier_common::{compare_fields, dpm_case, edit, numbers, run_both, scratch, written_times};

#[test]
fn skewed_channel_with_gravity_equals_dpmfoam_at_tight_tolerances() {
    let base = scratch("carrier_dpmfoam_skewed");
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    dpm_case(&a);
    dpm_case(&b);
    run_both(&a, &b, "DPMFoam");
    let times = written_times(&a);
    assert_eq!(times.len(), 5, "DPMFoam writes 0.1 ... 0.5");
    assert_eq!(times, written_times(&b));
    let all = compare_fields(&a, &b, "DPMFoam form", &["U.air", "p", "phi.air"]);
    // Gravity made p hydrostatic across the duct: it is far from uniform.
    let p = numbers(&a.join(&times[4]).join("p"));
    let spread =
        p.iter().cloned().fold(f64::MIN, f64::max) - p.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 1.0, "p spread {spread}");
    assert!(all < 1e-8, "worst relative difference {all:.3e}");
}

/// ddt backward on the DPMFoam form (`ddt(alpha.air,U.air)`, `ddt(alpha.air)`): three time
/// levels of U with alpha_c = 1 (an inactive cloud), the backward ddtCorr in the flux; the first
/// step is Euler-like (v1912's old-old step GREAT).
#[test]
fn skewed_channel_backward_equals_dpmfoam() {
    let base = scratch("carrier_dpmfoam_backward");
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    for c in [&a, &b] {
        dpm_case(c);
        edit(
            &c.join("system/fvSchemes"),
            &[(r"default\s+Euler;", "default         backward;")],
        );
        let text = std::fs::read_to_string(c.join("system/fvSchemes")).expect("fvSchemes");
        assert!(text.contains("backward;"), "the edit did not apply");
    }
    run_both(&a, &b, "DPMFoam");
    assert_eq!(written_times(&a), written_times(&b));
    let all = compare_fields(&a, &b, "DPMFoam form, backward", &["U.air", "p", "phi.air"]);
    assert!(all < 1e-8, "worst relative difference {all:.3e}");
}
