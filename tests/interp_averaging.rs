//! The MPPIC averaging methods (`basic`, `dual`, `moment`) on a skewed hex mesh: deposits conserve
//! the deposited total, each method reproduces the fields its construction can represent exactly,
//! and `basic`'s Gauss gradient is exact for linear fields on the interior cells of an orthogonal
//! graded mesh. Also: the tets of the interpolation (`TetTris`) are the tracker's, and point
//! interpolation is bit-identical for any thread count.

use coarsefoam::cloud::Rand48;
use coarsefoam::cloud::carrier::interpolation::{TetTris, VolPointInterpolation};
use coarsefoam::cloud::motion::track::{Bary, Tracker};
use coarsefoam::cloud::mppic::averaging::{Average, AveragingKind, AveragingMesh, deposit_all};
use coarsefoam::mesh::addressing::cell_faces;
use coarsefoam::mesh::boxmesh::box_mesh;
use coarsefoam::mesh::tets::{Tet, cell_tets, tet_base_points, tet_volume};
use coarsefoam::mesh::{Geometry, PolyMesh};
use nalgebra::{Matrix3, Vector3};

const KINDS: [AveragingKind; 3] = [
    AveragingKind::Basic,
    AveragingKind::Dual,
    AveragingKind::Moment,
];

/// A graded, sheared box: irregular hexahedra whose faces stay planar (so the tets of a cell fill it
/// exactly and the cell centre is its centroid).
fn skewed_mesh() -> PolyMesh {
    let mut m = box_mesh([4, 3, 3], [1.0, 1.0, 1.0]);
    for p in &mut m.points {
        let (x, y, z) = (p.x, p.y, p.z);
        p.x = 0.5 * x * x + x + 0.3 * y + 0.2 * z;
        p.y = 1.2 * y + 0.25 * z;
        p.z = z * (0.7 + 0.4 * z);
    }
    m
}

fn bary(t: &Tet, y: [f64; 4]) -> Bary {
    Bary {
        coords: y,
        cell: t.cell,
        tet_face: t.face,
        tet_pt: t.tet_pt,
        face: None,
        step_fraction: 0.0,
    }
}

/// A random point of a tet, as barycentric coordinates.
fn random_y(r: &mut Rand48) -> [f64; 4] {
    let mut y = [0.0; 4];
    let mut s = 0.0;
    for v in &mut y {
        // -ln(u) gives a uniform point of the simplex; any interior point would do here.
        *v = -(r.sample01().max(1e-12)).ln();
        s += *v;
    }
    y.map(|v| v / s)
}

struct Setup {
    mesh: PolyMesh,
    geom: Geometry,
    base: Vec<usize>,
    tets: Vec<Tet>,
}

fn setup(mesh: PolyMesh) -> Setup {
    let geom = Geometry::new(&mesh);
    let base = tet_base_points(&mesh, &geom);
    let cf = cell_faces(&mesh);
    let tets = (0..mesh.n_cells())
        .flat_map(|c| cell_tets(&mesh, &cf, c).collect::<Vec<_>>())
        .collect();
    Setup {
        mesh,
        geom,
        base,
        tets,
    }
}

fn pos(s: &Setup, tris: &TetTris, b: &Bary) -> Vector3<f64> {
    let [p0, p1, p2] = tris.tri_of(b);
    s.geom.cell_centres[b.cell] * b.coords[0]
        + s.mesh.points[p0] * b.coords[1]
        + s.mesh.points[p1] * b.coords[2]
        + s.mesh.points[p2] * b.coords[3]
}

fn tet_vol(s: &Setup, tris: &TetTris, t: &Tet) -> f64 {
    let [p0, p1, p2] = tris.tri(t.cell, t.face, t.tet_pt);
    tet_volume(
        &s.geom.cell_centres[t.cell],
        &s.mesh.points[p0],
        &s.mesh.points[p1],
        &s.mesh.points[p2],
    )
}

#[test]
fn tet_triangles_are_the_trackers() {
    let s = setup(skewed_mesh());
    let tracker = Tracker::new(&s.mesh, &s.geom);
    assert_eq!(tracker.base_points(), s.base.as_slice());
    let tris = TetTris::new(&s.mesh, tracker.base_points());
    for t in &s.tets {
        let b = bary(t, [0.1, 0.2, 0.3, 0.4]);
        let [a, p, c, d] = tracker.tet_vertices(&b);
        let [p0, p1, p2] = tris.tri_of(&b);
        assert_eq!(a, s.geom.cell_centres[t.cell]);
        assert_eq!(
            [p, c, d],
            [s.mesh.points[p0], s.mesh.points[p1], s.mesh.points[p2]],
            "{t:?}"
        );
        assert_eq!(tracker.position(&b), pos(&s, &tris, &b));
    }
}

