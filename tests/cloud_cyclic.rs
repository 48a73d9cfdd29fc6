//! Parcels across translational cyclic pairs (issue 14, part 1).
//!
//! * Against Debian's MPPICFoam (v1912), `--compat v1912`, on a 4 x 4 x 8 box periodic in x and y
//!   with walls at the bottom and top (built here: the column tutorial's schemes and solvers, the
//!   box meshed by OpenFOAM's blockMesh): parcels thrown across both pairs (gravity with an x
//!   component, drag, two-way coupled, `cellPoint` U.air: without the coupled point sums the
//!   velocities differ by 0.017 m/s), and a settling suspension whose explicit packing, relaxation
//!   damping and stochastic isotropy act across the pairs (dual averaging, 20 steps; basic, 3
//!   steps); the dual suspension in a walled box as a control. Parcel positions and velocities
//!   (matched by origId), U.air, p and alpha.air compared at every step.
//! * Default mode: parcels under gravity alone thrown across the x and y pairs land on the
//!   parabola of an unbounded domain (analytic), none is lost, and the lagrangian files are the
//!   same bytes with 1 and 2 rayon threads.
//! * Bad input: a pair of different sizes, faces that do not match, a rotational transform, a
//!   missing neighbour patch: an error naming the file and patch, non-zero exit, before step 1,
//!   in both modes.
//!
//! Needs OpenFOAM (fails if it is missing). About 10 s in release.

mod common;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use coarsefoam::compare::{compare_cloud, compare_field};

/// Cells of the box (x, y, z) and its size (m).
const N: [usize; 3] = [4, 4, 8];
const L: [f64; 3] = [0.02, 0.02, 0.04];

fn block_mesh_dict(periodic: [bool; 3]) -> String {
    let [lx, ly, lz] = L;
    let [nx, ny, nz] = N;
    let side = |name: &str, nbr: &str, face: &str, cyclic: bool| {
        if cyclic {
            format!("    {name} {{ type cyclic; neighbourPatch {nbr}; faces ({face}); }}\n")
        } else {
            String::new()
        }
    };
    let mut walls = String::from("(0 3 2 1) (4 5 6 7)");
    if !periodic[0] {
        walls.push_str(" (0 4 7 3) (1 2 6 5)");
    }
    if !periodic[1] {
        walls.push_str(" (0 1 5 4) (3 7 6 2)");
    }
    format!(
        "FoamFile {{ version 2.0; format ascii; class dictionary; object blockMeshDict; }}\n\
         scale 1;\n\
         vertices ( (0 0 0) ({lx} 0 0) ({lx} {ly} 0) (0 {ly} 0) (0 0 {lz}) ({lx} 0 {lz}) ({lx} {ly} {lz}) (0 {ly} {lz}) );\n\
         blocks ( hex (0 1 2 3 4 5 6 7) ({nx} {ny} {nz}) simpleGrading (1 1 1) );\n\
         edges ();\n\
         boundary (\n{}{}{}{}    walls {{ type wall; faces ({walls}); }}\n);\n",
        side("xmin", "xmax", "(0 4 7 3)", periodic[0]),
        side("xmax", "xmin", "(1 2 6 5)", periodic[0]),
        side("ymin", "ymax", "(0 1 5 4)", periodic[1]),
        side("ymax", "ymin", "(3 7 6 2)", periodic[1]),
    )
}

fn field(class: &str, dims: &str, value: &str, walls: &str) -> String {
    format!(
        "FoamFile {{ version 2.0; format ascii; class {class}; object f; }}\n\
         dimensions {dims};\ninternalField uniform {value};\n\
         boundaryField {{\n    \"(x|y)(min|max)\" {{ type cyclic; }}\n    walls {{ {walls} }}\n}}\n"
    )
}

