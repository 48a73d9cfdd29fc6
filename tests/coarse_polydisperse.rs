//! CoarseMP-PIC with many sizes in the run: a 2/8/20 mm mix of glass beads in a closed water box of
//! 10 mm cells. Each bead's volume and momentum source are smoothed to b(d) = 3 d (the 2 mm beads,
//! b = 6 mm below the cells, stay PCM); the solid volume the fluid sees and the momentum it gets are
//! the parcels' own to round-off; bad `coarseGraining` entries are refused with their place.

mod coarse_cases;
mod common;

use std::path::Path;

use coarse_cases::{BoxCase, sphere};
use nalgebra::Vector3;

/// The mix: two 20 mm, four 8 mm and twenty 2 mm beads at rest in a 0.1 x 0.1 x 0.2 m box.
fn mix() -> BoxCase {
    let mut c = BoxCase::new([0.1, 0.1, 0.2], 0.01);
    for (k, x) in [[0.045, 0.052, 0.12], [0.062, 0.041, 0.07]]
        .iter()
        .enumerate()
    {
        c.beads.push((0.020, *x));
        c.beads.push((0.008, [0.02 + 0.06 * k as f64, 0.03, 0.15]));
        c.beads.push((0.008, [0.03, 0.02 + 0.06 * k as f64, 0.05]));
    }
    for x in coarse_cases::lattice(20, [0.01, 0.01, 0.1], [0.09, 0.09, 0.19], 7) {
        c.beads.push((0.002, x));
    }
    c.end = 0.005;
    c.write = 0.005;
    c
}

fn cell_values<T: coarsefoam::field::FieldValue>(dir: &Path, file: &str, key: &str) -> Vec<T> {
    let f = coarsefoam::foam::read_file(&dir.join(file)).unwrap();
    coarsefoam::field::read_values::<T>(&f.body, key, 2000).unwrap()
}

#[test]
fn every_size_is_smoothed_to_its_own_bandwidth_and_the_volume_is_kept() {
    let dir = common::scratch("coarse_poly_mix");
    let case = mix();
    case.write(&dir);
    let log = common::coarsefoam_ok(&["run"], &dir);
    for want in [
        "Coarse graining: diffusion of theta and the momentum source, bandwidth 0.06 m (3.000 d_max)",
        "Coarse graining: per size class, b(d) = 3 d (every class in one pass); particles below d = \
         3.333 mm (b(d) under the smallest cell, 10.000 mm) stay PCM",
        "bandwidth 60.000 mm (pseudo time b^2/4 = 9.0000e-4 m^2), smoothed",
        "bandwidth 24.000 mm (pseudo time b^2/4 = 1.4400e-4 m^2), smoothed",
        "particles with b(d) < 10.000 mm (the smallest cell), not smoothed (PCM)",
    ] {
        assert!(log.contains(want), "missing {want:?} in\n{log}");
    }
    let alpha: Vec<f64> = cell_values(&dir, "0.005/alpha.water", "internalField");
    let solid: f64 = alpha.iter().map(|a| (1.0 - a) * 1e-6).sum();
    let want: f64 = case.beads.iter().map(|b| sphere(b.0)).sum();
    assert!(
        (solid / want - 1.0).abs() < 1e-12,
        "solid volume seen {solid} vs beads {want}"
    );
    // A 20 mm bead alone in a 10 mm cell is a PCM volume fraction of 4.19: smoothed, the fluid
    // sees at least 90 % water everywhere.
    let min = alpha.iter().cloned().fold(1.0, f64::min);
    assert!(min > 0.9, "min alpha.water {min}");
}