#[test]
fn deposits_conserve_the_total() {
    let s = setup(skewed_mesh());
    let mut r = Rand48::new(7);
    let parcels: Vec<Bary> = (0..2000)
        .map(|_| {
            let t = &s.tets[(r.sample01() * s.tets.len() as f64) as usize % s.tets.len()];
            bary(t, random_y(&mut r))
        })
        .collect();
    let values: Vec<f64> = (0..parcels.len())
        .map(|_| 1e-9 * (0.5 + r.sample01()))
        .collect();
    let uvals: Vec<Vector3<f64>> = values
        .iter()
        .map(|&v| Vector3::new(v, -2.0 * v, 0.5 * v))
        .collect();
    let total: f64 = values.iter().sum();
    for kind in KINDS {
        let am = AveragingMesh::new(kind, &s.mesh, &s.geom, &s.base).expect("averaging mesh");
        let mut a = Average::<f64>::new(&am);
        deposit_all(&am, &parcels, &values, &mut a);
        let mut u = Average::<Vector3<f64>>::new(&am);
        deposit_all(&am, &parcels, &uvals, &mut u);
        let v = &s.geom.cell_volumes;
        let (sum, usum) = match kind {
            AveragingKind::Basic | AveragingKind::Moment => (
                a.cell_values()
                    .iter()
                    .zip(v)
                    .map(|(x, v)| x * v)
                    .sum::<f64>(),
                u.cell_values()
                    .iter()
                    .zip(v)
                    .map(|(x, v)| x * *v)
                    .sum::<Vector3<f64>>(),
            ),
            AveragingKind::Dual => {
                let vd = am.dual_volumes();
                let c: f64 = a.fields()[0].iter().zip(v).map(|(x, v)| x * 0.25 * v).sum();
                let p: f64 = a.fields()[1]
                    .iter()
                    .zip(vd)
                    .map(|(x, v)| x * 0.25 * v)
                    .sum();
                let uc: Vector3<f64> = u.fields()[0]
                    .iter()
                    .zip(v)
                    .map(|(x, v)| x * 0.25 * *v)
                    .sum();
                let up: Vector3<f64> = u.fields()[1]
                    .iter()
                    .zip(vd)
                    .map(|(x, v)| x * 0.25 * *v)
                    .sum();
                (c + p, uc + up)
            }
        };
        let e = (sum - total).abs() / total;
        assert!(
            e < 1e-13,
            "{kind:?}: deposited {total:e}, held {sum:e} (relative {e:e})"
        );
        let ue = (usum - Vector3::new(1.0, -2.0, 0.5) * total).norm() / total;
        assert!(ue < 1e-13, "{kind:?}: vector total off by {ue:e}");
        println!("{kind:?}: total conserved to {e:.1e} (scalar), {ue:.1e} (vector)");
    }
    // The dual volumes are the tets' volumes three times over: the mesh volume, three times.
    let am = AveragingMesh::new(AveragingKind::Dual, &s.mesh, &s.geom, &s.base).expect("dual");
    let vol: f64 = s.geom.cell_volumes.iter().sum();
    let dual: f64 = am.dual_volumes().iter().sum();
    assert!(
        (dual - 3.0 * vol).abs() < 1e-13 * vol,
        "{dual} vs 3 x {vol}"
    );
}

