//! MPPICFoam's cyclone tutorial (issue 12's LES must-show): LES kEqn with nutk/kqR walls, patch
//! injection, on the mesh OpenFOAM's blockMesh and snappyHexMesh make at test time from the
//! installed openfoam-examples package (its GPL data is read there, never committed).
//!
//! * The tutorial runs with `coarsefoam run` as it is (only endTime cut to 20 steps, so that CI can
//!   run it; its injection starts at SOI = 1 s, so these steps have no parcels), and with SOI 0 (the
//!   MPPIC sub-models, implicit packing and stochastic isotropy, acting on the injected parcels).
//! * The reference is DPMFoam, not MPPICFoam: Debian's MPPICFoam binary is miscompiled on skewed
//!   meshes (on this one its first step takes k.air from 1 to an average of 4e-9, and with parcels
//!   from t = 0 it dies with a floating-point exception in the k solve at step 5), while Debian's
//!   DPMFoam, the same carrier and turbulence model with the cloud's MPPIC part left out, runs.
//!   So both codes run the tutorial with SOI 0 and what DPMFoam cannot read switched off in both:
//!   `packingModel none`, `isotropyModel none` (dampingModel is already none), plus the
//!   `collisionModel none` DPMFoam's colliding cloud requires (v1912's DPMFoam.C builds a
//!   basicKinematicCollidingCloud). Everything else is the tutorial's: its mesh, LES kEqn, walls,
//!   solvers and tolerances, patch injection of 100 644 parcels/s, drag, gravity, rebound walls.
//! * coarsefoam runs it in `--compat v1912`, as its MPPICFoam comparisons do: v1912 moves a parcel
//!   over its injection interval when it is injected and then over the whole step (Cloud::move
//!   resets the step fraction), which the default mode does not (there the first step's parcels
//!   differ from DPMFoam's by 1.6 % in kinetic energy, and agree to the printed digits in
//!   `--compat v1912`).
//! * Compared, from each code's cloud log at every step: parcels in the system, mass in the system,
//!   the system's escaped parcels and mass, |linear momentum| and the linear kinetic energy.
//!
//! In CI (`cyclone_tutorial_runs_and_matches_dpmfoam`): 50 steps (0.01 s); parcels, mass and escape
//! equal, |momentum| and kinetic energy within 1e-4 (the logs' 6 digits; measured: equal to them). The full 0.1 s table is the ignored `cyclone_table`,
//! run by scripts/cyclone (CYCLONE_END, CYCLONE_TABLE, CYCLONE_TIGHT: tolerances 1e-12, relTol 0).

mod carrier_common;

use std::path::{Path, PathBuf};

use carrier_common::{edit, foam_run_ok, gunzip_tree, scratch, tutorials, worst, written_times};

/// The tutorial meshed by OpenFOAM in `dir` (blockMesh, then snappyHexMesh -overwrite on the
/// tutorials' cyclone.stl.gz, as its Allrun does).
fn meshed(dir: &Path) -> PathBuf {
    let src = tutorials().join("lagrangian/MPPICFoam/cyclone");
    let c = dir.join("cyclone");
    carrier_common::copy_tree(&src, &c);
    gunzip_tree(&c);
    std::fs::copy(
        tutorials().join("resources/geometry/cyclone.stl.gz"),
        c.join("constant/triSurface/cyclone.stl.gz"),
    )
    .expect("cyclone.stl.gz");
    foam_run_ok(&c, "blockMesh");
    foam_run_ok(&c, "snappyHexMesh -overwrite");
    c
}

/// A copy of the meshed case `from` at `to`, ending at `end` (one write there).
fn copy_case(from: &Path, to: &Path, end: &str) {
    carrier_common::copy_tree(from, to);
    edit(
        &to.join("system/controlDict"),
        &[
            (r"\nendTime\s+[^;]+;", &format!("\nendTime {end};")),
            (
                r"\nwriteInterval\s+[^;]+;",
                &format!("\nwriteInterval {end};"),
            ),
        ],
    );
}

