//! Cost of CoarseMP-PIC's smoothing per time step: theta and the four momentum-source components
//! (UTrans x, y, z and UCoeff) are smoothed every step, so one step costs five smoothings. A
//! benchmark, not a test: it prints figures (`cargo bench --bench smoothing`).
//!
//! Cases: the settling bead's tank (30 x 30 x 50 cells of 10 mm, one 14 mm bead, b = 42 mm); a long
//! pipe-like box (24 x 24 x 400 cells of 10 mm) with the same bead, where the local sub-step pays;
//! 10^4 beads spread through the tank (the whole mesh is live); and a polydisperse mix (2, 8 and
//! 20 mm beads, b = 3 d) in the tank, one pass against one pass per class. Schemes: explicit (local
//! and whole-mesh sub-steps), implicit with the automatic choice's 40 steps, and SediFoam's 6.

use std::time::Instant;

use coarsefoam::coarse::{
    ClassFields, ClassSmoother, DiffusionSmoother, bin_of, class_bandwidth, implicit_steps_for_peak,
};
use coarsefoam::field::FvMesh;
use coarsefoam::mesh::Geometry;
use coarsefoam::mesh::boxmesh::box_mesh;

fn fv(n: [usize; 3]) -> FvMesh {
    let m = box_mesh(
        n,
        [n[0] as f64 * 0.01, n[1] as f64 * 0.01, n[2] as f64 * 0.01],
    );
    let g = Geometry::new(&m);
    FvMesh::new(&m, &g)
}

/// Best wall time (s) of `reps` calls.
fn best_of(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut best = f64::MAX;
    for _ in 0..reps {
        let t = Instant::now();
        f();
        best = best.min(t.elapsed().as_secs_f64());
    }
    best
}

/// Seconds per time step (five smoothings of the field `deposit`) with smoother `s`.
fn per_step(s: &mut DiffusionSmoother, deposit: &[f64], reps: usize) -> f64 {
    let mut phi = deposit.to_vec();
    best_of(reps, || {
        for _ in 0..5 {
            phi.copy_from_slice(deposit);
            s.smooth(&mut phi).expect("smooth");
        }
    })
}

fn row(label: &str, mesh: &FvMesh, deposit: &[f64], b: f64) {
    let reps = 3;
    let steps = implicit_steps_for_peak(coarsefoam::coarse::IMPLICIT_PEAK_TOLERANCE);
    let mut local = DiffusionSmoother::new_explicit(mesh, b).expect("explicit");
    let mut whole = DiffusionSmoother::new_explicit(mesh, b)
        .expect("explicit")
        .whole_mesh_only();
    let mut imp = DiffusionSmoother::new(mesh, b, steps).expect("implicit");
    let mut six = DiffusionSmoother::new(mesh, b, 6).expect("implicit");
    println!(
        "{label:<28} {:>8} cells  explicit local {:>8.4}  whole-mesh {:>8.4}  implicit-{steps} {:>8.4}  implicit-6 {:>8.4}  s/step  ({})",
        mesh.n_cells,
        per_step(&mut local, deposit, reps),
        per_step(&mut whole, deposit, reps),
        per_step(&mut imp, deposit, reps),
        per_step(&mut six, deposit, reps),
        local.describe(),
    );
}

/// A deterministic stream in [0, 1).
fn stream(mut s: u64) -> impl FnMut() -> f64 {
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn main() {
    let bead = std::f64::consts::PI / 6.0 * 0.014f64.powi(3);
    let b = 0.042;

    let tank = fv([30, 30, 50]);
    let mut one = vec![0.0; tank.n_cells];
    let at = 15 + 30 * (15 + 30 * 40);
    one[at] = bead / tank.v[at];
    row("settling bead (tank)", &tank, &one, b);

    let pipe = fv([24, 24, 400]);
    let mut one_pipe = vec![0.0; pipe.n_cells];
    let at = 12 + 24 * (12 + 24 * 200);
    one_pipe[at] = bead / pipe.v[at];
    row("one bead, long box", &pipe, &one_pipe, b);

    let mut many = vec![0.0; tank.n_cells];
    let mut r = stream(0x9E37_79B9_7F4A_7C15);
    for _ in 0..10_000 {
        let c = (r() * tank.n_cells as f64) as usize % tank.n_cells;
        many[c] += bead / tank.v[c];
    }
    row("10^4 beads (tank)", &tank, &many, b);

    let mut classes = ClassFields::new(tank.n_cells, 1);
    let mut smoother = ClassSmoother::new(&tank);
    let mut r = stream(0x2545_F491_4F6C_DD1D);
    for d in [0.002, 0.008, 0.020] {
        let bin = bin_of(3.0 * d);
        let i = classes.index(bin, class_bandwidth(bin));
        let dep = classes.field_mut(i, 0);
        for _ in 0..3000 {
            let c = (r() * tank.n_cells as f64) as usize % tank.n_cells;
            dep[c] += std::f64::consts::PI / 6.0 * d * d * d / tank.v[c];
        }
    }
    let mut out = vec![0.0; tank.n_cells];
    let onepass = best_of(3, || {
        for _ in 0..5 {
            smoother.smooth_into(&classes, 0, &mut out);
        }
    });
    let each = best_of(3, || {
        for _ in 0..5 {
            smoother.smooth_each_into(&classes, 0, &mut out);
        }
    });
    println!(
        "{:<28} {:>8} cells  one pass {onepass:>8.4}  one pass per class {each:>8.4}  s/step  ({} sub-steps, classes b = {:?} m)",
        "2/8/20 mm mix (tank)",
        tank.n_cells,
        smoother.substeps(&classes),
        (0..classes.len())
            .map(|i| (classes.bandwidth(i) * 1e4).round() / 1e4)
            .collect::<Vec<_>>()
    );
}
