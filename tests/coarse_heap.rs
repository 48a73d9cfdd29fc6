//! A heap of coarse beads held by the MPPIC packing model: 14 mm glass beads dropped onto the floor of
//! a closed water box of 10 mm cells (d/dx 1.4, PCM volume fraction 1.44 per bead), coarse-grained
//! (b = 3 d), with the explicit and the implicit packing model reading the smoothed volume fraction.
//! Checked: the smoothed fraction never exceeds alphaMax (the run's over-packing check would stop
//! it), no bead passes the floor, the bed's height (twice the beads' mean height) is the packed
//! height N V_bead / (A alphaPacked) within one bead diameter, and the run is stable to its end.
//! `HEAP_BEADS`/`HEAP_END` (default 120 beads, 0.6 s here) set the size of the run; validation/run
//! runs 500 beads to 2 s.

mod coarse_cases;
mod common;

use coarse_cases::{ALPHA_MAX, ALPHA_PACKED, BoxCase, Packing, sphere};
use coarsefoam::cloud::parcels::Parcels;

/// What one heap run showed.
#[derive(Debug)]
pub struct Heap {
    /// Largest smoothed cell volume fraction over the steps.
    pub max_fraction: f64,
    /// Lowest bead centre at the end (m).
    pub z_min: f64,
    /// Twice the beads' mean height at the end (m).
    pub height: f64,
    /// N V_bead / (A alphaPacked) (m).
    pub packed: f64,
    /// Largest bead speed at the end (m/s).
    pub u_max: f64,
}

fn env_or<T: std::str::FromStr>(key: &str, default: T) -> T {
    std::env::var(key)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Drops `n` beads of 14 mm in a `w` x `w` box onto its floor with `packing`, runs to `end` (s).
pub fn heap(name: &str, n: usize, w: f64, end: f64, packing: Packing) -> Heap {
    let d = 0.014;
    let area = w * w;
    let packed = n as f64 * sphere(d) / (area * ALPHA_PACKED);
    let top = 3.0 * packed + 0.05;
    let mut case = BoxCase::new([w, w, ((top + 0.02) / 0.01).ceil() * 0.01], 0.01);
    for x in coarse_cases::lattice(
        n,
        [0.008, 0.008, 1.2 * packed],
        [w - 0.008, w - 0.008, top],
        11,
    ) {
        case.beads.push((d, x));
    }
    case.packing = packing;
    case.end = end;
    case.write = end;
    case.e = 0.3;
    let dir = common::scratch(name);
    case.write(&dir);
    let log = common::coarsefoam_ok(&["run"], &dir);
    let max_fraction = coarse_cases::max_smoothed_fraction(&log);
    let t = format!("{end}");
    let p = Parcels::read(&dir.join(&t), "kinematicCloud").expect("parcels at the end");
    assert_eq!(p.len(), n, "{name}: beads lost");
    let x = coarse_cases::beads_at(&dir, &t);
    let z_min = x.iter().map(|b| b.0[2]).fold(f64::INFINITY, f64::min);
    let height = 2.0 * x.iter().map(|b| b.0[2]).sum::<f64>() / n as f64;
    let u_max = p.u.iter().map(|u| u.norm()).fold(0.0, f64::max);
    Heap {
        max_fraction,
        z_min,
        height,
        packed,
        u_max,
    }
}

/// The box width for `n` beads: 0.05 m up to 150 beads (packed height 0.115 m at 120), else 0.1 m
/// (0.12 m at 500): a bed some three bandwidths high, so that the smoothed fraction inside it is
/// the bed's own (a bed thinner than the kernel is seen thinned out: 120 beads on a 0.1 m floor
/// rest in one cell layer at a smoothed 0.52, below alphaPacked, and no packing force rises).
fn width(n: usize) -> f64 {
    if n <= 150 { 0.05 } else { 0.1 }
}

fn check(name: &str, h: &Heap) {
    println!("{name}: {h:?}");
    assert!(
        h.max_fraction > 0.3 && h.max_fraction <= ALPHA_MAX,
        "{name}: max smoothed fraction {}",
        h.max_fraction
    );
    assert!(h.z_min >= 0.0, "{name}: a bead at z = {}", h.z_min);
    assert!(
        (h.height - h.packed).abs() <= 0.014,
        "{name}: bed height {} vs packed {}",
        h.height,
        h.packed
    );
}

#[test]
#[ignore = "open (issue 13 item 3): at ff705c8 the explicit model lets the smoothed fraction pass alphaMax at 1.7 s, the implicit one holds the beads 2.7x above the packed height"]
fn a_heap_of_coarse_beads_rests_on_the_explicit_packing_model() {
    let n = env_or("HEAP_BEADS", 120);
    let end = env_or("HEAP_END", 0.6);
    let h = heap("coarse_heap_explicit", n, width(n), end, Packing::Explicit);
    check("explicit", &h);
}

#[test]
#[ignore = "open (issue 13 item 3): see the explicit test"]
fn a_heap_of_coarse_beads_rests_on_the_implicit_packing_model() {
    let n = env_or("HEAP_BEADS", 120);
    let end = env_or("HEAP_END", 0.6);
    let h = heap("coarse_heap_implicit", n, width(n), end, Packing::Implicit);
    check("implicit", &h);
}
