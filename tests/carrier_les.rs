//! LES against Debian's OpenFOAM v1912 on its own tutorials (read from the installed
//! openfoam-examples package at test time): pimpleFoam's `LES/decayIsoTurb` (kEqn, cubeRootVol,
//! a cyclic box whose mesh and start fields OpenFOAM's `createBoxTurb` makes at test time, here
//! 16^3 cells and 200 modes), the same box with Smagorinsky and WALE, and pisoFoam's
//! `LES/pitzDaily` (a 2-D case: cubeRootVol's 2-D width) with kEqn in place of its dynamicKEqn.
//! 20 steps each, every solver at tolerance 1e-12, relTol 0; U, p, phi, nut (and k for kEqn) at
//! every written time within 1e-8 of OpenFOAM's, relative to each field's maximum.

mod carrier_common;

use std::path::{Path, PathBuf};

use carrier_common::{
    compare_fields, edit, foam_run_ok, prepare, run_coarsefoam, scratch, tutorials, worst_patch,
    written_times,
};

/// Copies tutorial `rel` into `base/openfoam` and `base/coarsefoam` (tight tolerances, 16 digits,
/// ASCII, no function objects), ending at `end` with a write every 10 steps; `change` edits both.
fn two_copies(rel: &str, base: &Path, end: &str, change: &dyn Fn(&Path)) -> [PathBuf; 2] {
    let src = tutorials().join(rel);
    let (a, b) = (base.join("openfoam"), base.join("coarsefoam"));
    for c in [&a, &b] {
        prepare(&src, c, true);
        let cd = c.join("system/controlDict");
        let text = std::fs::read_to_string(&cd).expect("controlDict");
        let cut = text.find("\nfunctions").unwrap_or(text.len());
        std::fs::write(&cd, format!("{}\n", &text[..cut])).expect("controlDict");
        edit(
            &cd,
            &[
                (r"\nendTime\s+[^;]+;", &format!("\nendTime {end};")),
                (r"\nwriteControl\s+[^;]+;", "\nwriteControl timeStep;"),
                (r"\nwriteInterval\s+[^;]+;", "\nwriteInterval 10;"),
                (r"\nwriteFormat\s+[^;]+;", "\nwriteFormat ascii;"),
            ],
        );
        change(c);
    }
    let text = std::fs::read_to_string(b.join("system/fvSolution")).expect("fvSolution");
    assert!(text.contains("tolerance 1e-12;") && !text.contains("relTol 0.1"));
    [a, b]
}

/// decayIsoTurb with `model`: OpenFOAM's createBoxTurb makes the mesh and the start U and k in
/// the OpenFOAM copy; coarsefoam's copy takes the same mesh and start fields.
fn decay_iso_turb(name: &str, model: &str) -> [PathBuf; 2] {
    let base = scratch(&format!("carrier_les_{name}"));
    let [a, b] = two_copies(
        "incompressible/pimpleFoam/LES/decayIsoTurb",
        &base,
        "0.02",
        &|c| {
            edit(
                &c.join("constant/createBoxTurbDict"),
                &[
                    (r"\nN\s+\([^)]*\);", "\nN (16 16 16);"),
                    (r"\nnModes\s+[^;]+;", "\nnModes 200;"),
                ],
            );
            edit(
                &c.join("constant/turbulenceProperties"),
                &[(r"LESModel\s+kEqn;", &format!("LESModel {model};"))],
            );
            std::fs::rename(c.join("0.orig"), c.join("0")).expect("0.orig");
        },
    );
    foam_run_ok(&a, "createBoxTurb -createBlockMesh");
    foam_run_ok(&a, "createBoxTurb");
    let mesh = b.join("constant/polyMesh");
    std::fs::create_dir_all(&mesh).expect("polyMesh");
    for e in std::fs::read_dir(a.join("constant/polyMesh")).expect("polyMesh") {
        let p = e.expect("entry").path();
        std::fs::copy(&p, mesh.join(p.file_name().expect("name"))).expect("copy mesh");
    }
    for f in ["U", "k"] {
        std::fs::copy(a.join("0").join(f), b.join("0").join(f)).expect("copy start field");
    }
    let out = foam_run_ok(&a, "pimpleFoam");
    let log = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        log.contains(&format!("Selecting LES turbulence model {model}")),
        "{log}"
    );
    run_coarsefoam(&b, "run");
    assert_eq!(written_times(&a), ["0.01", "0.02"]);
    assert_eq!(written_times(&a), written_times(&b));
    [a, b]
}