/// What a variant changes in the cloud's sub-models.
struct Variant {
    /// `averagingMethod`.
    averaging: &'static str,
    /// `packingModel`, `dampingModel`, `isotropyModel`.
    packing: &'static str,
    damping: &'static str,
    isotropy: &'static str,
    /// Initial parcel velocity (m/s).
    u0: [f64; 3],
    /// Gravity (m/s^2).
    g: [f64; 3],
    /// Parcel positions (m).
    positions: Vec<[f64; 3]>,
    /// Time step (s) and steps.
    dt: f64,
    steps: usize,
    /// `particleForces` and `coupled`.
    forces: &'static str,
    coupled: bool,
    /// The carrier velocity's condition on the walls.
    wall_u: &'static str,
    /// Particle diameter (m) and particles per parcel.
    d: f64,
    n_particle: f64,
}

/// The column tutorial's forces with gravity on.
const DRAG_GRAVITY: &str = "ErgunWenYuDrag { alphac alpha.air; } gravity;";

fn cloud_properties(v: &Variant) -> String {
    let [ux, uy, uz] = v.u0;
    format!(
        "FoamFile {{ version 2.0; format ascii; class dictionary; object kinematicCloudProperties; }}\n\
solution {{\n active true; coupled {coupled}; transient yes; cellValueSourceCorrection off; maxCo 0.3;\n\
 interpolationSchemes {{ rho.air cell; U.air cellPoint; mu.air cell; }}\n\
 averagingMethod {avg};\n integrationSchemes {{ U Euler; }}\n\
 sourceTerms {{ schemes {{ U semiImplicit 1; }} }}\n}}\n\
constantProperties {{ rho0 2526; alphaMax 0.9; }}\n\
subModels {{\n particleForces {{ {forces} }}\n\
 injectionModels {{ model1 {{ type manualInjection; massTotal 0; parcelBasisType fixed; nParticle {n_particle};\n\
   SOI 0; positionsFile \"kinematicCloudPositions\"; U0 ({ux} {uy} {uz});\n\
   sizeDistribution {{ type fixedValue; fixedValueDistribution {{ value {d}; }} }} }} }}\n\
 dispersionModel none;\n patchInteractionModel localInteraction;\n\
 localInteractionCoeffs {{ patches ( walls {{ type rebound; e 1; mu 0; }} ); }}\n\
 heatTransferModel none; surfaceFilmModel none;\n\
 packingModel {packing};\n\
 explicitCoeffs {{ particleStressModel {{ type HarrisCrighton; alphaPacked 0.6; pSolid 10.0; beta 2.0; eps 1.0e-7; }}\n\
   correctionLimitingMethod {{ type absolute; e 0.9; }} }}\n\
 dampingModel {damping};\n\
 relaxationCoeffs {{ timeScaleModel {{ type nonEquilibrium; alphaPacked 0.6; e 0.9; }} }}\n\
 isotropyModel {isotropy};\n\
 stochasticCoeffs {{ timeScaleModel {{ type isotropic; alphaPacked 0.6; e 0.9; }} }}\n\
 stochasticCollisionModel none;\n radiation off;\n}}\ncloudFunctions {{}}\n",
        avg = v.averaging,
        packing = v.packing,
        damping = v.damping,
        isotropy = v.isotropy,
        forces = v.forces,
        coupled = v.coupled,
        n_particle = v.n_particle,
        d = v.d,
    )
}

fn write(dir: &Path, rel: &str, text: &str) {
    std::fs::write(dir.join(rel), text).unwrap_or_else(|e| panic!("write {rel}: {e}"));
}