#[test]
fn the_momentum_sources_of_every_class_keep_their_total() {
    // One step: with smoothSources on the exchange of each class is spread over its kernel, off it
    // stays in the beads' cells; the totals agree to round-off, and the peak drops.
    let mut got = Vec::new();
    for (name, switch) in [("coarse_poly_src_on", "on"), ("coarse_poly_src_off", "off")] {
        let dir = common::scratch(name);
        let mut case = mix();
        case.end = 0.001;
        case.write = 0.001;
        case.coarse = format!("    smoothSources {switch};");
        case.write(&dir);
        common::coarsefoam_ok(&["run"], &dir);
        let u: Vec<Vector3<f64>> = cell_values(&dir, "0.001/kinematicCloud:UTrans", "value");
        let c: Vec<f64> = cell_values(&dir, "0.001/kinematicCloud:UCoeff", "value");
        got.push((u, c));
    }
    let total = |v: &[Vector3<f64>]| v.iter().fold(Vector3::zeros(), |a, b| a + b);
    let (on, off) = (total(&got[0].0), total(&got[1].0));
    assert!(off.z.abs() > 0.0);
    assert!(
        (on - off).norm() < 1e-12 * off.norm(),
        "UTrans {on} vs {off}"
    );
    let (con, coff): (f64, f64) = (got[0].1.iter().sum(), got[1].1.iter().sum());
    assert!((con / coff - 1.0).abs() < 1e-12, "UCoeff {con} vs {coff}");
    let peak = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
    assert!(peak(&got[0].1) < 0.5 * peak(&got[1].1));
}

#[test]
fn one_pass_and_one_pass_per_class_agree() {
    let mut alphas = Vec::new();
    for (name, pass) in [
        ("coarse_poly_one", "onePass"),
        ("coarse_poly_each", "eachClass"),
    ] {
        let dir = common::scratch(name);
        let mut case = mix();
        case.coarse = format!("    classSmoothing {pass};");
        case.write(&dir);
        common::coarsefoam_ok(&["run"], &dir);
        alphas.push(cell_values::<f64>(
            &dir,
            "0.005/alpha.water",
            "internalField",
        ));
    }
    let peak = alphas[1].iter().map(|a| 1.0 - a).fold(0.0, f64::max);
    let diff = alphas[0]
        .iter()
        .zip(&alphas[1])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(diff > 0.0 && diff < 0.01 * peak, "{diff} of {peak}");
}

#[test]
fn bad_coarse_graining_entries_are_refused_and_a_narrow_bandwidth_is_warned() {
    for (entry, want) in [
        (
            "    bandWidthDiameters 0;",
            "bandWidthDiameters 0: a number above 0",
        ),
        (
            "    bandWidthDiameters -1.5;",
            "bandWidthDiameters -1.5: a number above 0",
        ),
        (
            "    bandwidth 0.04;",
            "unknown keyword 'bandwidth'; accepted: method bandWidthDiameters diffusionBandWidth",
        ),
    ] {
        let dir = common::scratch("coarse_poly_bad");
        let mut case = mix();
        case.coarse = entry.into();
        case.write(&dir);
        let out = common::coarsefoam(&["run"], &dir);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{entry}: accepted");
        assert!(
            err.contains(want) && err.contains("kinematicCloudProperties"),
            "{entry}: {err}"
        );
        assert!(!dir.join("0.005").exists(), "{entry}: wrote a time");
    }
    let dir = common::scratch("coarse_poly_narrow");
    let mut case = mix();
    case.coarse = "    diffusionBandWidth 0.004;".into();
    case.write(&dir);
    // The warning comes before the first step; the 20 mm beads then stay above alphaMax in their
    // cells (3.18) and the run's bounds check stops it.
    let out = common::coarsefoam(&["run"], &dir);
    let log = String::from_utf8_lossy(&out.stdout);
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("outside [0, alphaMax = 0.9]"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = log
        .lines()
        .find(|l| {
            l.starts_with("Warning: coarseGraining: bandwidth 4.000 mm is below the smallest cell")
        })
        .unwrap_or_else(|| panic!("no warning in\n{log}"));
    // One sub-step of dtau = b^2/4 = 4e-6 m^2 moves 6 dtau/dx^2 = 0.24 out of the cell.
    assert!(
        line.contains("keeps 0.7600 of a particle's volume"),
        "{line}"
    );
}