/// Injection from t = 0 (SOI 0).
fn inject_from_start(c: &Path) {
    edit(
        &c.join("constant/kinematicCloudProperties"),
        &[(r"\n(\s*)SOI\s+1;", "\n${1}SOI 0;")],
    );
}

/// The DPMFoam variant of `c`: SOI 0, the MPPIC sub-models off, collisionModel none,
/// application DPMFoam.
fn dpm_variant(c: &Path) {
    inject_from_start(c);
    edit(
        &c.join("constant/kinematicCloudProperties"),
        &[
            (
                r"\n(\s*)packingModel\s+implicit;",
                "\n${1}packingModel none;",
            ),
            (
                r"\n(\s*)isotropyModel\s+stochastic;",
                "\n${1}isotropyModel none;\n${1}collisionModel none;",
            ),
        ],
    );
    edit(
        &c.join("system/controlDict"),
        &[(r"\napplication\s+MPPICFoam;", "\napplication DPMFoam;")],
    );
    let text = std::fs::read_to_string(c.join("constant/kinematicCloudProperties")).expect("read");
    for want in [
        "SOI 0;",
        "packingModel none;",
        "isotropyModel none;",
        "collisionModel none;",
        "dampingModel none;",
    ] {
        assert!(text.contains(want), "{want} missing:\n{text}");
    }
}

/// One step's cloud figures from a log.
#[derive(Clone, Copy, Debug, Default)]
struct Step {
    time: f64,
    parcels: f64,
    mass: f64,
    escaped: f64,
    escaped_mass: f64,
    momentum: f64,
    energy: f64,
}

/// The number after `=` on `line`, or the two of an `escape = n, m` line.
fn values(line: &str) -> Vec<f64> {
    line.split_once('=')
        .map(|(_, v)| {
            v.split(|c: char| c == ',' || c.is_whitespace())
                .filter_map(|w| w.parse().ok())
                .collect()
        })
        .unwrap_or_default()
}

/// Every step's cloud figures in `log` (v1912's cloud info block, which coarsefoam prints the
/// same way), keyed by the `Time = ` line before it.
fn steps(log: &str) -> Vec<Step> {
    let mut out = Vec::new();
    let mut cur: Option<Step> = None;
    let mut system_fate = false;
    for line in log.lines() {
        let t = line.trim();
        if let Some(v) = line.strip_prefix("Time = ") {
            if let Some(s) = cur.take() {
                out.push(s);
            }
            cur = v.trim().parse().ok().map(|time| Step {
                time,
                ..Step::default()
            });
            continue;
        }
        let Some(s) = cur.as_mut() else { continue };
        let v = values(t);
        if t.starts_with("Current number of parcels") {
            s.parcels = v[0];
        } else if t.starts_with("Current mass in system") {
            s.mass = v[0];
        } else if t.starts_with("|Linear momentum|") {
            s.momentum = v[0];
        } else if t.starts_with("Linear kinetic energy") {
            s.energy = v[0];
        } else if t.starts_with("Parcel fate: system") {
            system_fate = true;
        } else if system_fate && t.starts_with("- escape") {
            s.escaped = v[0];
            s.escaped_mass = v[1];
            system_fate = false;
        }
    }
    out.extend(cur);
    out
}

/// Runs `cmd` (an OpenFOAM solver, or `coarsefoam run` when `None`) in `c`, `compat` passing
/// `--compat v1912` to coarsefoam; returns the log.
fn run(c: &Path, cmd: Option<&str>, compat: bool) -> String {
    let log = match cmd {
        Some(app) => String::from_utf8_lossy(&foam_run_ok(c, app).stdout).into_owned(),
        None => {
            let mut args = vec!["run"];
            if compat {
                args.extend(["--compat", "v1912"]);
            }
            carrier_common::coarsefoam_ok(&args, c)
        }
    };
    std::fs::write(c.join(format!("log.{}", cmd.unwrap_or("coarsefoam"))), &log).expect("log");
    log
}

