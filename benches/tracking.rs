//! Pure particle tracking speed: 10^6 parcels on a 100^3-cell hex mesh of the unit box, each moving
//! 0.3 cell per step in a random direction with specular walls, on 1 and 2 threads. A benchmark, not a
//! test: it prints parcel-steps per second (`cargo bench --bench tracking`) and checks that the
//! results of both thread counts are bit-identical.

use std::time::Instant;

use nalgebra::Vector3;
use rayon::prelude::*;

use coarsefoam::cloud::track::{Bary, BoundaryAction, MoveEnd, TrackStats, Tracker, specular};
use coarsefoam::mesh::Geometry;
use coarsefoam::mesh::boxmesh::box_mesh;

struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

fn run(t: &Tracker, parcels: &mut [(Bary, Vector3<f64>)], steps: usize, dt: f64) -> TrackStats {
    let mut total = TrackStats::default();
    for _ in 0..steps {
        let st = parcels
            .par_iter_mut()
            .with_min_len(1024)
            .map(|(b, u)| {
                let mut st = TrackStats::default();
                b.step_fraction = 0.0;
                let end = t.move_by(b, *u * dt, 1.0, 1000, &mut st, |_, h| {
                    *u = specular(*u, h.normal);
                    BoundaryAction::Continue(specular(h.remaining, h.normal))
                });
                assert_eq!(end, MoveEnd::Done);
                st
            })
            .reduce(TrackStats::default, |a, b| TrackStats {
                tri_steps: a.tri_steps + b.tri_steps,
                recoveries: a.recoveries + b.recoveries,
                abandoned: a.abandoned + b.abandoned,
            });
        total.tri_steps += st.tri_steps;
        total.recoveries += st.recoveries;
        total.abandoned += st.abandoned;
    }
    total
}

fn main() {
    let n = 100;
    let t0 = Instant::now();
    let mesh = box_mesh([n, n, n], [1.0, 1.0, 1.0]);
    let geom = Geometry::new(&mesh);
    let tracker = Tracker::new(&mesh, &geom);
    let h = 1.0 / n as f64;
    // One parcel per cell at a random point of the cell, so the parcels are in cell order (as the
    // cloud keeps them); random directions, 0.3 cell per step.
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let dt = 1.0;
    let mut parcels: Vec<(Bary, Vector3<f64>)> = Vec::with_capacity(n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let c = i + n * (j + n * k);
                let p = Vector3::new(
                    (i as f64 + rng.uniform()) * h,
                    (j as f64 + rng.uniform()) * h,
                    (k as f64 + rng.uniform()) * h,
                );
                let b = tracker.locate(p, Some(c)).expect("in the mesh");
                let mut u = Vector3::new(
                    rng.uniform() - 0.5,
                    rng.uniform() - 0.5,
                    rng.uniform() - 0.5,
                );
                while u.norm() < 1e-3 {
                    u = Vector3::new(rng.uniform() - 0.5, 0.3, rng.uniform() - 0.5);
                }
                u *= 0.3 * h / u.norm();
                parcels.push((b, u));
            }
        }
    }
    println!(
        "setup (mesh, geometry, tracker, locate 10^6 parcels): {:.2} s",
        t0.elapsed().as_secs_f64()
    );
    let steps = 20;
    let mut results = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        let mut ps = parcels.clone();
        let t = Instant::now();
        let st = pool.install(|| run(&tracker, &mut ps, steps, dt));
        let s = t.elapsed().as_secs_f64();
        let ps_steps = (ps.len() * steps) as f64;
        println!(
            "{threads} thread(s): {steps} steps x {} parcels in {s:.2} s: {:.2} M parcel-steps/s, \
             {:.0} ns per parcel-step, {:.2} tet steps per parcel-step, {} recoveries, {} abandoned",
            ps.len(),
            ps_steps / s * 1e-6,
            s / ps_steps * 1e9,
            st.tri_steps as f64 / ps_steps,
            st.recoveries,
            st.abandoned
        );
        results.push(ps);
    }
    let same = results[0]
        .iter()
        .zip(&results[1])
        .all(|(a, b)| a.0 == b.0 && a.1 == b.1);
    println!("1 and 2 threads bit-identical: {same}");
    assert!(same, "results differ between thread counts");
}
