//! Bounded overload (issue 16): a move whose tracking would take far more work than the step is worth
//! stops, within a bound on the work the tracking reports, with a message naming the cause. Before
//! (5ae1dce) the same moves had no bound: the column variants below track for minutes in step 1
//! (their implicit packing correction moves parcels at about 1e21 m/s between the e = 1 walls of the
//! one-cell column), and so does MPPICFoam. Nothing here is timed: the tests check the step the run
//! stopped in and the work counters the tracking reports.

mod cloud_cases;
mod common;

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use cloud_cases::{control, our_mesh};
use coarsefoam::cloud::motion::budget::{CHUNK_SHIFT, MAX_SUB_STEPS, WORK_PER_ITEM};
use coarsefoam::cloud::motion::track::{TrackStats, Tracker};
use coarsefoam::cloud::motion::{Fates, Mode, Motion, MoveScratch};
use coarsefoam::cloud::parcels::{Parcel, Parcels};
use coarsefoam::cloud::settings::Interaction;
use coarsefoam::mesh::boxmesh::box_mesh;
use coarsefoam::mesh::geometry::Geometry;
use coarsefoam::run::{RunOptions, run};

const COLUMN: &str = "/usr/share/doc/openfoam-examples/examples/lagrangian/MPPICFoam/column";

/// `n` parcels spread over the column of `tr`, each at speed `speed` (m/s) in a direction of its
/// own (a fixed sequence, no random stream).
fn fast_parcels(tr: &Tracker, n: usize, size: [f64; 3], speed: f64) -> Parcels {
    let mut p = Parcels::default();
    for i in 0..n {
        let f = |k: usize| ((i * k + 7) % 97) as f64 / 97.0;
        let x = Vector3::new(
            (0.05 + 0.9 * f(13)) * size[0],
            (0.05 + 0.9 * f(29)) * size[1],
            (0.05 + 0.9 * f(41)) * size[2],
        );
        let dir = Vector3::new(f(17) - 0.5, f(23) - 0.5, f(31) - 0.45).normalize();
        let b = tr.locate(x, None).expect("inside the column");
        p.push(Parcel {
            x,
            coords: b.coords,
            cell: b.cell,
            tet_face: b.tet_face,
            tet_pt: b.tet_pt,
            u: dir * speed,
            d: 3e-4,
            rho: 2526.0,
            n_particle: 1.0,
            type_id: -1,
            orig_id: i as i64,
        });
    }
    p
}

/// A move of parcels at 1e21 m/s in a one-cell-wide column with e = 1 walls (the column tutorial's
/// mesh and walls) stops with an error naming the fastest parcel and its Courant number, having
/// done at most the bound's work plus one uncharged chunk per work item; a move of the same parcels
/// at 0.1 m/s is within the bound and unchanged by it, in both modes.
#[test]
fn a_fast_move_in_the_column_stops_within_the_work_bound() {
    let size = [0.0184, 0.0184, 0.3];
    let m = box_mesh([1, 1, 40], size);
    let g = Geometry::new(&m);
    let tr = Tracker::new(&m, &g);
    let n = 2873;
    for mode in [Mode::Accurate, Mode::V1912] {
        let motion = Motion {
            tracker: &tr,
            interaction: vec![Interaction::Rebound { e: 1.0, mu: 0.0 }; m.patches.len()],
            is_wall: vec![true; m.patches.len()],
            max_co: 0.3,
            cell_length: g.cell_volumes.iter().map(|v| v.cbrt()).collect(),
            gravity: None,
            rho_c: 1.2,
            integration: coarsefoam::cloud::motion::integration_for(&mode.quirks()),
            quirks: mode.quirks(),
            reduced: None,
            budget: Default::default(),
        };
        let (mut keep, mut fates, mut scratch) = (
            Vec::new(),
            Fates::new(m.patches.len()),
            MoveScratch::default(),
        );
        let dt = 2e-4;

        let mut p = fast_parcels(&tr, n, size, 1e21);
        let before = p.x.clone();
        let mut stats = TrackStats::default();
        let mut move_all = |p: &mut Parcels, stats: &mut TrackStats| {
            motion.move_all(p, dt, n, &[], &mut keep, &mut fates, stats, &mut scratch)
        };
        let e = move_all(&mut p, &mut stats)
            .expect_err("beyond the bound")
            .to_string();
        assert!(
            e.contains("tracking in this move is beyond its bound")
                && e.contains("the fastest parcel is parcel")
                && e.contains("Courant number |U| deltaT / cell length = 1.4")
                && e.contains("too large for the parcels' velocities"),
            "{mode:?}: {e}"
        );
        let limit = WORK_PER_ITEM * (n + 40) as u64;
        // Each work item (256 parcels) may hold back less than one chunk, and each thread finish
        // the sub-step it is in (at most a few tet steps at 0.3 of a cell).
        let items = n.div_ceil(256) as u64;
        let slack = (items + 64) << CHUNK_SHIFT;
        assert!(
            stats.work() <= limit + slack,
            "{mode:?}: work {} beyond {limit} + {slack}",
            stats.work()
        );
        // Without the bound one parcel alone would take MAX_SUB_STEPS sub-steps.
        assert!(stats.work() < MAX_SUB_STEPS as u64 * n as u64 / 100);
        // The parcels are left as they were at the move's start.
        assert_eq!(p.x, before, "{mode:?}");

        // The same parcels at 0.1 m/s: within the bound, every parcel moved.
        let mut p = fast_parcels(&tr, n, size, 0.1);
        let mut stats = TrackStats::default();
        move_all(&mut p, &mut stats).expect("within the bound");
        // v1912 limits a sub-step's time fraction to maxCo too: 4 sub-steps of about a tet step.
        assert!(stats.work() <= 10 * n as u64, "{mode:?}: {stats:?}");
        assert!(p.x.iter().zip(&before).all(|(a, b)| a != b), "{mode:?}");
    }
}

