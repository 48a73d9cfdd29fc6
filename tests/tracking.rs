//! Particle tracking (`coarsefoam::cloud::motion::track`) on three kinds of mesh of the unit box: a uniform hex
//! mesh, a graded and skewed blockMesh mesh and its polyhedral dual (`polyDualMesh`). Every mesh keeps
//! the box's six walls planar, so a specular trajectory is known in closed form (the straight line
//! folded into the box) and the tracked positions are checked against it.
//!
//! The robustness run (issue 3) is `bounce_*_full` (10^5 parcels x 10^3 steps, `--ignored`); the default
//! suite runs the same checks at 10^4 x 200.

mod common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use nalgebra::Vector3;
use rayon::prelude::*;

use coarsefoam::cloud::motion::track::{
    Bary, BoundaryAction, MoveEnd, TrackStats, Tracker, specular,
};
use coarsefoam::mesh::boxmesh::box_mesh;
use coarsefoam::mesh::{Geometry, PolyMesh, read_polymesh};

/// xorshift64* with a fixed seed: reproducible draws without a new crate.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    fn in_range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
    fn vec(&mut self, a: f64, b: f64) -> Vector3<f64> {
        Vector3::new(
            self.in_range(a, b),
            self.in_range(a, b),
            self.in_range(a, b),
        )
    }
}

/// The straight path `x` folded into the unit box by specular walls.
fn fold(x: Vector3<f64>) -> Vector3<f64> {
    x.map(|v| {
        let y = v.rem_euclid(2.0);
        if y > 1.0 { 2.0 - y } else { y }
    })
}

/// A perturbation in [-0.12, 0.12] for block vertex (i, j, k), component d (a fixed hash).
fn pert(i: usize, j: usize, k: usize, d: usize) -> f64 {
    let h = ((12.9898 * i as f64 + 78.233 * j as f64 + 37.719 * k as f64 + 11.13 * d as f64).sin())
        * 43758.5453;
    0.24 * (h - h.floor()) - 0.12
}

const CONTROL_DICT: &str =
    "FoamFile { version 2.0; format ascii; class dictionary; object controlDict; }
application blockMesh; startFrom startTime; startTime 0; stopAt endTime; endTime 1; deltaT 1;
writeControl timeStep; writeInterval 1; writePrecision 17;
";
const FV_SCHEMES: &str =
    "FoamFile { version 2.0; format ascii; class dictionary; object fvSchemes; }
ddtSchemes { default Euler; } gradSchemes { default Gauss linear; } divSchemes { default none; }
laplacianSchemes { default Gauss linear corrected; } interpolationSchemes { default linear; }
snGradSchemes { default corrected; }
";
const FV_SOLUTION: &str =
    "FoamFile { version 2.0; format ascii; class dictionary; object fvSolution; }\n";