#[test]
fn decay_iso_turb_keqn_equals_pimplefoam() {
    let [a, b] = decay_iso_turb("keqn", "kEqn");
    let w = compare_fields(&a, &b, "decayIsoTurb kEqn", &["U", "p", "phi", "k", "nut"]);
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

#[test]
fn decay_iso_turb_smagorinsky_and_wale_equal_pimplefoam() {
    for (name, model) in [("smag", "Smagorinsky"), ("wale", "WALE")] {
        let [a, b] = decay_iso_turb(name, model);
        let w = compare_fields(
            &a,
            &b,
            &format!("decayIsoTurb {model}"),
            &["U", "p", "phi", "nut"],
        );
        assert!(w < 1e-8, "{model}: worst relative difference {w:.3e}");
    }
}

/// pisoFoam's LES pitzDaily with kEqn (its dynamicKEqn substituted), a fixed inlet velocity in
/// place of its random turbulentInlet, and `div(phi,k) Gauss linear` in place of its
/// `limitedLinear 1`: k starts uniform (0, bounded to kMin), where limitedLinear's ratio r is
/// `2000 sign(d . grad k) sign(k_N - k_P) - 1` with both signs those of round-off, so its
/// limiter is 0 or 1 as the summation order falls (measured: 1.9e-3 of k's maximum apart after
/// 10 steps with limitedLinear, 1.6e-13 with linear after one).
/// pisoFoam's LES pitzDaily with kEqn, prepared as above, plus `extra` on both copies; run by both
/// codes for 20 steps.
fn piso_pitzdaily_keqn(base: &Path, extra: &dyn Fn(&Path)) -> [PathBuf; 2] {
    let [a, b] = two_copies(
        "incompressible/pisoFoam/LES/pitzDaily",
        base,
        "0.0002",
        &|c| {
            edit(
                &c.join("constant/turbulenceProperties"),
                &[(r"LESModel\s+dynamicKEqn;", "LESModel        kEqn;")],
            );
            edit(
                &c.join("system/fvSchemes"),
                &[(
                    r"div\(phi,k\)\s+Gauss limitedLinear 1;",
                    "div(phi,k) Gauss linear;",
                )],
            );
            edit(
                &c.join("0/U"),
                &[(
                    r"inlet\s*\{[^}]*\}",
                    "inlet\n    {\n        type            fixedValue;\n        value           uniform (10 0 0);\n    }",
                )],
            );
            extra(c);
        },
    );
    let schemes = std::fs::read_to_string(b.join("system/fvSchemes")).expect("fvSchemes");
    assert!(schemes.contains("div(phi,k) Gauss linear;"), "{schemes}");
    foam_run_ok(&a, "blockMesh");
    foam_run_ok(&a, "pisoFoam");
    run_coarsefoam(&b, "mesh");
    run_coarsefoam(&b, "run");
    assert_eq!(written_times(&a), ["0.0001", "0.0002"]);
    assert_eq!(written_times(&a), written_times(&b));
    [a, b]
}

#[test]
fn piso_pitzdaily_keqn_equals_pisofoam() {
    let base = scratch("carrier_les_pitzdaily");
    let [a, b] = piso_pitzdaily_keqn(&base, &|_| {});
    let w = compare_fields(
        &a,
        &b,
        "pisoFoam LES pitzDaily kEqn",
        &["U", "p", "phi", "k", "nut"],
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// MPPICFoam's cyclone tutorial's LES walls on pitzDaily's: nutkWallFunction on nut,
/// kqRWallFunction on k, from k = 0.375 m^2/s^2 (so that the wall cells' y+ spans both sides of
/// yPlusLam).
fn cyclone_walls(c: &Path) {
    for (field, wall) in [
        (
            "nut",
            "nutkWallFunction;\n        value           uniform 0;",
        ),
        (
            "k",
            "kqRWallFunction;\n        value           uniform 0.375;",
        ),
    ] {
        edit(
            &c.join("0").join(field),
            &[
                (
                    r"(upperWall|lowerWall)\s*\{[^}]*\}",
                    &format!("$1\n    {{\n        type            {wall}\n    }}"),
                ),
                (
                    r"internalField\s+uniform\s+[^;]+;",
                    if field == "k" {
                        "internalField   uniform 0.375;"
                    } else {
                        "internalField   uniform 0;"
                    },
                ),
            ],
        );
    }
}

/// pitzDaily with the cyclone's walls (above), both codes, and the worst difference of U, p, phi,
/// k and nut (cells, and nut on the walls) over the written times.
fn piso_pitzdaily_walls(base: &Path, label: &str, extra: &dyn Fn(&Path)) -> f64 {
    let [a, b] = piso_pitzdaily_keqn(base, &|c| {
        cyclone_walls(c);
        extra(c);
    });
    let k0 = std::fs::read_to_string(b.join("0/k")).expect("0/k");
    assert!(
        k0.contains("kqRWallFunction") && k0.contains("uniform 0.375;"),
        "{k0}"
    );
    let mut w = compare_fields(&a, &b, label, &["U", "p", "phi", "k", "nut"]);
    for t in written_times(&a) {
        let wp = worst_patch(&a, &b, &t, "nut", &["upperWall", "lowerWall"]);
        println!("{label} t={t}: nut on the walls {wp:.3e}");
        w = w.max(wp);
    }
    let nut = std::fs::read_to_string(b.join("0.0002/nut")).expect("nut");
    assert!(nut.contains("nutkWallFunction"), "{nut}");
    w
}

/// The same with the wall functions MPPICFoam's cyclone tutorial gives its LES walls; nut on the
/// walls compared as well.
#[test]
fn piso_pitzdaily_keqn_wall_functions_equal_pisofoam() {
    let base = scratch("carrier_les_pitzdaily_walls");
    let w = piso_pitzdaily_walls(
        &base,
        "pisoFoam LES pitzDaily kEqn, wall functions",
        &|_| {},
    );
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// Switches pitzDaily's delta to `delta` (the tutorial has its vanDriestCoeffs and smoothCoeffs:
/// cubeRootVol inside, Aplus 26, Cdelta 0.158, maxDeltaRatio 1.1).
fn set_delta(c: &Path, delta: &str) {
    edit(
        &c.join("constant/turbulenceProperties"),
        &[(
            r"\n    delta\s+cubeRootVol;",
            &format!("\n    delta           {delta};"),
        )],
    );
    let text = std::fs::read_to_string(c.join("constant/turbulenceProperties")).expect("file");
    assert!(
        text.contains(&format!("delta           {delta};")),
        "{text}"
    );
}

/// vanDriest on pitzDaily with the cyclone's walls: the wall-damped delta, recomputed at every
/// step from the wall faces' y* (nut from nutkWallFunction), equal to pisoFoam's.
#[test]
fn piso_pitzdaily_keqn_van_driest_equals_pisofoam() {
    let base = scratch("carrier_les_pitzdaily_van_driest");
    let label = "pisoFoam LES pitzDaily kEqn, vanDriest delta";
    let w = piso_pitzdaily_walls(&base, label, &|c| set_delta(c, "vanDriest"));
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// smooth on pitzDaily (maxDeltaRatio 1.1 on its graded blocks), equal to pisoFoam's.
#[test]
fn piso_pitzdaily_keqn_smooth_equals_pisofoam() {
    let base = scratch("carrier_les_pitzdaily_smooth");
    let label = "pisoFoam LES pitzDaily kEqn, smooth delta";
    let w = piso_pitzdaily_walls(&base, label, &|c| set_delta(c, "smooth"));
    assert!(w < 1e-8, "worst relative difference {w:.3e}");
}

/// smooth and vanDriest on a mesh with cyclic patches (pimpleFoam's LES channel395): refused
/// naming the patch (their FaceCellWave does not cross coupled patches here), nothing written.
#[test]
fn smooth_and_van_driest_on_cyclic_meshes_are_refused() {
    let base = scratch("carrier_les_cyclic_delta");
    for delta in ["vanDriest", "smooth"] {
        let c = base.join(delta);
        prepare(
            &tutorials().join("incompressible/pimpleFoam/LES/channel395"),
            &c,
            true,
        );
        foam_run_ok(&c, "blockMesh");
        edit(
            &c.join("constant/turbulenceProperties"),
            &[(
                r"\n    delta\s+cubeRootVol;",
                &format!("\n    delta {delta};"),
            )],
        );
        let out = carrier_common::coarsefoam(&["run"], &c);
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(!out.status.success(), "{delta}: accepted\n{err}");
        assert!(
            err.contains(&format!(
                "delta {delta}: coarsefoam computes smooth and vanDriest"
            )) && err.contains("without coupled patches")
                && err.contains("is cyclic"),
            "{err}"
        );
        let times = written_times(&c);
        assert!(times.iter().all(|t| t == "0"), "{delta}: wrote {times:?}");
    }
}