/// |a - b| / |b| (0 when both are 0).
fn rel(a: f64, b: f64) -> f64 {
    if a == b { 0.0 } else { (a - b).abs() / b.abs() }
}

/// The DPMFoam variant run by both codes to `end` from the meshed case; the steps of each
/// (DPMFoam's first).
fn both(base: &Path, mesh: &Path, end: &str, tight: bool) -> (Vec<Step>, Vec<Step>) {
    let (a, b) = (base.join("dpmfoam"), base.join("coarsefoam"));
    for c in [&a, &b] {
        copy_case(mesh, c, end);
        dpm_variant(c);
        if tight {
            edit(
                &c.join("system/fvSolution"),
                &[
                    (r"tolerance\s+[^;]+;", "tolerance 1e-12;"),
                    (r"relTol\s+[^;]+;", "relTol 0;"),
                ],
            );
        }
    }
    let foam = steps(&run(&a, Some("DPMFoam"), false));
    let ours = steps(&run(&b, None, true));
    assert_eq!(foam.len(), ours.len(), "steps: DPMFoam and coarsefoam");
    assert!(!foam.is_empty(), "no steps in DPMFoam's log");
    (foam, ours)
}

/// The worst differences over the steps: relative for parcels, mass, escaped parcels and mass,
/// |momentum| and energy, in that order.
fn worst_steps(foam: &[Step], ours: &[Step]) -> [f64; 6] {
    let mut w = [0.0f64; 6];
    for (f, o) in foam.iter().zip(ours) {
        assert!(rel(o.time, f.time) < 1e-12, "{f:?} / {o:?}");
        let d = [
            rel(o.parcels, f.parcels),
            rel(o.mass, f.mass),
            rel(o.escaped, f.escaped),
            rel(o.escaped_mass, f.escaped_mass),
            rel(o.momentum, f.momentum),
            rel(o.energy, f.energy),
        ];
        for (a, b) in w.iter_mut().zip(d) {
            *a = a.max(b);
        }
    }
    w
}

/// The worst relative differences (momentum, energy) over the steps, asserting the parcels and
/// escaped parcels equal and the masses within 1e-6.
fn check(foam: &[Step], ours: &[Step]) -> (f64, f64) {
    let w = worst_steps(foam, ours);
    assert!(
        w[0] == 0.0 && w[2] == 0.0 && w[1] < 1e-6 && w[3] < 1e-6,
        "parcels, mass, escaped, escaped mass: {w:?}"
    );
    (w[4], w[5])
}

#[test]
fn cyclone_tutorial_runs_and_matches_dpmfoam() {
    let base = scratch("cyclone");
    let mesh = meshed(&base);
    // The tutorial as it is, 20 steps: LES kEqn, no parcels before SOI = 1 s.
    let t = base.join("tutorial");
    copy_case(&mesh, &t, "0.004");
    let log = run(&t, None, false);
    assert_eq!(log.matches("Solving for k.air").count(), 20, "{log}");
    assert!(t.join("0.004/k.air").is_file() && t.join("0.004/nut.air").is_file());
    // With SOI 0: the MPPIC sub-models on the injected parcels.
    let s = base.join("soi0");
    copy_case(&mesh, &s, "0.004");
    inject_from_start(&s);
    let st = steps(&run(&s, None, false));
    assert_eq!(st.len(), 20);
    let last = st.last().expect("a step");
    assert!(last.parcels > 300.0 && last.mass > 0.0, "{last:?}");
    assert!(
        s.join("0.004/lagrangian/kinematicCloud/positions")
            .is_file()
    );
    // Against DPMFoam, 50 steps.
    let (foam, ours) = both(&base.join("dpm"), &mesh, "0.01", false);
    assert_eq!(foam.len(), 50);
    let (wm, we) = check(&foam, &ours);
    let (f, o) = (foam.last().expect("step"), ours.last().expect("step"));
    println!("cyclone 0.01 s: DPMFoam {f:?}\ncoarsefoam {o:?}\nworst |p| {wm:.3e}, KE {we:.3e}");
    assert!(f.parcels > 1000.0, "{f:?}");
    // The logs print 6 digits: within 1e-4 is equal to them up to the last one's rounding.
    assert!(wm < 1e-4 && we < 1e-4, "momentum {wm:.3e}, energy {we:.3e}");
}