/// A 2x2x2-block blockMesh case of the unit box: the 19 block vertices off the box's corners are moved
/// (within their wall planes for those on the walls), so cells are skewed and non-orthogonal while the
/// walls stay planar; every block has its own simpleGrading. Runs blockMesh (and `extra`, e.g.
/// polyDualMesh) in `dir` and returns the mesh directory.
fn skewed_case(name: &str, extra: Option<&str>) -> PathBuf {
    let dir = common::scratch(name);
    let sys = dir.join("system");
    std::fs::create_dir_all(&sys).unwrap();
    std::fs::write(sys.join("controlDict"), CONTROL_DICT).unwrap();
    std::fs::write(sys.join("fvSchemes"), FV_SCHEMES).unwrap();
    std::fs::write(sys.join("fvSolution"), FV_SOLUTION).unwrap();
    let mut s = String::from(
        "FoamFile { version 2.0; format ascii; class dictionary; object blockMeshDict; }\n\
         convertToMeters 1;\nvertices (\n",
    );
    for k in 0..3 {
        for j in 0..3 {
            for i in 0..3 {
                let idx = [i, j, k];
                let p: Vec<String> = (0..3)
                    .map(|d| match idx[d] {
                        0 => "0".to_string(),
                        2 => "1".to_string(),
                        _ => format!("{:.17}", 0.5 + pert(i, j, k, d)),
                    })
                    .collect();
                s += &format!("({} {} {})\n", p[0], p[1], p[2]);
            }
        }
    }
    s += ");\nblocks (\n";
    let vid = |i: usize, j: usize, k: usize| i + 3 * j + 9 * k;
    let (nx, ny, nz) = ([5, 6], [4, 6], [6, 5]);
    let (gx, gy, gz) = ([2.0, 0.5], [0.4, 1.5], [3.0, 1.0]);
    for k in 0..2 {
        for j in 0..2 {
            for i in 0..2 {
                s += &format!(
                    "hex ({} {} {} {} {} {} {} {}) ({} {} {}) simpleGrading ({} {} {})\n",
                    vid(i, j, k),
                    vid(i + 1, j, k),
                    vid(i + 1, j + 1, k),
                    vid(i, j + 1, k),
                    vid(i, j, k + 1),
                    vid(i + 1, j, k + 1),
                    vid(i + 1, j + 1, k + 1),
                    vid(i, j + 1, k + 1),
                    nx[i],
                    ny[j],
                    nz[k],
                    gx[i],
                    gy[j],
                    gz[k]
                );
            }
        }
    }
    s += ");\nedges ();\nboundary ();\ndefaultPatch { name walls; type wall; }\n";
    std::fs::write(sys.join("blockMeshDict"), s).unwrap();
    common::foam_run_ok(&dir, "blockMesh");
    if let Some(cmd) = extra {
        common::foam_run_ok(&dir, cmd);
    }
    dir.join("constant/polyMesh")
}

fn read(dir: &Path) -> PolyMesh {
    read_polymesh(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
}

fn uniform_mesh() -> &'static PolyMesh {
    static M: OnceLock<PolyMesh> = OnceLock::new();
    M.get_or_init(|| box_mesh([16, 16, 16], [1.0, 1.0, 1.0]))
}

// The OpenFOAM meshes are made once per test binary (tests run in parallel and share them).
fn skewed_mesh() -> &'static PolyMesh {
    static M: OnceLock<PolyMesh> = OnceLock::new();
    M.get_or_init(|| read(&skewed_case("track_skewed", None)))
}

fn dual_mesh() -> &'static PolyMesh {
    static M: OnceLock<PolyMesh> = OnceLock::new();
    M.get_or_init(|| {
        let m = read(&skewed_case(
            "track_dual",
            Some("polyDualMesh 60 -overwrite"),
        ));
        // The dual must really be polyhedral: some faces with more than four points.
        let big = m.faces.iter().filter(|f| f.len() > 4).count();
        assert!(
            big > 100,
            "polyDualMesh gave only {big} faces of > 4 points"
        );
        m
    })
}

/// Checks that `b` is a well-formed state whose position is in its cell by the locator's independent
/// inside test; returns a description of the first problem.
fn check_state(t: &Tracker, b: &Bary) -> Result<Vector3<f64>, String> {
    if b.coords.iter().any(|&y| y < -1e-12) {
        return Err(format!("negative coordinates {:?}", b.coords));
    }
    let s: f64 = b.coords.iter().sum();
    if (s - 1.0).abs() > 1e-10 {
        return Err(format!("coordinates sum to {s}"));
    }
    if !t.cell_faces().get(b.cell).contains(&b.tet_face) {
        return Err(format!(
            "tet face {} not a face of cell {}",
            b.tet_face, b.cell
        ));
    }
    let n = t.mesh().faces.get(b.tet_face).len();
    if b.tet_pt < 1 || b.tet_pt > n - 2 {
        return Err(format!("tet point {} of a {n}-point face", b.tet_pt));
    }
    let p = t.position(b);
    if !t.locator().point_in_cell(&p, b.cell) {
        return Err(format!("position {p:?} not in cell {}", b.cell));
    }
    if p.iter().any(|&x| !(-1e-12..=1.0 + 1e-12).contains(&x)) {
        return Err(format!("position {p:?} outside the box"));
    }
    Ok(p)
}

