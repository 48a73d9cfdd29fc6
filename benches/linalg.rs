//! Linear-solver benchmark: PCG+DIC and GAMG on a 3-D Poisson-like problem (one implicit Euler step of
//! `ddt(T) = laplacian(DT, T)` on a uniform N^3 box, DT dt / dx^2 = 10^4, T = 1 and 0 on two opposite
//! faces), solved to tolerance 1e-6, beside Debian OpenFOAM's laplacianFoam on the same case (the solve
//! time from its profiling output). Prints figures; asserts nothing.
//!
//! Run: `cargo bench --bench linalg` (N = 100: 10^6 cells; `LINALG_BENCH_N=50` for a quick look;
//! `LINALG_BENCH_OPENFOAM=0` to skip OpenFOAM).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use coarsefoam::linalg::{
    GamgControls, LduAddressing, LduMatrix, Preconditioner, Smoother, SolverControls, SolverKind,
    face_area_pair_weights, solve,
};

/// The matrix, addressing, source and internal-face area vectors of the benchmark problem.
fn problem(n: usize) -> (LduMatrix, LduAddressing, Vec<f64>, Vec<[f64; 3]>) {
    let dx = 1.0 / n as f64;
    let (dt, dt_coef) = (1.0, 1.0);
    let nc = n * n * n;
    let id = |i: usize, j: usize, k: usize| i + n * (j + n * k);
    let mut lower = Vec::with_capacity(3 * nc);
    let mut upper = Vec::with_capacity(3 * nc);
    let mut areas = Vec::with_capacity(3 * nc);
    // Faces in upper-triangular order, as blockMesh numbers them: per owner, neighbours ascending.
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let c = id(i, j, k) as u32;
                if i + 1 < n {
                    lower.push(c);
                    upper.push(id(i + 1, j, k) as u32);
                    areas.push([dx * dx, 0.0, 0.0]);
                }
                if j + 1 < n {
                    lower.push(c);
                    upper.push(id(i, j + 1, k) as u32);
                    areas.push([0.0, dx * dx, 0.0]);
                }
                if k + 1 < n {
                    lower.push(c);
                    upper.push(id(i, j, k + 1) as u32);
                    areas.push([0.0, 0.0, dx * dx]);
                }
            }
        }
    }
    let kf = dt_coef * dx * dx / dx;
    let v = dx * dx * dx;
    let mut diag = vec![v / dt; nc];
    for (&l, &u) in lower.iter().zip(&upper) {
        diag[l as usize] += kf;
        diag[u as usize] += kf;
    }
    let mut b = vec![0.0; nc];
    let kb = dt_coef * dx * dx * 2.0 / dx;
    for k in 0..n {
        for j in 0..n {
            let (c0, c1) = (id(0, j, k), id(n - 1, j, k));
            diag[c0] += kb;
            b[c0] += kb * 1.0;
            diag[c1] += kb;
        }
    }
    let nf = lower.len();
    let addr = LduAddressing::new(nc, lower, upper);
    let a = LduMatrix {
        diag,
        upper: vec![-kf; nf],
        lower: None,
    };
    (a, addr, b, areas)
}

fn controls(gamg: bool, areas: &[[f64; 3]]) -> SolverControls {
    let kind = if gamg {
        SolverKind::Gamg(Box::new(GamgControls {
            smoother: Smoother::GaussSeidel,
            face_weights: Some(face_area_pair_weights(areas).into()),
            ..GamgControls::default()
        }))
    } else {
        SolverKind::Pcg {
            precond: Preconditioner::Dic,
        }
    };
    SolverControls::new(kind).with_tolerance(1e-6, 0.0)
}

/// Writes and meshes the OpenFOAM case; returns its directory.
fn openfoam_case(n: usize) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("target/bench-linalg-{n}"));
    let h = "FoamFile { version 2.0; format ascii; class dictionary; object x; }\n";
    let w = |p: &str, t: String| {
        let path = dir.join(p);
        std::fs::create_dir_all(path.parent().expect("parent")).expect("mkdir");
        std::fs::write(path, t).expect("write");
    };
    w(
        "system/blockMeshDict",
        format!(
            "{h}convertToMeters 1;\nvertices ((0 0 0) (1 0 0) (1 1 0) (0 1 0) (0 0 1) (1 0 1) (1 1 1) (0 1 1));\n\
             blocks (hex (0 1 2 3 4 5 6 7) ({n} {n} {n}) simpleGrading (1 1 1));\n\
             boundary ( left {{ type patch; faces ((0 4 7 3)); }} right {{ type patch; faces ((1 2 6 5)); }}\n\
             walls {{ type wall; faces ((0 1 5 4) (3 7 6 2) (0 3 2 1) (4 5 6 7)); }} );\n"
        ),
    );
    w(
        "system/fvSchemes",
        format!(
            "{h}ddtSchemes {{ default Euler; }} gradSchemes {{ default Gauss linear; }} divSchemes {{ default none; }}\n\
             laplacianSchemes {{ default Gauss linear corrected; }} interpolationSchemes {{ default linear; }}\n\
             snGradSchemes {{ default corrected; }}\n"
        ),
    );
    w(
        "constant/transportProperties",
        format!("{h}DT DT [0 2 -1 0 0 0 0] 1;\n"),
    );
    w(
        "0/T",
        format!(
            "{h}dimensions [0 0 0 1 0 0 0]; internalField uniform 0;\nboundaryField {{ left {{ type fixedValue; \
             value uniform 1; }} right {{ type fixedValue; value uniform 0; }} walls {{ type zeroGradient; }} }}\n"
        ),
    );
    w(
        "system/controlDict",
        format!(
            "{h}application laplacianFoam; startFrom startTime; startTime 0; stopAt endTime; endTime 1; deltaT 1;\n\
             writeControl timeStep; writeInterval 1; writeFormat binary; writePrecision 6;\n\
             profiling {{ active true; cpuInfo false; memInfo false; sysInfo false; }}\n"
        ),
    );
    if !dir.join("constant/polyMesh/owner").exists() {
        run(&dir, "blockMesh");
    }
    dir
}