#[test]
fn dual_reproduces_uniform_deposits_and_linear_data() {
    let s = setup(skewed_mesh());
    let am = AveragingMesh::new(AveragingKind::Dual, &s.mesh, &s.geom, &s.base).expect("dual");
    let tris = am.tris();
    // A uniform density 2.5 deposited at every tet's centroid with the tet's share: the lumped
    // cell and point values both equal 2.5 (the centroid rule integrates the linear hat functions
    // exactly), so the average is 2.5 everywhere with zero gradient.
    let mut a = Average::<f64>::new(&am);
    for t in &s.tets {
        a.add(&am, &bary(t, [0.25; 4]), 2.5 * tet_vol(&s, tris, t));
    }
    a.average(&am);
    for f in a.fields() {
        for v in f {
            assert!((v - 2.5).abs() < 1e-13, "{v}");
        }
    }
    let mut r = Rand48::new(11);
    for t in &s.tets {
        let b = bary(t, random_y(&mut r));
        assert!((a.interpolate(&am, &b) - 2.5).abs() < 1e-13);
        assert!(a.interpolate_grad(&am, &b).norm() < 1e-11);
    }
    // Linear data at the cell centres and points: interpolate and gradient are exact in every tet.
    let f = |x: &Vector3<f64>| 0.7 - 1.5 * x.x + 2.0 * x.y + 0.25 * x.z;
    let grad = Vector3::new(-1.5, 2.0, 0.25);
    let mut l = Average::<f64>::new(&am);
    for (c, x) in s.geom.cell_centres.iter().enumerate() {
        l.fields_mut()[0][c] = f(x);
    }
    for (p, x) in s.mesh.points.iter().enumerate() {
        l.fields_mut()[1][p] = f(x);
    }
    let mut u = Average::<Vector3<f64>>::new(&am);
    for (c, x) in s.geom.cell_centres.iter().enumerate() {
        u.fields_mut()[0][c] = Vector3::new(f(x), 2.0 * f(x), x.x);
    }
    for (p, x) in s.mesh.points.iter().enumerate() {
        u.fields_mut()[1][p] = Vector3::new(f(x), 2.0 * f(x), x.x);
    }
    // d u_j / d x_i.
    let ugrad = Matrix3::from_columns(&[grad, 2.0 * grad, Vector3::new(1.0, 0.0, 0.0)]);
    for t in &s.tets {
        let b = bary(t, random_y(&mut r));
        let x = pos(&s, tris, &b);
        assert!((l.interpolate(&am, &b) - f(&x)).abs() < 1e-13);
        assert!((l.interpolate_grad(&am, &b) - grad).norm() < 1e-11, "{t:?}");
        assert!(
            (u.interpolate_grad(&am, &b) - ugrad).norm() < 1e-11,
            "{t:?}"
        );
    }
}

#[test]
fn moment_reproduces_linear_densities() {
    // A density a + b.x deposited with the 4-point rule in every tet (exact for the quadratic
    // moments moment uses): its mean and moments give back the linear density anywhere in the cell
    // and its gradient b.
    let s = setup(skewed_mesh());
    let am = AveragingMesh::new(AveragingKind::Moment, &s.mesh, &s.geom, &s.base).expect("moment");
    let tris = am.tris();
    let (qb, qc) = (0.5854101966249685, 0.1381966011250105);
    let quad = [
        [qc, qb, qc, qc],
        [qc, qc, qb, qc],
        [qc, qc, qc, qb],
        [qb, qc, qc, qc],
    ];
    let bvec = Vector3::new(0.8, -0.3, 1.1);
    let rho = |x: &Vector3<f64>| 3.0 + bvec.dot(x);
    let u0 = Vector3::new(0.2, -1.0, 0.4);
    let mut a = Average::<f64>::new(&am);
    let mut u = Average::<Vector3<f64>>::new(&am);
    for t in &s.tets {
        let v = tet_vol(&s, tris, t);
        for y in quad {
            let b = bary(t, y);
            a.add(&am, &b, rho(&pos(&s, tris, &b)) * v / 4.0);
            u.add(&am, &b, u0 * (v / 4.0));
        }
    }
    a.average(&am);
    u.average(&am);
    let mut r = Rand48::new(5);
    let mut worst = 0.0f64;
    for t in &s.tets {
        let b = bary(t, random_y(&mut r));
        let x = pos(&s, tris, &b);
        let e = (a.interpolate(&am, &b) - rho(&x)).abs() / rho(&x).abs();
        worst = worst.max(e);
        assert!(
            e < 1e-12,
            "{t:?}: {} vs {}",
            a.interpolate(&am, &b),
            rho(&x)
        );
        assert!((a.interpolate_grad(&am, &b) - bvec).norm() < 1e-10, "{t:?}");
        // A uniform vector density: the mean, no moments.
        assert!((u.interpolate(&am, &b) - u0).norm() < 1e-12);
        assert!(u.interpolate_grad(&am, &b).norm() < 1e-10);
    }
    println!("moment: linear density reproduced to {worst:.1e}");
}

