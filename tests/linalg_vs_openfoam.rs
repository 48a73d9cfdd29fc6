//! The linear solvers against Debian's OpenFOAM v1912 on the same matrices: laplacianFoam (symmetric)
//! and scalarTransportFoam with upwind convection (asymmetric), one Euler step on blockMesh boxes.
//! The test assembles the matrix itself from our mesh reader and geometry (orthogonal meshes, so the
//! `corrected` laplacian has no correction), solves it with the solver fvSolution names, and compares
//! the initial residual, iteration count, final residual and the written T with OpenFOAM's.
//!
//! Run: `cargo test --test linalg_vs_openfoam` (needs Debian's openfoam; fails if it is missing).

// Face loops index several per-face arrays, as OpenFOAM writes them.
#![allow(clippy::needless_range_loop)]

mod common;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use coarsefoam::case::solution::FvSolution;
use coarsefoam::foam::{self, Item};
use coarsefoam::linalg::{
    Interface, LduAddressing, LduMatrix, SolverKind, face_area_pair_weights, solve,
};
use coarsefoam::mesh::geometry::Geometry;
use coarsefoam::mesh::io::read_polymesh;
use coarsefoam::mesh::polymesh::PolyMesh;

const HEADER: &str = "FoamFile { version 2.0; format ascii; class dictionary; object x; }\n";

/// A box mesh: `cells` per direction, `grading`, `lz` thick; patches left/right (x), walls (y, and z
/// unless `two_d`), frontAndBack (z, empty) when `two_d`.
struct BoxSpec {
    cells: [usize; 3],
    grading: [f64; 3],
    size: [f64; 3],
    two_d: bool,
    /// left/right are a cyclic pair instead of two patches.
    cyclic_x: bool,
}

fn block_mesh_dict(b: &BoxSpec) -> String {
    let [x, y, z] = b.size;
    let zfaces = "(0 3 2 1) (4 5 6 7)";
    let (walls, fb) = if b.two_d {
        (
            "(0 1 5 4) (3 7 6 2)".to_string(),
            format!("frontAndBack {{ type empty; faces ({zfaces}); }}"),
        )
    } else {
        (format!("(0 1 5 4) (3 7 6 2) {zfaces}"), String::new())
    };
    format!(
        "{HEADER}convertToMeters 1;\nvertices ((0 0 0) ({x} 0 0) ({x} {y} 0) (0 {y} 0) (0 0 {z}) ({x} 0 {z}) \
         ({x} {y} {z}) (0 {y} {z}));\nblocks (hex (0 1 2 3 4 5 6 7) ({} {} {}) simpleGrading ({} {} {}));\n\
         boundary ( left {{ {lt} faces ((0 4 7 3)); }} right {{ {rt} faces ((1 2 6 5)); }}\n\
         walls {{ type wall; faces ({walls}); }} {fb} );\n",
        b.cells[0],
        b.cells[1],
        b.cells[2],
        b.grading[0],
        b.grading[1],
        b.grading[2],
        lt = if b.cyclic_x {
            "type cyclic; neighbourPatch right;"
        } else {
            "type patch;"
        },
        rt = if b.cyclic_x {
            "type cyclic; neighbourPatch left;"
        } else {
            "type patch;"
        },
    )
}

