//! CoarseMP-PIC's physical cases (issue 13): hindered settling of 14 mm glass beads in water in a
//! closed tank (10 mm cells, d/dx 1.4) and a 2/8/20 mm mix settling in still water. The reduced
//! versions run in `cargo test`; the full ones are `#[ignore]`d and run by `validation/run`, which
//! passes `VALIDATION_OUT` (a file the results are appended to, one `key value` line each) and
//! writes the report.
//!
//! The reference: the drag law the cases run (WenYu: Schiller-Naumann C_D on Re = alpha_c |u_r| d /
//! nu, 0.44 above Re 1000, times alpha_c^-2.65) with gravity and buoyancy g (1 - rho_c/rho_p), and no
//! other force. In a closed tank the water flows up as the beads go down (zero net volume flux), so
//! a bead's slip is u_r = u_p / (1 - phi); the force balance gives u_r(phi) from u_t (single sphere,
//! alpha_c = 1). In the Newton regime (C_D constant, Re here ~ 10^4) u_r = u_t alpha_c^(2.65/2),
//! so u_p = u_t (1 - phi)^n with n = 1 + 2.65/2 = 2.325; the reference used is the exact balance
//! (`hindered_speed`), whose n is printed beside.

mod coarse_cases;
mod common;

use std::io::Write as _;
use std::path::Path;

use coarse_cases::{ALPHA_PACKED, BoxCase, Packing, sphere};

const G: f64 = 9.81;
const RHO_C: f64 = 1000.0;
const RHO_P: f64 = 2600.0;
const NU: f64 = 1e-6;

/// WenYu's C_D at Reynolds number `re` (alpha_c already in it).
fn cd(re: f64) -> f64 {
    if re < 1000.0 {
        24.0 / re * (1.0 + 0.15 * re.powf(0.687))
    } else {
        0.44
    }
}

/// The bead's speed (m/s, downward positive) in a closed tank at solid fraction `phi` with WenYu
/// drag: the slip u_r solves g (1 - rho_c/rho_p) = 3/4 rho_c/rho_p C_D(alpha_c u_r d/nu) u_r^2 / d
/// alpha_c^-2.65, and the bead moves at u_r (1 - phi). `phi` 0 gives the single sphere's u_t.
pub fn hindered_speed(d: f64, phi: f64) -> f64 {
    let ac = 1.0 - phi;
    let excess = |u: f64| {
        let re = ac * u * d / NU;
        G * (1.0 - RHO_C / RHO_P) - 0.75 * RHO_C / RHO_P * cd(re) * u * u / d * ac.powf(-2.65)
    };
    let (mut lo, mut hi) = (1e-9, 10.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if excess(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi) * ac
}

/// The Richardson-Zaki exponent the law implies at `phi`: ln(u/u_t) / ln(1 - phi).
pub fn exponent(d: f64, phi: f64) -> f64 {
    (hindered_speed(d, phi) / hindered_speed(d, 0.0)).ln() / (1.0 - phi).ln()
}

/// Appends `key value` to `VALIDATION_OUT`, if set.
fn record(key: &str, value: f64) {
    println!("{key} {value}");
    if let Ok(path) = std::env::var("VALIDATION_OUT") {
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .expect("VALIDATION_OUT");
        writeln!(f, "{key} {value}").expect("write");
    }
}

/// The beads' heights at every write time of `dir` (ascending times), per diameter filter.
fn heights(dir: &Path, times: &[String], keep: &dyn Fn(f64) -> bool) -> Vec<Vec<f64>> {
    times
        .iter()
        .map(|t| {
            coarse_cases::beads_at(dir, t)
                .into_iter()
                .filter(|b| keep(b.1))
                .map(|b| b.0[2])
                .collect()
        })
        .collect()
}

/// Least-squares slope of `y` against `x`.
fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// The `q` quantile of `v`.
fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[((s.len() - 1) as f64 * q).round() as usize]
}

/// Write times of a run from 0 to `end` every `every` (s), as the case names them.
fn times(end: f64, every: f64) -> Vec<String> {
    let n = (end / every).round() as usize;
    (1..=n)
        .map(|k| format!("{}", (k as f64 * every * 1e6).round() / 1e6))
        .collect()
}