/// The case of `v` in `dir`: the column tutorial's schemes, solvers and transport, the periodic
/// box (meshed by OpenFOAM's blockMesh), tight solver tolerances, 17 digits, every step written.
fn prepare(dir: &Path, v: &Variant, periodic: [bool; 3]) {
    let src = common::tutorials().join("lagrangian/MPPICFoam/column");
    common::copy_tree(&src, dir);
    let _ = std::fs::remove_file(dir.join("constant/kinematicCloudPositions.gz"));
    write(dir, "system/blockMeshDict", &block_mesh_dict(periodic));
    write(
        dir,
        "0/U.air",
        &field("volVectorField", "[0 1 -1 0 0 0 0]", "(0 0 0)", v.wall_u),
    );
    write(
        dir,
        "0/p",
        &field(
            "volScalarField",
            "[0 2 -2 0 0 0 0]",
            "0",
            "type fixedFluxPressure; value uniform 0;",
        ),
    );
    let [gx, gy, gz] = v.g;
    write(
        dir,
        "constant/g",
        &format!(
            "FoamFile {{ version 2.0; format ascii; class uniformDimensionedVectorField; object g; }}\n\
             dimensions [0 1 -2 0 0 0 0];\nvalue ({gx} {gy} {gz});\n"
        ),
    );
    write(
        dir,
        "constant/kinematicCloudProperties",
        &cloud_properties(v),
    );
    let mut pos = String::from(
        "FoamFile { version 2.0; format ascii; class vectorField; object kinematicCloudPositions; }\n(\n",
    );
    for p in &v.positions {
        // Shortest round-trip form: the file holds exactly these doubles.
        writeln!(pos, "({} {} {})", p[0], p[1], p[2]).expect("fmt");
    }
    pos.push_str(")\n");
    write(dir, "constant/kinematicCloudPositions", &pos);
    let fvs = std::fs::read_to_string(dir.join("system/fvSolution")).expect("fvSolution");
    write(
        dir,
        "system/fvSolution",
        &common::set_key(&common::set_key(&fvs, "tolerance", "1e-12"), "relTol", "0"),
    );
    let cd = std::fs::read_to_string(dir.join("system/controlDict")).expect("controlDict");
    let mut cd = common::set_key(&cd, "endTime", &format!("{}", v.dt * v.steps as f64));
    for (k, val) in [
        ("deltaT", format!("{}", v.dt)),
        ("writeControl", "timeStep".into()),
        ("writeInterval", "1".into()),
        ("writePrecision", "17".into()),
    ] {
        cd = common::set_key(&cd, k, &val);
    }
    write(dir, "system/controlDict", &cd);
    common::foam_run_ok(dir, "blockMesh > log.blockMesh 2>&1");
}

/// A deterministic scatter of `n` points in `[lo, hi]` (m), away from the mesh's faces.
fn scatter(n: usize, lo: [f64; 3], hi: [f64; 3]) -> Vec<[f64; 3]> {
    // A low-discrepancy (additive recurrence) sequence: no two points share a cell face plane.
    let a = [0.754_877_666_2, 0.569_840_290_9, 0.438_289_444_6];
    (0..n)
        .map(|i| {
            let t = (i + 1) as f64;
            [0, 1, 2].map(|d| lo[d] + (hi[d] - lo[d]) * (0.5 + a[d] * t).fract())
        })
        .collect()
}

/// Runs `v` in MPPICFoam and in coarsefoam `--compat v1912` and compares every written step to
/// `tol` (relative); returns the two case directories.
fn crosscheck(name: &str, v: &Variant, periodic: [bool; 3], tol: f64) -> (PathBuf, PathBuf) {
    let base = common::scratch(name);
    let (of, cf) = (base.join("openfoam"), base.join("coarsefoam"));
    prepare(&of, v, periodic);
    common::copy_tree(&of, &cf);
    common::foam_run_ok(&of, "MPPICFoam > log.MPPICFoam 2>&1");
    common::coarsefoam_ok(&["run", "--compat", "v1912"], &cf);
    let mut worst = [0.0_f64; 3];
    let times = time_dirs(&of);
    assert_eq!(times.len(), v.steps, "{name}: MPPICFoam's time directories");
    for time in times {
        for f in ["U.air", "p", "alpha.air"] {
            let d = compare_field(&of, &cf, &time, f).expect("fields compare");
            let rel = d.max_internal_rel.max(d.max_boundary_rel);
            assert!(
                rel <= tol || rel * d.scale <= 1e-15,
                "{name} {time} {f}: {d:?}"
            );
            worst[2] = worst[2].max(if rel * d.scale <= 1e-15 { 0.0 } else { rel });
        }
        let c = compare_cloud(&of, &cf, "kinematicCloud", &time).expect("clouds compare");
        assert_eq!((c.n_b, c.matched), (c.n_a, c.n_a), "{name} {time}");
        assert!(
            c.max_dx_rel <= tol && c.max_du_rel <= tol,
            "{name} {time}: {c:?}"
        );
        worst[0] = worst[0].max(c.max_dx_rel);
        worst[1] = worst[1].max(c.max_du_rel);
    }
    eprintln!(
        "{name}: largest relative differences over {} steps: positions {:.1e}, velocities {:.1e}, \
         carrier fields {:.1e}",
        v.steps, worst[0], worst[1], worst[2]
    );
    (of, cf)
}

