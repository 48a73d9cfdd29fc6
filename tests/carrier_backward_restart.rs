//! A restart with `ddtSchemes { default backward; }` against Debian's pimpleFoam on
//! `foam-cases/skewed-channel`, every solver at tolerance 1e-12, relTol 0: both codes run to 0.5,
//! then each restarts at 0.2 from its own files (U, p, phi and the old levels U_0, phi_0 that
//! backward needs, and uniform/time's index: v1912's backward is Euler-like only at time index 1,
//! not at a restart's first step). U, p and phi of the restarts within 1e-8 of each other,
//! relative to each field's maximum, and the old levels must matter.

mod carrier_common;

use std::path::Path;

use carrier_common::{
    compare, compare_fields, copy_tree, edit, foam_run_ok, prepare, run_both, run_coarsefoam,
    scratch,
};

/// Copies a finished run `from` to `to` without the times after 0.2, set to start from there.
fn restart_copy(from: &Path, to: &Path) {
    copy_tree(from, to);
    for t in ["0.3", "0.4", "0.5"] {
        std::fs::remove_dir_all(to.join(t)).expect("remove a later time");
    }
    edit(
        &to.join("system/controlDict"),
        &[(r"startFrom\s+startTime;", "startFrom       latestTime;")],
    );
}

#[test]
fn backward_restart_equals_pimplefoam() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/skewed-channel");
    let base = scratch("carrier_backward_restart");
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    for c in [&a, &b] {
        prepare(&src, c, true);
        edit(
            &c.join("system/fvSchemes"),
            &[(r"default\s+Euler;", "default         backward;")],
        );
        let text = std::fs::read_to_string(c.join("system/fvSchemes")).expect("fvSchemes");
        assert!(
            text.contains("default         backward;"),
            "the edit did not apply"
        );
    }
    run_both(&a, &b, "pimpleFoam");
    let w = compare(&a, &b, "backward", 5);
    let w0 = compare_fields(&a, &b, "backward old levels", &["U_0", "phi_0"]);
    let (ra, rb) = (
        base.join("openfoam_restart"),
        base.join("coarsefoam_restart"),
    );
    restart_copy(&a, &ra);
    restart_copy(&b, &rb);
    foam_run_ok(&ra, "pimpleFoam");
    run_coarsefoam(&rb, "run");
    let wr = compare(&ra, &rb, "backward restart", 5);
    // The time index continues over the restart in both codes (50 steps of 0.01 s at 0.5).
    let re = regex::Regex::new(r"\n\s*index\s+(\d+);").expect("regex");
    for c in [&ra, &rb] {
        let text = std::fs::read_to_string(c.join("0.5/uniform/time")).expect("uniform/time");
        let index = re.captures(&text).map(|m| m[1].to_string());
        assert_eq!(index.as_deref(), Some("50"), "{}", c.display());
    }
    // pimpleFoam restarted without the old levels differs from its proper restart.
    let bare = base.join("openfoam_restart_bare");
    restart_copy(&a, &bare);
    for f in ["U_0", "phi_0"] {
        std::fs::remove_file(bare.join("0.2").join(f)).expect("a file pimpleFoam wrote");
    }
    foam_run_ok(&bare, "pimpleFoam");
    let bite = compare_fields(&ra, &bare, "restart vs bare restart", &["U", "p", "phi"]);
    println!(
        "backward: worst {w:.3e} (U_0, phi_0 {w0:.3e}); restart {wr:.3e}; restart without the \
         old levels {bite:.3e}"
    );
    assert!(
        bite > 1e-5,
        "the old levels change the restart by only {bite:.3e}"
    );
    assert!(w < 1e-8 && w0 < 1e-8, "worst {w:.3e}, old levels {w0:.3e}");
    assert!(wr < 1e-8, "restart: worst relative difference {wr:.3e}");
}