/// What a hindered-settling run showed.
#[derive(Debug)]
pub struct Hindered {
    /// The top interface's speed (m/s, downward positive), fitted over the constant-rate part.
    pub interface: f64,
    /// The reference `hindered_speed`.
    pub reference: f64,
    /// The final bed height (m; twice the beads' mean height) and H0 phi0 / alphaPacked.
    pub bed: f64,
    pub bed_reference: f64,
    /// Largest smoothed volume fraction over the run.
    pub max_fraction: f64,
}

/// A suspension of 14 mm beads at `phi0` filling a `w` x `w` tank to `h0` (m), clear water above
/// to `h0 + 0.15`, explicit packing, run to `end` (s); the interface speed fitted between `fit.0`
/// and `fit.1` (s).
pub fn hindered(name: &str, phi0: f64, w: f64, h0: f64, end: f64, fit: (f64, f64)) -> Hindered {
    let d = 0.014;
    let n = (phi0 * w * w * h0 / sphere(d)).round() as usize;
    let mut case = BoxCase::new([w, w, h0 + 0.15], 0.01);
    for x in coarse_cases::lattice(n, [0.0, 0.0, 0.0], [w, w, h0], 5) {
        case.beads.push((d, x));
    }
    case.packing = Packing::Explicit;
    case.end = end;
    case.write = 0.02;
    case.e = 0.3;
    let dir = common::scratch(name);
    case.write(&dir);
    let log = common::coarsefoam_ok(&["run"], &dir);
    let t = times(end, 0.02);
    let z = heights(&dir, &t, &|_| true);
    let tops: Vec<f64> = z.iter().map(|v| quantile(v, 0.98)).collect();
    let tf: Vec<f64> = t.iter().map(|s| s.parse().expect("time")).collect();
    let (x, y): (Vec<f64>, Vec<f64>) = tf
        .iter()
        .zip(&tops)
        .filter(|(t, _)| **t >= fit.0 - 1e-9 && **t <= fit.1 + 1e-9)
        .map(|(a, b)| (*a, *b))
        .unzip();
    let last = z.last().expect("a write");
    let max_fraction = coarse_cases::max_smoothed_fraction(&log);
    Hindered {
        interface: -slope(&x, &y),
        reference: hindered_speed(d, phi0),
        bed: 2.0 * last.iter().sum::<f64>() / last.len() as f64,
        bed_reference: h0 * n as f64 * sphere(d) / (w * w * h0) / ALPHA_PACKED,
        max_fraction,
    }
}

fn report_hindered(tag: &str, phi0: f64, h: &Hindered) {
    record(&format!("{tag}.phi0"), phi0);
    record(&format!("{tag}.interface"), h.interface);
    record(&format!("{tag}.reference"), h.reference);
    record(&format!("{tag}.n"), exponent(0.014, phi0));
    record(&format!("{tag}.u_t"), hindered_speed(0.014, 0.0));
    record(&format!("{tag}.bed"), h.bed);
    record(&format!("{tag}.bed_reference"), h.bed_reference);
    record(&format!("{tag}.max_fraction"), h.max_fraction);
}

#[test]
fn the_reference_exponent_is_the_newton_regime_one() {
    // Re ~ 10^4: C_D is 0.44 and n = 1 + 2.65/2.
    for phi in [0.1, 0.2] {
        assert!(
            (exponent(0.014, phi) - 2.325).abs() < 1e-6,
            "{}",
            exponent(0.014, phi)
        );
    }
    let ut = hindered_speed(0.014, 0.0);
    let want = (4.0 / 3.0 * G * 0.014 * (RHO_P / RHO_C - 1.0) / 0.44).sqrt();
    assert!((ut / want - 1.0).abs() < 1e-9, "{ut} vs {want}");
}

#[test]
fn hindered_settling_reduced() {
    // 0.1 x 0.1 m tank (10 cells, b = 4.2 cells: the walls are within a kernel of most beads),
    // suspension 0.3 m high at phi0 0.1 (209 beads), 0.2 s from rest: the interface falls at the
    // law's hindered speed within 15 % (measured at ff705c8: -10.4 %, the fit window 0.08-0.2 s
    // still holds some of the acceleration). A coarse check that the suspension settles as a
    // hindered one (the single sphere's u_t is 28 % faster), not the validation figure.
    let h = hindered("coarse_hindered_reduced", 0.1, 0.1, 0.3, 0.2, (0.08, 0.2));
    report_hindered("hindered_reduced", 0.1, &h);
    assert!(
        (h.interface / h.reference - 1.0).abs() < 0.15,
        "interface {} vs {}",
        h.interface,
        h.reference
    );
    assert!(h.max_fraction < 0.9);
}