/// The boundary condition of T on one patch.
#[derive(Clone, Copy)]
enum Bc {
    Fixed(f64),
    ZeroGradient,
    Empty,
    /// A cyclic patch coupled to the named patch (face i to face i).
    Cyclic(&'static str),
}

/// What the case solves.
#[derive(Clone, Copy)]
struct Physics {
    dt: f64,
    diffusivity: f64,
    /// Uniform velocity for scalarTransportFoam (None: laplacianFoam).
    u: Option<[f64; 3]>,
    bcs: [(&'static str, Bc); 4],
}

fn initial_t(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 0.3 + 0.2 * (0.37 * i as f64).sin())
        .collect()
}

fn write(path: &Path, text: &str) {
    std::fs::create_dir_all(path.parent().expect("parent")).expect("mkdir");
    std::fs::write(path, text).expect("write");
}

/// A meshed case directory (blockMesh run once); returns it with our mesh and geometry.
fn mesh_case(name: &str, b: &BoxSpec) -> (PathBuf, PolyMesh, Geometry) {
    let dir = common::scratch(name);
    write(&dir.join("system/blockMeshDict"), &block_mesh_dict(b));
    write(
        &dir.join("system/controlDict"),
        &format!(
            "{HEADER}application blockMesh; startTime 0; endTime 1; deltaT 1; writeInterval 1;\n"
        ),
    );
    common::foam_run_ok(&dir, "blockMesh");
    let mesh =
        read_polymesh(&dir.join("constant/polyMesh")).expect("our reader reads blockMesh's mesh");
    let geom = Geometry::new(&mesh);
    (dir, mesh, geom)
}

/// Writes the case files of one run into `dir` (a copy of the meshed case).
fn write_case(dir: &Path, mesh: &PolyMesh, ph: &Physics, solver_entry: &str) {
    let app = if ph.u.is_some() {
        "scalarTransportFoam"
    } else {
        "laplacianFoam"
    };
    write(
        &dir.join("system/controlDict"),
        &format!(
            "{HEADER}application {app}; startFrom startTime; startTime 0; stopAt endTime; endTime {dt}; \
             deltaT {dt}; writeControl timeStep; writeInterval 1; writeFormat ascii; writePrecision 17; \
             timeFormat general; timePrecision 6;\n",
            dt = ph.dt
        ),
    );
    write(
        &dir.join("system/fvSchemes"),
        &format!(
            "{HEADER}ddtSchemes {{ default Euler; }} gradSchemes {{ default Gauss linear; }}\n\
             divSchemes {{ default none; div(phi,T) Gauss upwind; }}\n\
             laplacianSchemes {{ default Gauss linear corrected; }}\n\
             interpolationSchemes {{ default linear; }} snGradSchemes {{ default corrected; }}\n"
        ),
    );
    write(
        &dir.join("system/fvSolution"),
        &format!(
            "{HEADER}solvers {{ T {{ {solver_entry} }} }}\nSIMPLE {{ nNonOrthogonalCorrectors 0; }}\n"
        ),
    );
    write(
        &dir.join("constant/transportProperties"),
        &format!("{HEADER}DT DT [0 2 -1 0 0 0 0] {};\n", ph.diffusivity),
    );
    let t0 = initial_t(mesh.n_cells());
    let mut t = format!(
        "{HEADER}dimensions [0 0 0 1 0 0 0];\ninternalField nonuniform List<scalar> {}\n(\n",
        t0.len()
    );
    for v in &t0 {
        let _ = writeln!(t, "{v:.17e}");
    }
    t.push_str(");\nboundaryField {\n");
    let mut ufile = format!("{HEADER}dimensions [0 1 -1 0 0 0 0];\n");
    if let Some([ux, uy, uz]) = ph.u {
        let _ = write!(
            ufile,
            "internalField uniform ({ux} {uy} {uz});\nboundaryField {{\n"
        );
    }
    for (name, bc) in &ph.bcs {
        let _ = match bc {
            Bc::Fixed(v) => writeln!(t, "{name} {{ type fixedValue; value uniform {v}; }}"),
            Bc::ZeroGradient => writeln!(t, "{name} {{ type zeroGradient; }}"),
            Bc::Empty => writeln!(t, "{name} {{ type empty; }}"),
            Bc::Cyclic(_) => writeln!(t, "{name} {{ type cyclic; }}"),
        };
        if let Some([ux, uy, uz]) = ph.u {
            let _ = match bc {
                Bc::Empty => writeln!(ufile, "{name} {{ type empty; }}"),
                Bc::Cyclic(_) => writeln!(ufile, "{name} {{ type cyclic; }}"),
                _ => writeln!(
                    ufile,
                    "{name} {{ type fixedValue; value uniform ({ux} {uy} {uz}); }}"
                ),
            };
        }
    }
    t.push_str("}\n");
    ufile.push_str("}\n");
    write(&dir.join("0/T"), &t);
    if ph.u.is_some() {
        write(&dir.join("0/U"), &ufile);
    }
}

fn dot(a: &nalgebra::Vector3<f64>, b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// OpenFOAM's nonOrthDeltaCoeffs `1/max(n . d, 0.05 |d|)` for a face with area vector `sf`.
fn delta_coeff(sf: &nalgebra::Vector3<f64>, mag_sf: f64, d: &nalgebra::Vector3<f64>) -> f64 {
    let n = sf / mag_sf;
    1.0 / n.dot(d).max(0.05 * d.norm())
}

/// The matrix and source of `ddt(T) [+ div(phi,T) upwind] - laplacian(DT,T)`, one Euler step from T0,
/// with the operations in OpenFOAM's order (each operator's matrix on its own, then combined, then the
/// boundary coefficients added as `fvMatrix::solve` does) so the coefficients agree to the last bit.
fn assemble(
    mesh: &PolyMesh,
    g: &Geometry,
    ph: &Physics,
    t0: &[f64],
) -> (LduMatrix, LduAddressing, Vec<f64>, Vec<Interface>) {
    let nc = mesh.n_cells();
    let ni = mesh.n_internal_faces();
    let nf = mesh.n_faces();
    let rdt = 1.0 / ph.dt;
    // ddt: diag rDeltaT V, source rDeltaT T0 V0.
    let ddt_diag: Vec<f64> = g.cell_volumes.iter().map(|v| rdt * v).collect();
    let mut source: Vec<f64> = (0..nc).map(|c| rdt * t0[c] * g.cell_volumes[c]).collect();
    // laplacian: upper = deltaCoeffs * (DT |Sf|), diag = negSumDiag.
    let mut lap_upper = vec![0.0; ni];
    let mut lap_diag = vec![0.0; nc];
    for f in 0..ni {
        let (o, n) = (mesh.owner[f], mesh.neighbour[f]);
        let d = g.cell_centres[n] - g.cell_centres[o];
        let gms = ph.diffusivity * g.face_mag_areas[f];
        lap_upper[f] = delta_coeff(&g.face_areas[f], g.face_mag_areas[f], &d) * gms;
    }
    for f in 0..ni {
        lap_diag[mesh.owner[f]] -= lap_upper[f];
        lap_diag[mesh.neighbour[f]] -= lap_upper[f];
    }
    // div(phi,T) upwind: lower = -w phi, upper = lower + phi, diag = negSumDiag (column sums).
    let phi: Vec<f64> = (0..nf)
        .map(|f| ph.u.map(|u| dot(&g.face_areas[f], &u)).unwrap_or(0.0))
        .collect();
    let mut div_lower = vec![0.0; ni];
    let mut div_upper = vec![0.0; ni];
    let mut div_diag = vec![0.0; nc];
    for f in 0..ni {
        let w = if phi[f] >= 0.0 { 1.0 } else { 0.0 };
        div_lower[f] = -w * phi[f];
        div_upper[f] = div_lower[f] + phi[f];
    }
    for f in 0..ni {
        div_diag[mesh.owner[f]] -= div_lower[f];
        div_diag[mesh.neighbour[f]] -= div_upper[f];
    }
    // ((ddt + div) - laplacian)
    let conv = ph.u.is_some();
    let mut diag: Vec<f64> = (0..nc)
        .map(|c| {
            let d = if conv {
                ddt_diag[c] + div_diag[c]
            } else {
                ddt_diag[c]
            };
            d - lap_diag[c]
        })
        .collect();
    let upper: Vec<f64> = (0..ni)
        .map(|f| {
            if conv {
                div_upper[f] - lap_upper[f]
            } else {
                -lap_upper[f]
            }
        })
        .collect();
    let lower: Vec<f64> = (0..ni).map(|f| div_lower[f] - lap_upper[f]).collect();
    // Boundary: internalCoeffs into diag, boundaryCoeffs into the source, patch by patch.
    let mut interfaces = Vec::new();
    for p in &mesh.patches {
        let bc = ph
            .bcs
            .iter()
            .find(|(n, _)| *n == p.name)
            .map(|x| x.1)
            .expect("every patch has a condition");
        if let Bc::Cyclic(nbr_name) = bc {
            // A translational cyclic: delta = (Cf - C) - (Cf_nbr - C_nbr), the laplacian's coupled
            // coefficient g * nonOrthDeltaCoeff goes into diag and, as interfaceBouCoeffs, couples to the
            // cell behind face i of the neighbour patch.
            let np = mesh
                .patches
                .iter()
                .find(|q| q.name == nbr_name)
                .expect("cyclic neighbour patch");
            let mut itf = Interface::default();
            for i in 0..p.size {
                let (f, nf) = (p.start + i, np.start + i);
                let (c, cn) = (mesh.owner[f], mesh.owner[nf]);
                let delta = (g.face_centres[f] - g.cell_centres[c])
                    - (g.face_centres[nf] - g.cell_centres[cn]);
                let dc = delta_coeff(&g.face_areas[f], g.face_mag_areas[f], &delta);
                let gms = ph.diffusivity * g.face_mag_areas[f];
                let lap_ic = gms * -dc;
                let lap_bc = -gms * dc;
                diag[c] += -lap_ic;
                itf.face_cells.push(c as u32);
                itf.nbr_cells.push(cn as u32);
                itf.coeffs.push(-lap_bc);
            }
            interfaces.push(itf);
            continue;
        }
        for f in p.start..p.start + p.size {
            let c = mesh.owner[f];
            let gms = ph.diffusivity * g.face_mag_areas[f];
            let nhat = g.face_areas[f] / g.face_mag_areas[f];
            let delta = nhat * nhat.dot(&(g.face_centres[f] - g.cell_centres[c]));
            // A non-coupled patch's laplacian uses the plain deltaCoeffs, 1/|delta|, with OpenFOAM's
            // patch-normal delta.
            let dc = 1.0 / delta.norm();
            let (div_ic, div_bc, lap_ic, lap_bc) = match bc {
                Bc::Empty | Bc::Cyclic(_) => continue,
                Bc::ZeroGradient => (phi[f] * 1.0, -phi[f] * 0.0, gms * 0.0, -gms * 0.0),
                Bc::Fixed(v) => (phi[f] * 0.0, -phi[f] * v, gms * -dc, -gms * (dc * v)),
            };
            let (ic, bcoef) = if conv {
                (div_ic - lap_ic, div_bc - lap_bc)
            } else {
                (-lap_ic, -lap_bc)
            };
            diag[c] += ic;
            source[c] += bcoef;
        }
    }
    let addr = LduAddressing::new(
        nc,
        mesh.owner[..ni].iter().map(|&c| c as u32).collect(),
        mesh.neighbour.iter().map(|&c| c as u32).collect(),
    );
    let lower = if conv { Some(lower) } else { None };
    (LduMatrix { diag, upper, lower }, addr, source, interfaces)
}

/// One "Solving for T" line of an OpenFOAM log.
#[derive(Debug)]
struct LogSolve {
    solver: String,
    initial: f64,
    fin: f64,
    iters: usize,
}

fn parse_log(log: &str) -> LogSolve {
    let line = log
        .lines()
        .find(|l| l.contains(":  Solving for T"))
        .unwrap_or_else(|| panic!("no solver line in the log:\n{log}"));
    let solver = line.split(':').next().unwrap_or("").to_string();
    let num = |key: &str| -> &str {
        let s = &line[line.find(key).unwrap_or_else(|| panic!("{key} in {line}")) + key.len()..];
        s.split(',').next().unwrap_or("").trim()
    };
    LogSolve {
        solver,
        initial: num("Initial residual = ")
            .parse()
            .expect("initial residual"),
        fin: num("Final residual = ").parse().expect("final residual"),
        iters: num("No Iterations ").parse().expect("iterations"),
    }
}

fn read_written_t(path: &Path) -> Vec<f64> {
    let f = foam::read_file(path).expect("OpenFOAM's T");
    let s = f.body.stream("internalField").expect("internalField");
    s.iter()
        .find_map(|it| match it {
            Item::List(l) => l.to_scalars(),
            _ => None,
        })
        .expect("a nonuniform internalField")
}

/// What one comparison measured.
struct Outcome {
    label: String,
    of: LogSolve,
    ours: coarsefoam::linalg::SolverPerformance,
    t_diff: f64,
}

fn run_one(
    meshed: &(PathBuf, PolyMesh, Geometry),
    name: &str,
    ph: &Physics,
    solver_entry: &str,
) -> Outcome {
    let (mesh_dir, mesh, geom) = meshed;
    let dir = common::scratch(name);
    common::copy_tree(&mesh_dir.join("constant"), &dir.join("constant"));
    write_case(&dir, mesh, ph, solver_entry);
    let app = if ph.u.is_some() {
        "scalarTransportFoam"
    } else {
        "laplacianFoam"
    };
    let out = common::foam_run_ok(&dir, app);
    let log = String::from_utf8_lossy(&out.stdout).to_string();
    let of = parse_log(&log);
    let t_of = read_written_t(&dir.join(format!("{}", ph.dt)).join("T"));

    let mut ctl = FvSolution::read(&dir)
        .expect("fvSolution")
        .solver("T")
        .expect("solver entry");
    {
        let ni = mesh.n_internal_faces();
        let areas: Vec<[f64; 3]> = geom.face_areas[..ni]
            .iter()
            .map(|v| [v[0], v[1], v[2]])
            .collect();
        ctl.set_face_weights(face_area_pair_weights(&areas).into());
    }
    let t0 = initial_t(mesh.n_cells());
    let (a, addr, b, ifs) = assemble(mesh, geom, ph, &t0);
    let mut x = t0.clone();
    let ours = solve(&a, &addr, &ifs, &mut x, &b, &ctl, "T").expect("our solve");
    let tmax = t_of.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let t_diff = x
        .iter()
        .zip(&t_of)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()))
        / tmax;
    Outcome {
        label: format!("{name}: {solver_entry}"),
        of,
        ours,
        t_diff,
    }
}

/// Checks one outcome; `same_path` is false for GAMG, whose agglomeration may differ from OpenFOAM's.
fn check(o: &Outcome, same_path: bool, t_tol: f64) -> Result<(), String> {
    println!(
        "{}\n  OpenFOAM: {} init {:e} final {:e} iters {}\n  ours:     {} init {:e} final {:e} iters {}\n  |T - T_OF|/max|T_OF| = {:.2e}",
        o.label,
        o.of.solver,
        o.of.initial,
        o.of.fin,
        o.of.iters,
        o.ours.solver,
        o.ours.initial_residual,
        o.ours.final_residual,
        o.ours.n_iterations,
        o.t_diff
    );
    let mut errs = Vec::new();
    if o.ours.solver != o.of.solver {
        errs.push(format!("solver name {} vs {}", o.ours.solver, o.of.solver));
    }
    let rel = (o.ours.initial_residual - o.of.initial).abs() / o.of.initial.abs().max(1e-300);
    if rel > 1e-12 {
        errs.push(format!("initial residual differs by {rel:e} relative"));
    }
    // The assembled matrices agree with OpenFOAM's to an ulp or two, not bit for bit; Krylov solvers
    // with a weak preconditioner (none, diagonal) run long enough at tolerance 1e-10 for that to move
    // the last residuals by percents and occasionally the count by one. Everything else must agree.
    let sensitive = (o.label.contains("preconditioner none")
        || o.label.contains("preconditioner diagonal"))
        && o.label.contains("tolerance 1e-10");
    if same_path {
        let di = o.ours.n_iterations.abs_diff(o.of.iters);
        if di > usize::from(sensitive) {
            errs.push(format!(
                "iterations {} vs {}",
                o.ours.n_iterations, o.of.iters
            ));
        }
        let relf = (o.ours.final_residual - o.of.fin).abs() / o.of.fin.abs().max(1e-300);
        if relf > if sensitive { 0.5 } else { 1e-3 } {
            errs.push(format!("final residual differs by {relf:e} relative"));
        }
    }
    if o.t_diff > t_tol {
        errs.push(format!("T differs by {:e} relative to max |T|", o.t_diff));
    }
    if errs.is_empty() {
        Ok(())
    } else {
        Err(format!("{}: {}", o.label, errs.join("; ")))
    }
}

fn box_2d() -> BoxSpec {
    BoxSpec {
        cells: [20, 20, 1],
        grading: [1.0, 1.0, 1.0],
        size: [1.0, 1.0, 0.05],
        two_d: true,
        cyclic_x: false,
    }
}

fn box_3d_graded() -> BoxSpec {
    BoxSpec {
        cells: [9, 7, 6],
        grading: [3.0, 0.4, 2.0],
        size: [1.0, 0.6, 0.5],
        two_d: false,
        cyclic_x: false,
    }
}

const LAP_2D: Physics = Physics {
    dt: 0.05,
    diffusivity: 0.5,
    u: None,
    bcs: [
        ("left", Bc::Fixed(1.0)),
        ("right", Bc::Fixed(0.0)),
        ("walls", Bc::ZeroGradient),
        ("frontAndBack", Bc::Empty),
    ],
};

const SYM_SOLVERS: &[&str] = &[
    "solver PCG; preconditioner DIC; tolerance 1e-10; relTol 0;",
    "solver PCG; preconditioner FDIC; tolerance 1e-10; relTol 0;",
    "solver PCG; preconditioner diagonal; tolerance 1e-10; relTol 0;",
    "solver PCG; preconditioner none; tolerance 1e-10; relTol 0;",
    "solver PCG; preconditioner DIC; tolerance 0; relTol 0.01;",
    "solver PBiCGStab; preconditioner DIC; tolerance 1e-10; relTol 0;",
    "solver PBiCGStab; preconditioner diagonal; tolerance 1e-10; relTol 0;",
    "solver PBiCGStab; preconditioner none; tolerance 1e-10; relTol 0;",
    "solver PCG; preconditioner none; tolerance 1e-6; relTol 0;",
    "solver PBiCGStab; preconditioner diagonal; tolerance 1e-6; relTol 0;",
    "solver PBiCGStab; preconditioner none; tolerance 1e-6; relTol 0;",
    "solver smoothSolver; smoother GaussSeidel; tolerance 1e-8; relTol 0;",
    "solver smoothSolver; smoother symGaussSeidel; nSweeps 2; tolerance 1e-8; relTol 0;",
    "solver smoothSolver; smoother DIC; tolerance 1e-8; relTol 0;",
    "solver smoothSolver; smoother DICGaussSeidel; nSweeps 3; tolerance 1e-8; relTol 0;",
    "solver smoothSolver; smoother GaussSeidel; nSweeps 4; tolerance 1e-30; relTol 0; maxIter 20;",
    "solver PCG; preconditioner DIC; tolerance 1e-30; relTol 0; maxIter 5;",
    "solver PCG; preconditioner DIC; tolerance 1; relTol 0; minIter 2;",
    "solver GAMG; smoother GaussSeidel; tolerance 1e-10; relTol 0;",
    "solver GAMG; smoother DIC; tolerance 1e-10; relTol 0;",
    "solver GAMG; smoother DICGaussSeidel; tolerance 1e-10; relTol 0;",
    "solver GAMG; smoother symGaussSeidel; tolerance 1e-10; relTol 0;",
    "solver GAMG; smoother GaussSeidel; nCellsInCoarsestLevel 4; directSolveCoarsest yes; tolerance 1e-10; relTol 0;",
    "solver GAMG; smoother GaussSeidel; nPreSweeps 1; nPostSweeps 3; nFinestSweeps 1; tolerance 1e-10; relTol 0;",
    "solver GAMG; smoother GaussSeidel; mergeLevels 2; tolerance 1e-10; relTol 0;",
    "solver GAMG; smoother GaussSeidel; scaleCorrection no; tolerance 1e-10; relTol 0;",
    "solver GAMG; smoother GaussSeidel; tolerance 1e-6; relTol 0.01;",
    "solver PCG; preconditioner { preconditioner GAMG; smoother DICGaussSeidel; tolerance 1e-5; relTol 0; } tolerance 1e-10; relTol 0;",
    "solver PBiCGStab; preconditioner { preconditioner GAMG; smoother GaussSeidel; nVcycles 1; } tolerance 1e-10; relTol 0;",
];

fn run_all(meshed: &(PathBuf, PolyMesh, Geometry), tag: &str, ph: &Physics, solvers: &[&str]) {
    let mut failures = Vec::new();
    for (i, s) in solvers.iter().enumerate() {
        let o = run_one(meshed, &format!("{tag}_{i}"), ph, s);
        // Our mergeLevels combines levels by re-agglomerating the composed map; the coarse face order
        // may differ from OpenFOAM's, so only the solution is compared.
        let gamg = s.contains("mergeLevels");
        // Stopped early (maxIter, minIter, loose tolerance): T is only as close as the residual says.
        let loose = s.contains("maxIter") || s.contains("minIter") || s.contains("relTol 0.01");
        let t_tol = if loose || s.contains("1e-6;") {
            1e-5
        } else {
            1e-7
        };
        if let Err(e) = check(&o, !gamg, t_tol) {
            failures.push(e);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn laplacian_2d_every_symmetric_solver() {
    let meshed = mesh_case("linalg_lap2d_mesh", &box_2d());
    run_all(&meshed, "linalg_lap2d", &LAP_2D, SYM_SOLVERS);
}

#[test]
fn laplacian_3d_graded_every_symmetric_solver() {
    let meshed = mesh_case("linalg_lap3d_mesh", &box_3d_graded());
    let ph = Physics {
        dt: 0.02,
        diffusivity: 0.8,
        u: None,
        bcs: [
            ("left", Bc::Fixed(1.0)),
            ("right", Bc::Fixed(-0.5)),
            ("walls", Bc::ZeroGradient),
            ("frontAndBack", Bc::Empty),
        ],
    };
    run_all(&meshed, "linalg_lap3d", &ph, SYM_SOLVERS);
}

#[test]
fn convection_2d_every_asymmetric_solver() {
    let meshed = mesh_case("linalg_conv2d_mesh", &box_2d());
    let ph = Physics {
        dt: 0.02,
        diffusivity: 0.01,
        u: Some([1.0, 0.5, 0.0]),
        bcs: [
            ("left", Bc::Fixed(1.0)),
            ("right", Bc::ZeroGradient),
            ("walls", Bc::Fixed(0.0)),
            ("frontAndBack", Bc::Empty),
        ],
    };
    let solvers = [
        "solver PBiCGStab; preconditioner DILU; tolerance 1e-10; relTol 0;",
        "solver PBiCG; preconditioner DILU; tolerance 1e-10; relTol 0;",
        "solver PBiCG; preconditioner diagonal; tolerance 1e-8; relTol 0;",
        "solver PBiCGStab; preconditioner diagonal; tolerance 1e-10; relTol 0;",
        "solver PBiCGStab; preconditioner none; tolerance 1e-10; relTol 0;",
        "solver smoothSolver; smoother GaussSeidel; tolerance 1e-9; relTol 0;",
        "solver smoothSolver; smoother symGaussSeidel; tolerance 1e-9; relTol 0;",
        "solver smoothSolver; smoother DILU; nSweeps 2; tolerance 1e-9; relTol 0;",
        "solver smoothSolver; smoother DILUGaussSeidel; tolerance 1e-9; relTol 0;",
        "solver GAMG; smoother GaussSeidel; tolerance 1e-10; relTol 0;",
        "solver GAMG; smoother DILU; tolerance 1e-10; relTol 0;",
        "solver GAMG; smoother DILUGaussSeidel; nCellsInCoarsestLevel 4; directSolveCoarsest yes; tolerance 1e-10; relTol 0;",
    ];
    run_all(&meshed, "linalg_conv2d", &ph, &solvers);
    // The matrix really is asymmetric, so the symmetric-only choices are refused as OpenFOAM does.
    let (dir, mesh, geom) = &meshed;
    let t0 = initial_t(mesh.n_cells());
    let (a, addr, b, _) = assemble(mesh, geom, &ph, &t0);
    assert!(!a.symmetric());
    let _ = dir;
    let mut x = t0.clone();
    let pcg = coarsefoam::linalg::SolverControls::new(SolverKind::Pcg {
        precond: coarsefoam::linalg::Preconditioner::Dic,
    });
    assert!(solve(&a, &addr, &[], &mut x, &b, &pcg, "T").is_err());
}

#[test]
fn cyclic_3d_graded_interfaces_in_every_solver() {
    let spec = BoxSpec {
        cyclic_x: true,
        cells: [10, 6, 5],
        grading: [1.0, 2.5, 0.5],
        ..box_3d_graded()
    };
    let meshed = mesh_case("linalg_cyc3d_mesh", &spec);
    // Face i of left must sit opposite face i of right (what OpenFOAM's cyclic assumes).
    let (_, mesh, geom) = &meshed;
    let left = mesh
        .patches
        .iter()
        .find(|p| p.name == "left")
        .expect("left");
    let right = mesh
        .patches
        .iter()
        .find(|p| p.name == "right")
        .expect("right");
    assert_eq!(left.kind, "cyclic");
    for i in 0..left.size {
        let d = geom.face_centres[right.start + i] - geom.face_centres[left.start + i];
        assert!(
            (d[1].abs() + d[2].abs()) < 1e-12,
            "cyclic faces {i} do not match"
        );
    }
    let ph = Physics {
        dt: 0.02,
        diffusivity: 0.8,
        u: None,
        bcs: [
            ("left", Bc::Cyclic("right")),
            ("right", Bc::Cyclic("left")),
            ("walls", Bc::Fixed(0.5)),
            ("frontAndBack", Bc::Empty),
        ],
    };
    let solvers = [
        "solver PCG; preconditioner DIC; tolerance 1e-10; relTol 0;",
        "solver PCG; preconditioner diagonal; tolerance 1e-6; relTol 0;",
        "solver PBiCGStab; preconditioner DIC; tolerance 1e-10; relTol 0;",
        "solver smoothSolver; smoother GaussSeidel; tolerance 1e-8; relTol 0;",
        "solver smoothSolver; smoother symGaussSeidel; tolerance 1e-8; relTol 0;",
        "solver smoothSolver; smoother DIC; tolerance 1e-8; relTol 0;",
        "solver smoothSolver; smoother DICGaussSeidel; tolerance 1e-8; relTol 0;",
        "solver GAMG; smoother GaussSeidel; tolerance 1e-10; relTol 0;",
        "solver GAMG; smoother DIC; tolerance 1e-10; relTol 0;",
        "solver GAMG; smoother GaussSeidel; nCellsInCoarsestLevel 4; directSolveCoarsest yes; tolerance 1e-10; relTol 0;",
    ];
    run_all(&meshed, "linalg_cyc3d", &ph, &solvers);
}