/// Moves `b` by `d` with specular unit-box walls, reflecting `u` on every hit.
fn move_specular(
    t: &Tracker,
    b: &mut Bary,
    u: &mut Vector3<f64>,
    d: Vector3<f64>,
    st: &mut TrackStats,
) -> MoveEnd {
    t.move_by(b, d, 1.0, 100_000, st, |_, h| {
        *u = specular(*u, h.normal);
        BoundaryAction::Continue(specular(h.remaining, h.normal))
    })
}

/// A test parcel: state, velocity (m/s), start point (m) and initial velocity (m/s).
type Parcel = (Bary, Vector3<f64>, Vector3<f64>, Vector3<f64>);

#[derive(Default, Clone, Copy)]
struct Tally {
    bad: u64,
    stats: TrackStats,
}

fn add(a: Tally, b: Tally) -> Tally {
    Tally {
        bad: a.bad + b.bad,
        stats: {
            let mut s = a.stats;
            s += b.stats;
            s
        },
    }
}

/// `n` parcels with random velocities (|U_i| <= 1 m/s) bounce specularly (e = 1) for `steps` steps of
/// `dt` in the closed unit box meshed by `mesh`. After every step every parcel is checked by
/// [`check_state`]; at the end its position is compared with the folded straight line, and the sum of
/// |U|^2 with its initial value.
fn bounce(label: &str, mesh: &PolyMesh, n: usize, steps: usize, dt: f64) {
    let t0 = std::time::Instant::now();
    let g = Geometry::new(mesh);
    let t = Tracker::new(mesh, &g);
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut parcels: Vec<Parcel> = (0..n)
        .map(|_| {
            let x0 = rng.vec(0.001, 0.999);
            let u = rng.vec(-1.0, 1.0);
            let b = t.locate(x0, None).expect("start point in the mesh");
            (b, u, x0, u)
        })
        .collect();
    let e0: f64 = parcels.iter().map(|p| p.1.norm_squared()).sum();
    let mut total = Tally::default();
    let mut first_err: Option<String> = None;
    for step in 0..steps {
        let tally = parcels
            .par_iter_mut()
            .with_min_len(256)
            .map(|(b, u, _, _)| {
                let mut st = TrackStats::default();
                b.step_fraction = 0.0;
                let end = move_specular(&t, b, u, *u * dt, &mut st);
                let ok = end == MoveEnd::Done
                    && (b.step_fraction - 1.0).abs() < 1e-12
                    && check_state(&t, b).is_ok();
                Tally {
                    bad: u64::from(!ok),
                    stats: st,
                }
            })
            .reduce(Tally::default, add);
        if tally.bad > 0 && first_err.is_none() {
            let (b, _, _, _) = parcels
                .iter()
                .find(|p| {
                    check_state(&t, &p.0).is_err() || (p.0.step_fraction - 1.0).abs() >= 1e-12
                })
                .copied()
                .unwrap_or(parcels[0]);
            first_err = Some(format!(
                "step {step}: {} bad parcels, e.g. {b:?}: {:?}",
                tally.bad,
                check_state(&t, &b).err()
            ));
        }
        total = add(total, tally);
    }
    let time = steps as f64 * dt;
    let mut max_err = 0.0_f64;
    for (b, _, x0, u0) in &parcels {
        max_err = max_err.max((t.position(b) - fold(x0 + u0 * time)).norm());
    }
    let e1: f64 = parcels.iter().map(|p| p.1.norm_squared()).sum();
    let de = ((e1 - e0) / e0).abs();
    let max_de = parcels
        .iter()
        .map(|p| ((p.1.norm_squared() - p.3.norm_squared()) / p.3.norm_squared()).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "{label}: {} cells, {n} parcels x {steps} steps in {:.1} s: {} bad states, {} tet steps, \
         {} recoveries, {} abandoned; max |x - folded line| = {max_err:.3e} m; \
         sum |U|^2 relative change {de:.3e}, worst parcel {max_de:.3e}",
        mesh.n_cells(),
        t0.elapsed().as_secs_f64(),
        total.bad,
        total.stats.tri_steps,
        total.stats.recoveries,
        total.stats.abandoned,
    );
    assert_eq!(total.bad, 0, "{}", first_err.unwrap_or_default());
    assert_eq!(total.stats.abandoned, 0);
    assert!(
        max_err < 1e-9,
        "{label}: tracked position off the folded line by {max_err}"
    );
    assert!(
        de < 1e-12 && max_de < 1e-12,
        "{label}: energy changed by {de} ({max_de})"
    );
}

