//! Timing of the mesh layer on a large structured box (run with `--release`):
//! `cargo bench --bench mesh` builds 100^3 cells (`target/release/deps/mesh-* N [io]` for other sizes), times `Geometry::new` (checking
//! that one thread and all threads give bit-identical results), the tet base points, the locator and
//! 10^6 `find_cell` look-ups of pseudo-random points, and the checkMesh-like report. With a second
//! argument `io`, also writes the mesh (ASCII and binary) under `target/` and times reading it back.

use std::time::Instant;

use coarsefoam::foam::write::{Format, WriteOptions};
use coarsefoam::mesh::boxmesh::box_mesh;
use coarsefoam::mesh::{
    CellLocator, Geometry, check, read_polymesh, tet_base_points, write_polymesh,
};
use nalgebra::Vector3;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100);
    let mut mesh = box_mesh([n, n, n], [1.0, 1.0, 1.0]);
    // Perturb interior points a little so cells are not all identical (faces become warped).
    for (i, p) in mesh.points.iter_mut().enumerate() {
        let h = 0.1 / n as f64;
        let s = ((i as f64) * 0.618).sin() * h;
        if p.x > 0.0 && p.x < 1.0 && p.y > 0.0 && p.y < 1.0 && p.z > 0.0 && p.z < 1.0 {
            p.x += s;
            p.y -= 0.5 * s;
        }
    }
    println!(
        "cells {}, faces {}, points {}, threads {}",
        mesh.n_cells(),
        mesh.n_faces(),
        mesh.n_points(),
        rayon::current_num_threads()
    );
    let t = Instant::now();
    let g = Geometry::new(&mesh);
    println!("Geometry::new: {:.3} s", t.elapsed().as_secs_f64());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let t = Instant::now();
    let g1 = pool.install(|| Geometry::new(&mesh));
    println!(
        "Geometry::new (1 thread): {:.3} s",
        t.elapsed().as_secs_f64()
    );
    let same = g.cell_centres == g1.cell_centres
        && g.cell_volumes == g1.cell_volumes
        && g.face_areas == g1.face_areas
        && g.face_centres == g1.face_centres;
    println!("bit-identical across thread counts: {same}");
    let t = Instant::now();
    let base = tet_base_points(&mesh, &g);
    println!(
        "tet_base_points: {:.3} s ({} non-zero)",
        t.elapsed().as_secs_f64(),
        base.iter().filter(|&&b| b != 0).count()
    );
    let t = Instant::now();
    let loc = CellLocator::new(&mesh, &g);
    println!("CellLocator::new: {:.3} s", t.elapsed().as_secs_f64());
    // A portable linear congruential generator: the same points on every machine.
    let mut state: u64 = 12345;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let pts: Vec<Vector3<f64>> = (0..1_000_000)
        .map(|_| Vector3::new(next(), next(), next()))
        .collect();
    let t = Instant::now();
    let found = pts.iter().filter(|p| loc.find_cell(p).is_some()).count();
    println!(
        "1e6 find_cell: {:.3} s, found {found}",
        t.elapsed().as_secs_f64()
    );
    let t = Instant::now();
    let found_par = {
        use rayon::prelude::*;
        pts.par_iter()
            .filter(|p| loc.find_cell(p).is_some())
            .count()
    };
    println!(
        "1e6 find_cell, rayon over points: {:.3} s, found {found_par}",
        t.elapsed().as_secs_f64()
    );
    let t = Instant::now();
    let r = check(&mesh, &g);
    println!("check: {:.3} s, ok {}", t.elapsed().as_secs_f64(), r.ok());
    if std::env::args().nth(2).as_deref() == Some("io") {
        let base = std::path::PathBuf::from("target/mesh_bench_io");
        for format in [Format::Ascii, Format::Binary] {
            let dir = base.join(format!("{format:?}")).join("constant/polyMesh");
            let opts = WriteOptions {
                format,
                precision: 17,
                compress: false,
            };
            let t = Instant::now();
            if let Err(e) = write_polymesh(&dir, &mesh, &opts) {
                eprintln!("{e}");
                return;
            }
            println!(
                "write_polymesh {format:?}: {:.3} s",
                t.elapsed().as_secs_f64()
            );
            let t = Instant::now();
            match read_polymesh(&dir) {
                Ok(back) => println!(
                    "read_polymesh {format:?}: {:.3} s, equal {}",
                    t.elapsed().as_secs_f64(),
                    back.points == mesh.points
                        && back.faces == mesh.faces
                        && back.owner == mesh.owner
                ),
                Err(e) => eprintln!("{e}"),
            }
        }
        let _ = std::fs::remove_dir_all(&base);
    }
}