/// The time directories of a case after the start, in time order.
fn time_dirs(case: &Path) -> Vec<String> {
    let mut t: Vec<(f64, String)> = std::fs::read_dir(case)
        .expect("case dir")
        .filter_map(|e| {
            let n = e.ok()?.file_name().into_string().ok()?;
            let v: f64 = n.parse().ok()?;
            (v > 0.0).then_some((v, n))
        })
        .collect();
    t.sort_by(|a, b| a.0.total_cmp(&b.0));
    t.into_iter().map(|(_, n)| n).collect()
}

fn thrown() -> Variant {
    Variant {
        averaging: "dual",
        packing: "none",
        damping: "none",
        isotropy: "none",
        u0: [1.5, 0.8, 0.0],
        g: [3.0, 0.0, -9.81],
        // Near the x = max and y = max sides, so that all cross within a few steps.
        positions: scatter(40, [0.012, 0.010, 0.010], [0.0195, 0.0195, 0.035]),
        dt: 1e-3,
        steps: 20,
        forces: DRAG_GRAVITY,
        coupled: true,
        wall_u: "type noSlip;",
        d: 0.0003,
        n_particle: 750.0,
    }
}

#[test]
fn parcels_thrown_across_two_cyclic_pairs_equal_mppicfoam() {
    let v = thrown();
    let (of, _) = crosscheck("cyclic-thrown", &v, [true, true, false], 1e-9);
    let last = time_dirs(&of).pop().expect("a time");
    let c = compare_cloud(&of, &of, "kinematicCloud", &last).expect("cloud");
    assert_eq!(c.n_a, 40, "no parcel lost");
}

fn suspension(averaging: &'static str) -> Variant {
    Variant {
        averaging,
        packing: "explicit",
        damping: "relaxation",
        isotropy: "stochastic",
        u0: [0.0, 0.0, 0.0],
        g: [0.0, 0.0, -9.81],
        positions: scatter(240, [0.0, 0.0, 0.0005], [0.02, 0.02, 0.02]),
        dt: 2e-4,
        ..thrown()
    }
}

#[test]
fn settling_suspension_periodic_sideways_equals_mppicfoam_dual() {
    crosscheck(
        "cyclic-suspension-dual",
        &suspension("dual"),
        [true, true, false],
        1e-9,
    );
}

#[test]
fn settling_suspension_periodic_sideways_equals_mppicfoam_basic() {
    // Three steps at 1e-7: with basic averaging the explicit packing's x and y corrections are
    // round-off-sized where the limiter's minMod and the (u_rel . grad alpha) > 0 switch look at
    // them, and their last bits decide. The same case in a walled box (no cyclic) departs from
    // MPPICFoam the same way (measured: 1.4e-8 in velocity at step 3, 5e-3 at step 7; periodic:
    // 1.4e-8 at step 3, 2.6e-3 at step 4), so the comparison stops before that.
    let mut v = suspension("basic");
    v.steps = 3;
    crosscheck("cyclic-suspension-basic", &v, [true, true, false], 1e-7);
}

#[test]
fn walled_suspension_equals_mppicfoam_dual() {
    crosscheck(
        "walled-suspension-dual",
        &suspension("dual"),
        [false, false, false],
        1e-9,
    );
}

/// Parcels under gravity alone thrown across the x and y pairs, default mode: the exact
/// integration puts each on its parabola of an unbounded domain, moved back into the box.
fn free_flight() -> Variant {
    Variant {
        averaging: "basic",
        g: [5.0, 2.0, 0.0],
        positions: scatter(30, [0.001, 0.001, 0.005], [0.019, 0.019, 0.035]),
        forces: "gravity;",
        coupled: false,
        ..thrown()
    }
}