// dt = 0.005 s with |U_i| <= 1: about 0.3 cell of the uniform mesh per step, ~10 box lengths in
// 10^3 steps (hundreds of wall hits per parcel, with corners and edges).

#[test]
fn bounce_uniform_hex() {
    bounce("uniform hex", uniform_mesh(), 10_000, 200, 0.02);
}

#[test]
fn bounce_skewed_graded() {
    bounce("skewed graded", skewed_mesh(), 10_000, 200, 0.02);
}

#[test]
fn bounce_polyhedral_dual() {
    bounce("polyhedral dual", dual_mesh(), 10_000, 200, 0.02);
}

#[test]
#[ignore = "10^5 x 10^3 (issue 3's figure); run with --ignored"]
fn bounce_uniform_hex_full() {
    bounce("uniform hex", uniform_mesh(), 100_000, 1000, 0.005);
}

#[test]
#[ignore = "10^5 x 10^3 (issue 3's figure); run with --ignored"]
fn bounce_skewed_graded_full() {
    bounce("skewed graded", skewed_mesh(), 100_000, 1000, 0.005);
}

#[test]
#[ignore = "10^5 x 10^3 (issue 3's figure); run with --ignored"]
fn bounce_polyhedral_dual_full() {
    bounce("polyhedral dual", dual_mesh(), 100_000, 1000, 0.005);
}

/// Straight tracks between random interior points: locate reproduces the start, the track ends at
/// `x0 + s` (1e-12), never on a face, in a cell that holds the end point.
fn straight_lines(label: &str, mesh: &PolyMesh) {
    let g = Geometry::new(mesh);
    let t = Tracker::new(mesh, &g);
    let mut rng = Rng(42);
    let mut worst = (0.0_f64, 0.0_f64);
    let mut st = TrackStats::default();
    for _ in 0..2000 {
        let x0 = rng.vec(0.0, 1.0);
        let x1 = rng.vec(0.0, 1.0);
        let mut b = t.locate(x0, None).expect("in the mesh");
        worst.0 = worst.0.max((t.position(&b) - x0).norm());
        let r = t.track(&mut b, x1 - x0, 1.0, &mut st);
        assert_eq!(
            r, 0.0,
            "{label}: track {x0:?} -> {x1:?} stopped at {:?}",
            b.face
        );
        assert_eq!(b.face, None);
        let p = check_state(&t, &b).unwrap_or_else(|e| panic!("{label}: {e}"));
        worst.1 = worst.1.max((p - x1).norm());
        assert!((b.step_fraction - 1.0).abs() < 1e-14);
        // Also from a far hint: the cell a long track from the hint's centre reaches.
        let hint = (rng.next_u64() % mesh.n_cells() as u64) as usize;
        let b2 = t.locate(x1, Some(hint)).expect("in the mesh");
        worst.0 = worst.0.max((t.position(&b2) - x1).norm());
        check_state(&t, &b2).unwrap_or_else(|e| panic!("{label}: {e}"));
    }
    eprintln!(
        "{label}: locate error {:.3e} m, track end error {:.3e} m, {} recoveries",
        worst.0, worst.1, st.recoveries
    );
    assert!(worst.0 < 1e-12 && worst.1 < 1e-12, "{label}: {worst:?}");
    assert_eq!(st.abandoned, 0);
    // Outside points are refused, with or without a hint.
    for p in [Vector3::new(1.01, 0.5, 0.5), Vector3::new(0.5, -1e-6, 0.5)] {
        assert!(t.locate(p, None).is_none());
        assert!(t.locate(p, Some(0)).is_none());
    }
}

#[test]
fn straight_lines_uniform_hex() {
    straight_lines("uniform hex", uniform_mesh());
}

#[test]
fn straight_lines_skewed_graded() {
    straight_lines("skewed graded", skewed_mesh());
}

#[test]
fn straight_lines_polyhedral_dual() {
    straight_lines("polyhedral dual", dual_mesh());
}