#[test]
fn basic_gradient_exact_for_linear_fields_on_interior_cells() {
    // An orthogonal graded box: linear interpolation to face centres and Gauss's sum are exact.
    let nx = [5, 4, 3];
    let mut m = box_mesh(nx, [1.0, 1.0, 1.0]);
    for p in &mut m.points {
        p.x = p.x * p.x * 2.0;
        p.y = 0.5 * p.y + p.y * p.y;
        p.z = 1.5 * p.z.powf(1.5);
    }
    let s = setup(m);
    let am = AveragingMesh::new(AveragingKind::Basic, &s.mesh, &s.geom, &s.base).expect("basic");
    let grad = Vector3::new(0.3, -1.2, 2.0);
    let f = |x: &Vector3<f64>| 1.0 + grad.dot(x);
    let mut a = Average::<f64>::new(&am);
    let mut u = Average::<Vector3<f64>>::new(&am);
    for (c, x) in s.geom.cell_centres.iter().enumerate() {
        a.fields_mut()[0][c] = f(x);
        u.fields_mut()[0][c] = Vector3::new(-f(x), 0.0, 3.0 * f(x));
    }
    a.average(&am);
    u.average(&am);
    let ugrad = Matrix3::from_columns(&[-grad, Vector3::zeros(), 3.0 * grad]);
    let tracker = Tracker::new(&s.mesh, &s.geom);
    let mut interior = 0;
    for k in 1..nx[2] - 1 {
        for j in 1..nx[1] - 1 {
            for i in 1..nx[0] - 1 {
                let c = i + nx[0] * (j + nx[1] * k);
                let b = tracker.centre_state(c);
                let g = a.interpolate_grad(&am, &b);
                assert!((g - grad).norm() < 1e-12, "cell {c}: {g} vs {grad}");
                assert!(
                    (u.interpolate_grad(&am, &b) - ugrad).norm() < 1e-12,
                    "cell {c}"
                );
                assert_eq!(a.interpolate(&am, &b), f(&s.geom.cell_centres[c]));
                interior += 1;
            }
        }
    }
    assert_eq!(interior, 3 * 2);
    // A boundary cell sees the zero-gradient faces: its gradient is not the linear one.
    let b = tracker.centre_state(0);
    assert!((a.interpolate_grad(&am, &b) - grad).norm() > 1e-3);
}

#[test]
fn average_by_divides_by_the_bounded_weight() {
    let s = setup(skewed_mesh());
    for kind in KINDS {
        let am = AveragingMesh::new(kind, &s.mesh, &s.geom, &s.base).expect("mesh");
        let t = s.tets[5];
        let b = bary(&t, [0.4, 0.3, 0.2, 0.1]);
        let mut mass = Average::<f64>::new(&am);
        let mut mom = Average::<Vector3<f64>>::new(&am);
        mass.add(&am, &b, 2.0);
        mom.add(&am, &b, Vector3::new(2.0, 4.0, -6.0));
        mass.average(&am);
        mom.average_by(&am, &mass);
        // Where mass was deposited the mass-weighted velocity is the parcel's; elsewhere 0 / SMALL.
        let v = mom.cell_values()[t.cell];
        assert!(
            (v - Vector3::new(1.0, 2.0, -3.0)).norm() < 1e-12,
            "{kind:?}: {v}"
        );
        let other = (t.cell + 7) % s.mesh.n_cells();
        assert_eq!(mom.cell_values()[other], Vector3::zeros());
    }
}

#[test]
fn point_interpolation_is_thread_count_independent() {
    let mut m = box_mesh([24, 20, 18], [1.0, 2.0, 3.0]);
    for (i, p) in m.points.iter_mut().enumerate() {
        let d = (i as f64 * 0.37).sin() * 1e-3;
        p.x += d;
        p.z -= d;
    }
    let g = Geometry::new(&m);
    let vpi = VolPointInterpolation::new(&m, &g).expect("weights");
    let cells: Vec<Vector3<f64>> = g
        .cell_centres
        .iter()
        .map(|x| Vector3::new(x.y.sin(), x.x * x.z, 1.0))
        .collect();
    let faces: Vec<Vector3<f64>> = (0..m.patches[0].size)
        .map(|k| Vector3::new(k as f64, 0.0, 1.0))
        .collect();
    let run = |n: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .expect("pool");
        let mut out = vec![Vector3::zeros(); m.n_points()];
        pool.install(|| vpi.interpolate(&cells, &[&faces], &mut out))
            .expect("interpolate");
        out
    };
    assert_eq!(run(1), run(3));
}