/// Reads a cloud's `positions` (v1912's barycentric format: `(x y z) celli`), in file order, and
/// its origIds.
fn cloud_positions(case: &Path, time: &str) -> Vec<(i64, [f64; 3])> {
    let dir = case.join(time).join("lagrangian/kinematicCloud");
    let body = |f: &str| {
        let t = std::fs::read_to_string(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        let start = t.find("\n(").expect("a list") + 2;
        t[start..].to_string()
    };
    let pos: Vec<[f64; 3]> = body("positions")
        .lines()
        .filter_map(|l| {
            let l = l.trim().strip_prefix('(')?;
            let v: Vec<f64> = l
                .split(')')
                .next()?
                .split_whitespace()
                .filter_map(|x| x.parse().ok())
                .collect();
            (v.len() == 3).then(|| [v[0], v[1], v[2]])
        })
        .collect();
    let ids: Vec<i64> = body("origId")
        .split(|c: char| c.is_whitespace() || c == ')')
        .filter_map(|x| x.parse().ok())
        .collect();
    assert_eq!(pos.len(), ids.len(), "{time}: positions and origIds");
    ids.into_iter().zip(pos).collect()
}

fn run_threads(case: &Path, threads: &str) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_coarsefoam"))
        .args(["run"])
        .arg(case)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .expect("coarsefoam runs");
    assert!(
        out.status.success(),
        "coarsefoam run: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn default_mode_parcels_cross_pairs_on_their_unbounded_parabolas_for_1_and_2_threads() {
    let v = free_flight();
    let base = common::scratch("cyclic-free-flight");
    let (one, two) = (base.join("one"), base.join("two"));
    prepare(&one, &v, [true, true, false]);
    common::copy_tree(&one, &two);
    run_threads(&one, "1");
    run_threads(&two, "2");
    let times = time_dirs(&one);
    assert_eq!(times.len(), v.steps);
    // Gravity on a parcel in a fluid of density rho_c: g (1 - rho_c / rho_p).
    let (rho_c, rho_p) = (1.2, 2526.0);
    let mut worst: f64 = 0.0;
    let mut wraps = 0;
    for (k, time) in times.iter().enumerate() {
        let t = v.dt * (k + 1) as f64;
        let got = cloud_positions(&one, time);
        assert_eq!(got.len(), v.positions.len(), "{time}: a parcel was lost");
        for (id, x) in &got {
            let x0 = v.positions[*id as usize];
            for d in 0..3 {
                let a = v.g[d] * (1.0 - rho_c / rho_p);
                let free = x0[d] + v.u0[d] * t + 0.5 * a * t * t;
                let wrapped = free.rem_euclid(L[d]);
                if d < 2 && free >= L[d] {
                    wraps += 1;
                }
                // The parcel may sit on the face itself, on either side of the pair.
                let e = (x[d] - wrapped).abs().min(L[d] - (x[d] - wrapped).abs());
                worst = worst.max(e);
            }
        }
        for f in ["positions", "U", "origId"] {
            let rel = format!("{time}/lagrangian/kinematicCloud/{f}");
            assert_eq!(
                std::fs::read(one.join(&rel)).expect("one"),
                std::fs::read(two.join(&rel)).expect("two"),
                "{rel} differs between 1 and 2 threads"
            );
        }
    }
    eprintln!(
        "free flight: {wraps} crossings counted, largest distance to the parabola {worst:.1e} m"
    );
    assert!(wraps > 30, "the parcels must cross the pairs ({wraps})");
    assert!(
        worst < 1e-12,
        "distance to the unbounded parabola {worst:e} m"
    );
}

/// A case whose `constant/polyMesh/boundary` is edited by `edit` after meshing: coarsefoam must
/// refuse it before the first step with an error holding every string of `want`.
fn refused(name: &str, edit: impl FnOnce(String) -> String, want: &[&str]) {
    let case = common::scratch(name);
    prepare(&case, &free_flight(), [true, true, false]);
    let b = case.join("constant/polyMesh/boundary");
    let text = std::fs::read_to_string(&b).expect("boundary");
    std::fs::write(&b, edit(text)).expect("write boundary");
    for compat in [false, true] {
        let args: &[&str] = if compat {
            &["run", "--compat", "v1912"]
        } else {
            &["run"]
        };
        let out = common::coarsefoam(args, &case);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{name}: accepted");
        for w in want {
            assert!(err.contains(w), "{name}: `{w}` not in: {err}");
        }
        assert!(
            !case.join(format!("{}", v_dt())).exists(),
            "{name}: a time step was written"
        );
    }
}

fn v_dt() -> f64 {
    free_flight().dt
}

/// `s` with the first `from` after `anchor` replaced by `to`.
fn replace_after(s: &str, anchor: &str, from: &str, to: &str) -> String {
    let i = s.find(anchor).expect("anchor") + anchor.len();
    let j = i + s[i..].find(from).expect("text after anchor");
    format!("{}{to}{}", &s[..j], &s[j + from.len()..])
}

/// A bad pair: the `(anchor, from, to)` edits of the boundary file (see [`replace_after`]) and
/// what the error must say.
type BadPair = (
    &'static str,
    &'static [(&'static str, &'static str, &'static str)],
    &'static [&'static str],
);