/// The table of scripts/cyclone: both codes to CYCLONE_END (0.1 s) and a row every 0.01 s.
#[test]
#[ignore]
fn cyclone_table() {
    let end = std::env::var("CYCLONE_END").unwrap_or_else(|_| "0.1".into());
    let tight = std::env::var("CYCLONE_TIGHT").is_ok_and(|v| v == "1");
    let base = scratch(if tight {
        "cyclone_table_tight"
    } else {
        "cyclone_table"
    });
    let mesh = meshed(&base);
    let cells = std::fs::read(mesh.join("constant/polyMesh/owner"))
        .ok()
        .map(|b| String::from_utf8_lossy(&b).into_owned())
        .and_then(|t| {
            t.split("nCells:")
                .nth(1)
                .and_then(|r| r.split_whitespace().next().map(str::to_string))
        })
        .unwrap_or_default();
    let (foam, ours) = both(&base.join("dpm"), &mesh, &end, tight);
    let mut md = format!(
        "Cyclone, {cells} cells, DPMFoam (v1912) against coarsefoam, SOI 0, MPPIC sub-models off in \
         both{}; per 0.01 s.\n\n| t (s) | parcels DPMFoam | parcels coarsefoam | mass in system \
         (kg) DPMFoam / coarsefoam | escaped (n, kg) DPMFoam / coarsefoam | \\|momentum\\| \
         DPMFoam | coarsefoam | diff | kinetic energy DPMFoam | coarsefoam | diff |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
        if tight {
            ", every solver at tolerance 1e-12, relTol 0"
        } else {
            ", the tutorial's solver tolerances"
        }
    );
    for (f, o) in foam.iter().zip(&ours) {
        let k = (f.time / 0.01).round();
        if (f.time - k * 0.01).abs() > 1e-9 {
            continue;
        }
        md += &format!(
            "| {} | {} | {} | {} / {} | {}, {} / {}, {} | {} | {} | {:.2e} | {} | {} | {:.2e} |\n",
            f.time,
            f.parcels,
            o.parcels,
            f.mass,
            o.mass,
            f.escaped,
            f.escaped_mass,
            o.escaped,
            o.escaped_mass,
            f.momentum,
            o.momentum,
            rel(o.momentum, f.momentum),
            f.energy,
            o.energy,
            rel(o.energy, f.energy)
        );
    }
    // Reported, not asserted (the CI test asserts): a longer run may part.
    let w = worst_steps(&foam, &ours);
    md += &format!(
        "\nWorst relative difference over every step: parcels {:.3e}, mass in system {:.3e}, \
         escaped parcels {:.3e}, escaped mass {:.3e}, |momentum| {:.3e}, kinetic energy {:.3e}.\n",
        w[0], w[1], w[2], w[3], w[4], w[5]
    );
    // The carrier at the end, relative to each field's maximum.
    let dir = base.join("dpm");
    let (a, b) = (dir.join("dpmfoam"), dir.join("coarsefoam"));
    let t = written_times(&a);
    assert_eq!(t, written_times(&b));
    let rows: Vec<String> = ["U.air", "p", "phi.air", "k.air", "nut.air"]
        .iter()
        .map(|f| format!("{f} {:.3e}", worst(&a, &b, &t[t.len() - 1], f)))
        .collect();
    md += &format!(
        "\nThe carrier at t = {}, worst difference relative to each field's maximum: {}.\n",
        t[t.len() - 1],
        rows.join(", ")
    );
    println!("{md}");
    if let Ok(p) = std::env::var("CYCLONE_TABLE") {
        std::fs::write(&p, &md).expect("write the table");
    }
}