#[test]
#[ignore = "long: validation/run"]
fn hindered_settling_full() {
    for (tag, phi0) in [("hindered_0.1", 0.1), ("hindered_0.2", 0.2)] {
        let h = hindered(tag, phi0, 0.15, 0.6, 2.0, (0.1, 0.4));
        report_hindered(tag, phi0, &h);
    }
}

/// What a polydisperse run showed, per size: mean speed (m/s, downward) over the fit window, the
/// single-sphere and hindered references; and the solid volume the fluid saw against the beads'.
pub fn polydisperse(name: &str, w: f64, h0: f64, counts: [usize; 3], end: f64, fit: (f64, f64)) {
    let sizes = [0.002, 0.008, 0.020];
    let mut case = BoxCase::new([w, w, h0 + 0.1], 0.01);
    let total: usize = counts.iter().sum();
    let at = coarse_cases::lattice(total, [0.0, 0.0, 0.0], [w, w, h0], 9);
    // Sizes interleaved along the lattice so that each fills the suspension evenly.
    let mut left = counts;
    let mut k = 0;
    for x in at {
        while left[k % 3] == 0 {
            k += 1;
        }
        left[k % 3] -= 1;
        case.beads.push((sizes[k % 3], x));
        k += 1;
    }
    case.end = end;
    case.write = 0.02;
    case.packing = Packing::Explicit;
    let dir = common::scratch(name);
    case.write(&dir);
    common::coarsefoam_ok(&["run"], &dir);
    let phi: f64 = case.beads.iter().map(|b| sphere(b.0)).sum::<f64>() / (w * w * h0);
    record(&format!("{name}.phi"), phi);
    let t = times(end, 0.02);
    let tf: Vec<f64> = t.iter().map(|s| s.parse().expect("time")).collect();
    for d in sizes {
        let z = heights(&dir, &t, &|x| x == d);
        let mean: Vec<f64> = z
            .iter()
            .map(|v| v.iter().sum::<f64>() / v.len() as f64)
            .collect();
        let (x, y): (Vec<f64>, Vec<f64>) = tf
            .iter()
            .zip(&mean)
            .filter(|(t, _)| **t >= fit.0 - 1e-9 && **t <= fit.1 + 1e-9)
            .map(|(a, b)| (*a, *b))
            .unzip();
        let tag = format!("{name}.d{}", (d * 1e3).round());
        record(&format!("{tag}.speed"), -slope(&x, &y));
        record(&format!("{tag}.single"), hindered_speed(d, 0.0));
        record(&format!("{tag}.hindered"), hindered_speed(d, phi));
    }
    let want: f64 = case.beads.iter().map(|b| sphere(b.0)).sum();
    let mut worst: f64 = 0.0;
    for s in &t {
        let f = coarsefoam::foam::read_file(&dir.join(s).join("alpha.water")).expect("alpha");
        let n = case.cells().iter().product();
        let a = coarsefoam::field::read_values::<f64>(&f.body, "internalField", n).expect("values");
        let seen: f64 = a.iter().map(|x| (1.0 - x) * 1e-6).sum();
        worst = worst.max((seen / want - 1.0).abs());
    }
    record(&format!("{name}.volume_error"), worst);
    // alpha.water is written with 12 significant digits: (1 - alpha) V summed over the cells
    // carries that rounding (the smoothing itself keeps the total to 1e-13, unit tests).
    assert!(worst < 1e-9, "solid volume seen vs beads: {worst}");
}

#[test]
fn polydisperse_reduced() {
    polydisperse("poly_reduced", 0.1, 0.2, [200, 30, 6], 0.1, (0.04, 0.1));
}

#[test]
#[ignore = "long: validation/run"]
fn polydisperse_full() {
    polydisperse("poly_full", 0.2, 0.4, [4000, 300, 60], 0.5, (0.1, 0.3));
}