const BAD_PAIRS: &[BadPair] = &[
    // xmax one face shorter, its last face given to ymin (refused too, but xmin comes first).
    (
        "cyclic-bad-size",
        &[
            ("xmax", "nFaces          32;", "nFaces          31;"),
            ("ymin", "nFaces          32;", "nFaces          33;"),
            ("ymin", "startFace       368;", "startFace       367;"),
        ],
        &[
            "cyclic patch 'xmin'",
            "32 faces, but its neighbour 'xmax' has 31",
        ],
    ),
    // xmin paired with ymax (same size), whose faces are not xmin's moved by one vector.
    (
        "cyclic-bad-match",
        &[
            ("xmin", "neighbourPatch  xmax;", "neighbourPatch  ymax;"),
            ("ymax", "neighbourPatch  ymin;", "neighbourPatch  xmin;"),
            ("xmax", "neighbourPatch  xmin;", "neighbourPatch  ymin;"),
            ("ymin", "neighbourPatch  ymax;", "neighbourPatch  xmax;"),
        ],
        &["cyclic patch 'xmin'", "does not match"],
    ),
    (
        "cyclic-rotational",
        &[(
            "ymin",
            "transform       unknown;",
            "transform       rotational;",
        )],
        &[
            "cyclic patch 'ymin'",
            "transform 'rotational' is not supported",
            "accepted: unknown, translational",
        ],
    ),
    (
        "cyclic-no-neighbour",
        &[("xmin", "neighbourPatch  xmax;", "neighbourPatch  left;")],
        &[
            "cyclic patch 'xmin'",
            "neighbourPatch 'left' is not a patch",
        ],
    ),
];

#[test]
fn bad_cyclic_pairs_are_refused_before_the_first_step() {
    for &(name, edits, want) in BAD_PAIRS {
        let mut want = want.to_vec();
        want.push("constant/polyMesh/boundary");
        refused(
            name,
            |t| {
                edits
                    .iter()
                    .fold(t, |t, (a, f, to)| replace_after(&t, a, f, to))
            },
            &want,
        );
    }
}

/// The carrier of the coupling test: water's density (kg/m^3) and viscosity (m^2/s), in the
/// files' `air`.
const WATER: (f64, f64) = (1000.0, 1e-6);

/// The x momentum of the carrier, rho_c sum alpha U V (kg m/s).
fn carrier_x_momentum(flow: &coarsefoam::flow::Flow, mesh: &coarsefoam::field::FvMesh) -> f64 {
    let cells = flow
        .u
        .internal
        .iter()
        .zip(&flow.alpha.internal)
        .zip(&mesh.v);
    WATER.0 * cells.map(|((u, a), v)| a * u.x * v).sum::<f64>()
}

