//! Pure particle tracking speed: 10^6 parcels on a 100^3-cell hex mesh of the unit box, each moving
//! 0.3 cell per step in a random direction with specular walls, on 1 and 2 threads. A benchmark, not a
//! test: it prints parcel-steps per second (`cargo bench --bench tracking`) and checks that the
//! results of both thread counts are bit-identical.

use std::time::Instant;

use nalgebra::Vector3;
use rayon::prelude::*;

use coarsefoam::cloud::motion::track::{
    Bary, BoundaryAction, MoveEnd, TrackStats, Tracker, specular,
};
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

/// CPU time of this process so far (s), from `/proc/self/stat` (user + system, 100 ticks/s); the
/// machine is shared, so wall time alone overstates the cost. 0 where unavailable.
fn cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // Fields after the command name (which is in parentheses): utime and stime are the 12th and 13th.
    let rest = s.rsplit_once(')').map_or("", |x| x.1);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0
}

/// How many parcels ahead the loop prefetches (`TRACK_BENCH_PREFETCH`, default 4: stages at 3x, 2x and 1x that; 0 = off).
static PREFETCH: std::sync::OnceLock<usize> = std::sync::OnceLock::new();

fn run(t: &Tracker, parcels: &mut [(Bary, Vector3<f64>)], steps: usize, dt: f64) -> TrackStats {
    let mut total = TrackStats::default();
    let ahead = *PREFETCH.get_or_init(|| {
        std::env::var("TRACK_BENCH_PREFETCH")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(4)
    });
    for _ in 0..steps {
        let st = parcels
            .par_chunks_mut(1024)
            .map(|chunk| {
                let mut st = TrackStats::default();
                for i in 0..chunk.len() {
                    // Fetch a few parcels ahead so that their mesh data's memory loads overlap.
                    if ahead > 0 {
                        for (stage, dist) in [(0u8, 3 * ahead), (1, 2 * ahead), (2, ahead)] {
                            if let Some(q) = chunk.get(i + dist) {
                                t.prefetch(&q.0, stage);
                            }
                        }
                    }
                    let (b, u) = &mut chunk[i];
                    b.step_fraction = 0.0;
                    let end = t.move_by(b, *u * dt, 1.0, 1000, &mut st, |_, h| {
                        *u = specular(*u, h.normal);
                        BoundaryAction::Continue(specular(h.remaining, h.normal))
                    });
                    assert_eq!(end, MoveEnd::Done);
                }
                st
            })
            .reduce(TrackStats::default, |mut a, b| {
                a += b;
                a
            });
        total += st;
    }
    total
}

fn main() {
    // TRACK_BENCH_N overrides the cells per direction (the parcels stay one per cell).
    let n: usize = std::env::var("TRACK_BENCH_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100);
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
    // TRACK_BENCH_STEPS overrides the number of steps.
    let steps: usize = std::env::var("TRACK_BENCH_STEPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20);
    let mut results = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        let mut ps = parcels.clone();
        let t = Instant::now();
        let c0 = cpu_seconds();
        let st = pool.install(|| run(&tracker, &mut ps, steps, dt));
        let s = t.elapsed().as_secs_f64();
        let cpu = cpu_seconds() - c0;
        let ps_steps = (ps.len() * steps) as f64;
        println!(
            "{threads} thread(s): {steps} steps x {} parcels in {s:.2} s: {:.2} M parcel-steps/s, \
             {:.0} ns per parcel-step; CPU {cpu:.2} s = {:.0} ns CPU per parcel-step; \
             {:.2} tet steps per parcel-step, {} recoveries, {} abandoned",
            ps.len(),
            ps_steps / s * 1e-6,
            s / ps_steps * 1e9,
            cpu / ps_steps * 1e9,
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