fn run(dir: &Path, cmd: &str) -> String {
    let out = Command::new("bash")
        .arg("-c")
        .arg(format!(
            "source /usr/share/openfoam/etc/bashrc >/dev/null 2>&1; cd '{}' && {cmd}",
            dir.display()
        ))
        .output()
        .expect("bash");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// OpenFOAM's solve time (s) of T at time 1 from its profiling file, and its log line.
fn openfoam_solve(dir: &Path, solver: &str) -> Option<(f64, String)> {
    std::fs::write(
        dir.join("system/fvSolution"),
        format!(
            "FoamFile {{ version 2.0; format ascii; class dictionary; object fvSolution; }}\n\
             solvers {{ T {{ {solver} tolerance 1e-06; relTol 0; }} }}\nSIMPLE {{ nNonOrthogonalCorrectors 0; }}\n"
        ),
    )
    .ok()?;
    let _ = std::fs::remove_dir_all(dir.join("1"));
    let log = run(dir, "laplacianFoam");
    let line = log
        .lines()
        .find(|l| l.contains("Solving for T"))?
        .to_string();
    let prof = std::fs::read_to_string(dir.join("1/uniform/profiling")).ok()?;
    let at = prof.find("\"fvMatrix::solve.T\"")?;
    let rest = &prof[at..];
    let t = rest.find("totalTime")?;
    let v: f64 = rest[t + 9..]
        .trim_start()
        .split(';')
        .next()?
        .trim()
        .parse()
        .ok()?;
    Some((v, line))
}

fn main() {
    let n: usize = std::env::var("LINALG_BENCH_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100);
    let with_of = std::env::var("LINALG_BENCH_OPENFOAM").map_or(true, |v| v != "0");
    let t = Instant::now();
    let (a, addr, b, areas) = problem(n);
    println!(
        "linalg bench: {n}^3 = {} cells, {} faces (assembled in {:.2} s)",
        addr.n_cells,
        addr.n_faces(),
        t.elapsed().as_secs_f64()
    );
    let mut ours = Vec::new();
    let gamg_ctl = controls(true, &areas);
    for (label, gamg) in [
        ("PCG+DIC", false),
        ("GAMG GaussSeidel", true),
        ("GAMG (agglomerated)", true),
    ] {
        // The third solve reuses the agglomeration the second cached on the addressing, as every
        // solve after the first in a run does.
        let ctl = if gamg {
            gamg_ctl.clone()
        } else {
            controls(false, &areas)
        };
        let mut x = vec![0.0; addr.n_cells];
        let t = Instant::now();
        match solve(&a, &addr, &[], &mut x, &b, &ctl, "T") {
            Ok(p) => {
                let s = t.elapsed().as_secs_f64();
                println!("  coarsefoam {label:18} {s:8.3} s   {p}");
                ours.push(s);
            }
            Err(e) => println!("  coarsefoam {label}: error {e}"),
        }
    }
    if !with_of {
        return;
    }
    if !Path::new("/usr/share/openfoam/etc/bashrc").exists() {
        println!("  OpenFOAM not installed: no comparison");
        return;
    }
    let t = Instant::now();
    let dir = openfoam_case(n);
    println!(
        "  OpenFOAM case {} ready in {:.1} s",
        dir.display(),
        t.elapsed().as_secs_f64()
    );
    for (i, (label, entry)) in [
        ("PCG+DIC", "solver PCG; preconditioner DIC;"),
        (
            "GAMG GaussSeidel",
            "solver GAMG; smoother GaussSeidel; nCellsInCoarsestLevel 10;",
        ),
    ]
    .iter()
    .enumerate()
    {
        match openfoam_solve(&dir, entry) {
            Some((s, line)) => {
                let ratio = ours.get(i).map(|o| s / o).unwrap_or(f64::NAN);
                println!(
                    "  OpenFOAM   {label:18} {s:8.3} s   {line}   (OpenFOAM / coarsefoam = {ratio:.2})"
                );
            }
            None => println!("  OpenFOAM {label}: no timing (see {})", dir.display()),
        }
    }
}