/// The column tutorial, meshed, with deltaT `dt`, nParticle `n_particle`, diameter `d` (m) and
/// alphaMax `alpha_max`, run to `end`.
fn column(name: &str, dt: &str, end: &str, n_particle: &str, d: &str, alpha_max: &str) -> PathBuf {
    let dir = common::scratch(name);
    common::copy_tree(Path::new(COLUMN), &dir);
    our_mesh(&dir);
    control(&dir, end, "startTime", "ascii");
    let cd = dir.join("system/controlDict");
    let text = std::fs::read_to_string(&cd).unwrap();
    let text = text
        .replace("deltaT          2e-4;", &format!("deltaT {dt};"))
        .replace("writeInterval   0.01;", &format!("writeInterval {end};"));
    std::fs::write(&cd, text).unwrap();
    let cp = dir.join("constant/kinematicCloudProperties");
    let text = std::fs::read_to_string(&cp).unwrap();
    for from in [
        "nParticle       750;",
        "value   0.0003;",
        "alphaMax        0.9;",
    ] {
        assert!(text.contains(from), "{}: no '{from}'", cp.display());
    }
    let text = text
        .replace("nParticle       750;", &format!("nParticle {n_particle};"))
        .replace("value   0.0003;", &format!("value {d};"))
        .replace("alphaMax        0.9;", &format!("alphaMax {alpha_max};"));
    std::fs::write(&cp, text).unwrap();
    dir
}

/// Time directories other than 0 in `case`.
fn written(case: &Path) -> Vec<String> {
    let mut out: Vec<String> = std::fs::read_dir(case)
        .unwrap()
        .filter_map(|d| d.ok())
        .map(|d| d.file_name().to_string_lossy().into_owned())
        .filter(|n| n.parse::<f64>().is_ok_and(|t| t != 0.0))
        .collect();
    out.sort();
    out
}

/// Three of the stress matrix's worst column variants (scripts/overload-matrix; each tracked for
/// minutes in step 1 on 5ae1dce): they stop in the step named, in the implicit packing's correction
/// pass, naming the volume fraction, the fastest parcel and its Courant number, and write nothing.
#[test]
fn worst_column_variants_stop_with_the_cause() {
    // The column's volume (m^3) and its start bed's 2873 parcels: the mean volume fraction.
    let column_volume = 0.0184 * 0.0184 * 0.3;
    let mean = |n_particle: f64, d: f64| {
        2873.0 * n_particle * std::f64::consts::PI / 6.0 * d * d * d / column_volume
    };
    // (name, deltaT, endTime, nParticle, d, alphaMax, mode, time of the stop, the least volume
    // fraction the message must name, if checked: at least 1, where the stress is singular)
    let rows = [
        // nParticle x0.1, d = 0.1 cell (1.36 mm), alphaMax 0.6: the mean fraction is 2.8.
        (
            "ov_np01_d01",
            "2e-4",
            "0.004",
            "75",
            "0.00136",
            "0.6",
            Mode::Accurate,
            "0.0002",
            Some(mean(75.0, 0.00136)),
        ),
        // nParticle x10, d = 1 cell (13.6 mm, coarse grained), alphaMax 0.6.
        (
            "ov_np10_d1",
            "2e-4",
            "0.004",
            "7500",
            "0.0136",
            "0.6",
            Mode::Accurate,
            "0.0002",
            None,
        ),
        // The tutorial's parcels at deltaT x100: the bed packs beyond 1 at the floor in step 4.
        (
            "ov_dt100",
            "0.02",
            "0.4",
            "750",
            "0.0003",
            "0.9",
            Mode::Accurate,
            "0.08",
            Some(1.0),
        ),
        // The first row in --compat v1912 (MPPICFoam tracks it for minutes too).
        (
            "ov_np01_d01_v1912",
            "2e-4",
            "0.004",
            "75",
            "0.00136",
            "0.6",
            Mode::V1912,
            "0.0002",
            None,
        ),
    ];
    for (name, dt, end, np, d, amax, mode, at, fraction) in rows {
        let case = column(name, dt, end, np, d, amax);
        let opts = RunOptions {
            mode,
            quiet: true,
            ..Default::default()
        };
        let e = match run(&case, &opts) {
            Ok(s) => panic!("{name}: ran {} steps, expected a stop", s.steps),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains(&format!("Time = {at}: implicit packing correction"))
                && e.contains("tracking in this move is beyond its bound")
                && e.contains("the fastest parcel is parcel")
                && e.contains("Courant number |U| deltaT / cell length = "),
            "{name}: {e}"
        );
        if let Some(least) = fraction {
            let reached: f64 = e
                .split("volume fraction reaches ")
                .nth(1)
                .and_then(|r| r.split_whitespace().next())
                .and_then(|v| v.parse().ok())
                .unwrap_or_else(|| panic!("{name}: no volume fraction in {e}"));
            assert!(
                reached >= least && e.contains("the particle stress is singular"),
                "{name}: {reached} < {least}: {e}"
            );
        }
        assert!(written(&case).is_empty(), "{name}: {:?}", written(&case));
    }
}