/// The centroid of face `fi`'s first fan triangle from its tet base point: a point on the face as
/// the tracking sees it (on a warped face the polygon itself is not flat).
fn face_tri_point(t: &Tracker, mesh: &PolyMesh, fi: usize) -> Vector3<f64> {
    let f = mesh.faces.get(fi);
    let n = f.len();
    let b = t.base_points()[fi];
    let p = |k: usize| mesh.points[f[(b + k) % n]];
    (p(0) + p(1) + p(2)) / 3.0
}

/// Starts on mesh points (corners of cells, several on the walls), on edge midpoints and on points of
/// face triangles (internal and boundary faces), and tracks in the 26 lattice directions plus random
/// ones with specular walls; the end must be the folded line, every state valid.
fn degenerate_starts(label: &str, mesh: &PolyMesh) {
    let g = Geometry::new(mesh);
    let t = Tracker::new(mesh, &g);
    let mut rng = Rng(7);
    let mut starts: Vec<Vector3<f64>> = Vec::new();
    let np = mesh.n_points();
    for _ in 0..60 {
        starts.push(mesh.points[(rng.next_u64() % np as u64) as usize]);
    }
    // The box corners and wall points are in the list above often enough on a coarse mesh; add them.
    starts.push(Vector3::new(0.0, 0.0, 0.0));
    starts.push(Vector3::new(1.0, 1.0, 1.0));
    for _ in 0..60 {
        let fi = (rng.next_u64() % mesh.n_faces() as u64) as usize;
        let f = mesh.faces.get(fi);
        let i = (rng.next_u64() % f.len() as u64) as usize;
        let (a, b) = (mesh.points[f[i]], mesh.points[f[(i + 1) % f.len()]]);
        starts.push(0.5 * (a + b));
        starts.push(face_tri_point(&t, mesh, fi));
    }
    let mut dirs: Vec<Vector3<f64>> = Vec::new();
    for i in -1..=1 {
        for j in -1..=1 {
            for k in -1..=1 {
                if (i, j, k) != (0, 0, 0) {
                    dirs.push(Vector3::new(i as f64, j as f64, k as f64) * 0.37);
                }
            }
        }
    }
    for _ in 0..10 {
        dirs.push(rng.vec(-1.0, 1.0));
    }
    let mut st = TrackStats::default();
    let mut worst = 0.0_f64;
    for x0 in &starts {
        let Some(b0) = t.locate(*x0, None) else {
            panic!("{label}: start {x0:?} not located");
        };
        let p0 = check_state(&t, &b0).unwrap_or_else(|e| panic!("{label}: start {x0:?}: {e}"));
        worst = worst.max((p0 - x0).norm());
        for d in &dirs {
            let mut b = b0;
            let mut u = *d;
            let end = move_specular(&t, &mut b, &mut u, *d, &mut st);
            assert_eq!(end, MoveEnd::Done, "{label}: from {x0:?} along {d:?}");
            let p = check_state(&t, &b)
                .unwrap_or_else(|e| panic!("{label}: from {x0:?} along {d:?}: {e}"));
            let e = (p - fold(x0 + d)).norm();
            worst = worst.max(e);
        }
    }
    eprintln!(
        "{label}: {} starts x {} directions: worst end error {worst:.3e} m, {} recoveries",
        starts.len(),
        dirs.len(),
        st.recoveries
    );
    // Tracks that slide along a wall cross its fan triangles at grazing incidence; the dual mesh's wall
    // faces have sliver triangles (near-collinear points along feature edges) whose normals carry
    // ~1e-12 of round-off, which the specular reflection passes on (v1912 does the same).
    assert!(worst < 1e-10, "{label}: {worst}");
    assert_eq!(st.abandoned, 0);
}

#[test]
fn degenerate_starts_uniform_hex() {
    degenerate_starts("uniform hex", uniform_mesh());
}

#[test]
fn degenerate_starts_skewed_graded() {
    degenerate_starts("skewed graded", skewed_mesh());
}

#[test]
fn degenerate_starts_polyhedral_dual() {
    degenerate_starts("polyhedral dual", dual_mesh());
}