/// The carrier receives the impulse the parcels lost. On the box periodic in x and y with slip
/// walls at the bottom and top, no gravity and a uniform fluid fraction, nothing but the cloud's
/// source changes the carrier's x momentum. The source is what MPPIC builds for a parcel that
/// loses the impulse `I` to drag in a step with the implicit coefficient `K` (UCoeff): explicit
/// `(I + K U_old)/(V dt)` and diagonal `-K/(dt rho_c)`, in a cell that moves one cell along x per
/// step, as a parcel crossing the box; a last step without source lets the default mode deliver
/// what it carries. The source asks for the conserving coupling (`sourceTerms.conservative`). K is 0.1, 1 and 10 times the cell's fluid inertia `alpha rho_c V` (10: a
/// parcel much heavier than its cell's fluid). The default mode's carrier must gain N I to 2e-3
/// (the rest is PISO's: the corrector's H takes the neighbours from the predictor; 6.6e-5 with
/// K = 0); v1912's (`--compat v1912`) keeps `K (U_old - U_new)` of every step and moves the
/// explicit part to the faces weighted by 1/A, and is off by far more.
#[test]
fn the_carrier_receives_the_impulse_the_parcels_lost() {
    use coarsefoam::compat::Mode;
    use coarsefoam::fv::source::CarrierSource;
    let v = Variant {
        g: [0.0, 0.0, 0.0],
        wall_u: "type slip;",
        ..thrown()
    };
    let case = common::scratch("cyclic-coupling-impulse");
    prepare(&case, &v, [true, true, false]);
    write(
        &case,
        "constant/transportProperties",
        &format!(
            "FoamFile {{ version 2.0; format ascii; class dictionary; object transportProperties; }}\n\
             continuousPhase air;\nrho.air {};\ntransportModel Newtonian;\nnu {};\n",
            WATER.0, WATER.1
        ),
    );
    let m = coarsefoam::mesh::read_polymesh(&case.join("constant/polyMesh")).expect("mesh");
    let mesh = coarsefoam::field::FvMesh::try_new(&m, &coarsefoam::mesh::Geometry::new(&m))
        .expect("fv mesh");
    let the_case = coarsefoam::case::Case::without_control(&case).expect("case");
    let (dt, steps) = (1e-3, 40);
    let alpha = vec![0.9; mesh.n_cells];
    let cell_v = mesh.v[0];
    let inertia = 0.9 * WATER.0 * cell_v;
    let impulse = 0.1 * inertia;
    // Cells (i, 1, 3) of the 4 x 4 x 8 box, i = 0..3 (x fastest in blockMesh's numbering).
    let path: Vec<usize> = (0..N[0]).map(|i| i + N[0] * (1 + N[1] * 3)).collect();
    for stiffness in [0.1, 1.0, 10.0] {
        let k = stiffness * inertia;
        let mut gained = [0.0; 2];
        for (n, mode) in [Mode::Accurate, Mode::V1912].into_iter().enumerate() {
            let mut flow =
                coarsefoam::flow::Flow::read(&the_case, &case.join("0"), &mesh).expect("flow");
            flow.set_quirks(&mode.quirks());
            flow.set_alpha_c(&mesh, &alpha);
            let p0 = carrier_x_momentum(&flow, &mesh);
            for step in 0..=steps {
                let mut src = CarrierSource {
                    su: vec![nalgebra::Vector3::zeros(); mesh.n_cells],
                    diag: vec![0.0; mesh.n_cells],
                    rho_c: WATER.0,
                    conservative: true,
                };
                if step < steps {
                    let c = path[step % path.len()];
                    let u_old = flow.u.internal[c];
                    let i = nalgebra::Vector3::new(impulse, 0.0, 0.0);
                    src.su[c] = (i + u_old * k) / (cell_v * dt);
                    src.diag[c] = -k / (dt * WATER.0);
                }
                flow.set_alpha_c(&mesh, &alpha);
                flow.set_cloud_source(&mesh, Some(&src), dt);
                flow.step(&mesh, dt, &mut |_| {}).expect("step");
            }
            gained[n] = (carrier_x_momentum(&flow, &mesh) - p0) / (steps as f64 * impulse);
        }
        eprintln!(
            "K = {stiffness} alpha rho V: the carrier's x momentum gained over {steps} steps, \
             as a fraction of the parcels' loss: default {:.9}, v1912 {:.6}",
            gained[0], gained[1]
        );
        assert!(
            (gained[0] - 1.0).abs() < 2e-3,
            "K = {stiffness}: default mode {}",
            gained[0]
        );
        if stiffness >= 1.0 {
            assert!(
                (gained[1] - 1.0).abs() > 0.05,
                "K = {stiffness}: v1912's unbalanced source should show ({})",
                gained[1]
            );
        }
    }
}
