//! Speed of the per-step carrier-to-parcel interpolation and the MPPIC averages: volPointInterpolation
//! of a vector field, `cellPoint` at every parcel, and for each averaging method one deposit pass and
//! one interpolate + gradient pass. A benchmark, not a test: it prints figures (`cargo bench --bench
//! interp`). Parcels are sorted by cell, as the cloud keeps them.

use std::time::Instant;

use coarsefoam::cloud::carrier::interpolation::{TetTris, VolPointInterpolation, cell_point};
use coarsefoam::cloud::motion::track::{Bary, Tracker};
use coarsefoam::cloud::mppic::averaging::{Average, AveragingKind, AveragingMesh};
use coarsefoam::mesh::Geometry;
use coarsefoam::mesh::addressing::cell_faces;
use coarsefoam::mesh::boxmesh::box_mesh;
use coarsefoam::mesh::tets::cell_tets;
use nalgebra::Vector3;

fn best_of<F: FnMut() -> f64>(n: usize, mut f: F) -> (f64, f64) {
    let mut best = f64::MAX;
    let mut out = 0.0;
    for _ in 0..n {
        let t = Instant::now();
        out = f();
        best = best.min(t.elapsed().as_secs_f64());
    }
    (best, out)
}

fn main() {
    let n = [40, 40, 40];
    let mut m = box_mesh(n, [1.0, 1.0, 1.0]);
    for p in &mut m.points {
        p.x += 0.1 * p.y * p.z;
    }
    let g = Geometry::new(&m);
    let t0 = Instant::now();
    let tracker = Tracker::new(&m, &g);
    let vpi = VolPointInterpolation::new(&m, &g).expect("weights");
    println!(
        "mesh: {} cells, {} points; tracker + point weights built in {:.3} s",
        m.n_cells(),
        m.n_points(),
        t0.elapsed().as_secs_f64()
    );
    let tris = TetTris::new(&m, tracker.base_points());
    let cf = cell_faces(&m);

    // 16 parcels per cell, in cell order, at fixed barycentric positions of varying tets.
    let mut parcels = Vec::new();
    let mut s: u64 = 0x9E3779B97F4A7C15;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for c in 0..m.n_cells() {
        let tets: Vec<_> = cell_tets(&m, &cf, c).collect();
        for _ in 0..16 {
            let t = tets[(next() * tets.len() as f64) as usize % tets.len()];
            let y = [next() + 0.1, next() + 0.1, next() + 0.1, next() + 0.1];
            let sum: f64 = y.iter().sum();
            parcels.push(Bary {
                coords: y.map(|v| v / sum),
                cell: c,
                tet_face: t.face,
                tet_pt: t.tet_pt,
                face: None,
                step_fraction: 0.0,
            });
        }
    }
    let np = parcels.len() as f64;
    println!("{} parcels", parcels.len());

    let cells: Vec<Vector3<f64>> = g
        .cell_centres
        .iter()
        .map(|x| Vector3::new(x.y.sin(), x.x * x.z, 1.0))
        .collect();
    let wall: Vec<Vector3<f64>> = vec![Vector3::zeros(); m.patches[0].size];
    let mut points = vec![Vector3::zeros(); m.n_points()];
    let (t, _) = best_of(5, || {
        vpi.interpolate(&cells, &[&wall], &mut points)
            .expect("interpolate");
        points[0].x
    });
    println!(
        "volPointInterpolation (vector): {:.2} ms, {:.1} Mpoints/s",
        1e3 * t,
        m.n_points() as f64 / t / 1e6
    );
    let (t, chk) = best_of(5, || {
        parcels
            .iter()
            .map(|b| cell_point(&tris, &cells, &points, b).x)
            .sum()
    });
    println!(
        "cellPoint (vector) at every parcel: {:.2} ms, {:.1} Mparcels/s (checksum {chk:.6e})",
        1e3 * t,
        np / t / 1e6
    );

    for kind in [
        AveragingKind::Basic,
        AveragingKind::Dual,
        AveragingKind::Moment,
    ] {
        let t0 = Instant::now();
        let am = AveragingMesh::new(kind, &m, &g, tracker.base_points()).expect("averaging");
        let build = t0.elapsed().as_secs_f64();
        let mut a = Average::<f64>::new(&am);
        let mut u = Average::<Vector3<f64>>::new(&am);
        let (td, _) = best_of(5, || {
            a.reset();
            u.reset();
            for (i, b) in parcels.iter().enumerate() {
                let v = 1e-9 * (1.0 + (i % 7) as f64);
                a.add(&am, b, v);
                u.add(&am, b, Vector3::new(v, 0.5 * v, -v));
            }
            a.average(&am);
            u.average_by(&am, &a);
            a.cell_values()[0]
        });
        let (ti, chk) = best_of(5, || {
            parcels
                .iter()
                .map(|b| {
                    a.interpolate(&am, b) + a.interpolate_grad(&am, b).x + u.interpolate(&am, b).y
                })
                .sum()
        });
        println!(
            "{kind:?}: built in {:.3} s; deposit scalar + vector and average: {:.2} ms ({:.1} Mparcels/s); \
             interpolate + grad + vector interpolate: {:.2} ms ({:.1} Mparcels/s) (checksum {chk:.6e})",
            build,
            1e3 * td,
            np / td / 1e6,
            1e3 * ti,
            np / ti / 1e6
        );
    }
}
