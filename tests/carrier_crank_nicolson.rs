//! `ddtSchemes { default CrankNicolson 0.9; }` against Debian's pimpleFoam on
//! `foam-cases/skewed-channel` (graded, skewed, non-orthogonal), every solver at tolerance 1e-12,
//! relTol 0: U, p, phi and the stored derivatives (`ddt0(U)`, `ddtCorrDdt0(U)`,
//! `ddtCorrDdt0(phi)`) at every written time within 1e-8 of OpenFOAM's, relative to each field's
//! maximum; then a restart from t = 0.2 in both codes (each from its own files: the ddt0 fields,
//! U_0 and phi_0 it wrote), compared the same way.

mod carrier_common;

use std::path::Path;

use carrier_common::{
    compare, compare_fields, copy_tree, edit, foam_run_ok, prepare, run_both, run_coarsefoam,
    scratch,
};

const CN: (&str, &str) = (r"default\s+Euler;", "default         CrankNicolson 0.9;");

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
fn crank_nicolson_equals_pimplefoam_with_restart() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/skewed-channel");
    let base = scratch("carrier_crank_nicolson");
    let (a, b, euler) = (
        base.join("openfoam"),
        base.join("coarsefoam"),
        base.join("euler"),
    );
    for c in [&a, &b] {
        prepare(&src, c, true);
        edit(&c.join("system/fvSchemes"), &[CN]);
        let text = std::fs::read_to_string(c.join("system/fvSchemes")).expect("fvSchemes");
        assert!(
            text.contains("CrankNicolson 0.9;"),
            "the edit did not apply"
        );
    }
    run_both(&a, &b, "pimpleFoam");
    let w = compare(&a, &b, "CrankNicolson 0.9", 5);
    let w0 = compare_fields(
        &a,
        &b,
        "CrankNicolson 0.9 ddt0",
        &[
            "ddt0(U)",
            "ddtCorrDdt0(U)",
            "ddtCorrDdt0(phi)",
            "U_0",
            "phi_0",
        ],
    );
    // The scheme must matter: pimpleFoam's own answer with Euler differs by far more than 1e-8.
    prepare(&src, &euler, true);
    foam_run_ok(&euler, "blockMesh");
    foam_run_ok(&euler, "pimpleFoam");
    let bite = compare_fields(&a, &euler, "CrankNicolson vs Euler", &["U", "p", "phi"]);
    println!("CrankNicolson 0.9: worst {w:.3e} (ddt0 fields {w0:.3e}), vs Euler {bite:.3e}");
    assert!(
        bite > 1e-4,
        "CrankNicolson changes pimpleFoam's answer by only {bite:.3e}"
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
    assert!(w0 < 1e-8, "ddt0 fields: worst relative difference {w0:.3e}");

    // Restart at 0.2: both codes continue from their own files.
    let (ra, rb) = (
        base.join("openfoam_restart"),
        base.join("coarsefoam_restart"),
    );
    restart_copy(&a, &ra);
    restart_copy(&b, &rb);
    foam_run_ok(&ra, "pimpleFoam");
    run_coarsefoam(&rb, "run");
    let wr = compare(&ra, &rb, "CrankNicolson 0.9 restart", 5);
    let wr0 = compare_fields(
        &ra,
        &rb,
        "CrankNicolson 0.9 restart ddt0",
        &[
            "ddt0(U)",
            "ddtCorrDdt0(U)",
            "ddtCorrDdt0(phi)",
            "U_0",
            "phi_0",
        ],
    );
    // The restart state must matter: pimpleFoam restarted without the ddt0 fields and the old
    // levels differs from its proper restart by far more than 1e-8.
    let bare = base.join("openfoam_restart_bare");
    restart_copy(&a, &bare);
    for f in [
        "ddt0(U)",
        "ddtCorrDdt0(U)",
        "ddtCorrDdt0(phi)",
        "U_0",
        "phi_0",
    ] {
        std::fs::remove_file(bare.join("0.2").join(f)).expect("a file pimpleFoam wrote");
    }
    foam_run_ok(&bare, "pimpleFoam");
    let bite_r = compare_fields(&ra, &bare, "restart vs bare restart", &["U", "p", "phi"]);
    println!(
        "restart: worst {wr:.3e} (ddt0 fields {wr0:.3e}), vs a restart without them {bite_r:.3e}"
    );
    assert!(bite_r > 1e-4, "the restart state changes only {bite_r:.3e}");
    assert!(wr < 1e-8, "restart: worst relative difference {wr:.3e}");
    assert!(
        wr0 < 1e-8,
        "restart ddt0 fields: worst relative difference {wr0:.3e}"
    );
}
