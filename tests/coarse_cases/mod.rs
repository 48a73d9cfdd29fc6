//! Cases of glass beads in water in a closed box, built from `foam-cases/settling-bead` (its
//! 0/, fvSchemes, fvSolution, transport and gravity): any box of cubic cells, beads of several sizes
//! at given positions (one manual injector per size), a drag law, a packing model. Shared by the
//! coarse-graining tests and the full runs of `validation/run` (tests/coarse_validation.rs).

#![allow(dead_code)]

use std::fmt::Write as _;
use std::path::Path;

use super::common;

/// The MPPIC packing model of a case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Packing {
    /// `packingModel none`.
    None,
    /// `packingModel explicit` (HarrisCrighton, absolute limiting).
    Explicit,
    /// `packingModel implicit` (HarrisCrighton, applyLimiting, applyGravity off).
    Implicit,
}

/// Close-packed volume fraction of the packing models' stress.
pub const ALPHA_PACKED: f64 = 0.6;
/// `alphaMax` of the cases.
pub const ALPHA_MAX: f64 = 0.9;

/// A closed box of water with beads.
#[derive(Clone, Debug)]
pub struct BoxCase {
    /// Size (m).
    pub size: [f64; 3],
    /// Cell size (m).
    pub dx: f64,
    /// Beads: diameter (m) and position (m).
    pub beads: Vec<(f64, [f64; 3])>,
    /// Start velocity of every bead (m/s).
    pub u0: [f64; 3],
    /// `endTime`, `deltaT`, `writeInterval` (s).
    pub end: f64,
    pub dt: f64,
    pub write: f64,
    /// The drag entry (`WenYuDrag`, `ErgunWenYuDrag`).
    pub drag: &'static str,
    /// The packing model.
    pub packing: Packing,
    /// Lines inside `coarseGraining { }`.
    pub coarse: String,
    /// `averagingMethod`.
    pub averaging: &'static str,
    /// Restitution coefficient of the walls.
    pub e: f64,
}

impl BoxCase {
    /// A box of `size` in cells of `dx`, no beads, WenYu drag, no packing, run 0.01 s in 1 ms steps.
    pub fn new(size: [f64; 3], dx: f64) -> Self {
        BoxCase {
            size,
            dx,
            beads: Vec::new(),
            u0: [0.0; 3],
            end: 0.01,
            dt: 1e-3,
            write: 0.01,
            drag: "WenYuDrag",
            packing: Packing::None,
            coarse: String::new(),
            averaging: "basic",
            e: 0.9,
        }
    }

    /// Cells per direction.
    pub fn cells(&self) -> [usize; 3] {
        self.size.map(|l| (l / self.dx).round() as usize)
    }

    /// The distinct diameters, in order of first appearance.
    pub fn sizes(&self) -> Vec<f64> {
        let mut s: Vec<f64> = Vec::new();
        for (d, _) in &self.beads {
            if !s.contains(d) {
                s.push(*d);
            }
        }
        s
    }

    /// Writes the case into `dir` and meshes it.
    pub fn write(&self, dir: &Path) {
        let template = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/settling-bead");
        common::copy_tree(&template, dir);
        let [lx, ly, lz] = self.size;
        let [nx, ny, nz] = self.cells();
        let header = |class: &str, loc: &str, obj: &str| {
            format!(
                "FoamFile\n{{\n    version 2.0;\n    format ascii;\n    class {class};\n    \
                 location \"{loc}\";\n    object {obj};\n}}\n\n"
            )
        };
        let bmd = format!(
            "{}scale 1;\nvertices\n(\n    (0 0 0) ({lx} 0 0) ({lx} {ly} 0) (0 {ly} 0)\n    (0 0 {lz}) \
             ({lx} 0 {lz}) ({lx} {ly} {lz}) (0 {ly} {lz})\n);\nblocks\n(\n    hex (0 1 2 3 4 5 6 7) \
             ({nx} {ny} {nz}) simpleGrading (1 1 1)\n);\nedges ();\nboundary\n(\n    floor\n    {{\n        \
             type wall;\n        faces ((0 3 2 1));\n    }}\n    walls\n    {{\n        type wall;\n        \
             faces ((4 5 6 7) (0 4 7 3) (1 2 6 5) (0 1 5 4) (3 7 6 2));\n    }}\n);\n",
            header("dictionary", "system", "blockMeshDict")
        );
        std::fs::write(dir.join("system/blockMeshDict"), bmd).expect("blockMeshDict");
        let cd = dir.join("system/controlDict");
        let s = std::fs::read_to_string(&cd).expect("controlDict");
        let s = s
            .replace(
                "endTime         0.6;",
                &format!("endTime         {};", self.end),
            )
            .replace(
                "deltaT          1e-3;",
                &format!("deltaT          {};", self.dt),
            )
            .replace(
                "writeInterval   0.05;",
                &format!("writeInterval   {};", self.write),
            );
        std::fs::write(&cd, s).expect("controlDict");
        if self.packing == Packing::Implicit {
            let p = dir.join("system/fvSchemes");
            let s = std::fs::read_to_string(&p).expect("fvSchemes").replace(
                "Gauss linear;\n}",
                "Gauss linear;\n    div(phiGByA,kinematicCloud:alpha) Gauss linear;\n}",
            );
            std::fs::write(&p, s).expect("fvSchemes");
            let p = dir.join("system/fvSolution");
            let s = std::fs::read_to_string(&p).expect("fvSolution").replacen(
                "solvers\n{",
                "solvers\n{\n    kinematicCloud:alpha\n    {\n        solver GAMG;\n        \
                 tolerance 1e-06;\n        relTol 0;\n        smoother GaussSeidel;\n    }\n",
                1,
            );
            std::fs::write(&p, s).expect("fvSolution");
        }
        let mut injectors = String::new();
        for (k, d) in self.sizes().iter().enumerate() {
            let mut pos = header("vectorField", "constant", &format!("positions{k}"));
            pos.push_str("(\n");
            for (_, x) in self.beads.iter().filter(|b| b.0 == *d) {
                let _ = writeln!(pos, "    ({} {} {})", x[0], x[1], x[2]);
            }
            pos.push_str(")\n");
            std::fs::write(dir.join(format!("constant/positions{k}")), pos).expect("positions");
            let [u, v, w] = self.u0;
            let _ = write!(
                injectors,
                "        size{k}\n        {{\n            type manualInjection;\n            \
                 massTotal 0;\n            parcelBasisType fixed;\n            nParticle 1;\n            \
                 SOI 0;\n            positionsFile \"positions{k}\";\n            U0 ({u} {v} {w});\n            \
                 sizeDistribution\n            {{\n                type fixedValue;\n                \
                 fixedValueDistribution {{ value {d}; }}\n            }}\n        }}\n"
            );
        }
        let stress = |p_solid: f64, eps: f64| {
            format!(
                "particleStressModel {{ type HarrisCrighton; alphaPacked {ALPHA_PACKED}; pSolid \
                 {p_solid}; beta 2.0; eps {eps}; }}"
            )
        };
        let packing = match self.packing {
            Packing::None => "packingModel none;".to_string(),
            Packing::Explicit => format!(
                "packingModel explicit;\n    explicitCoeffs\n    {{\n        {}\n        \
                 correctionLimitingMethod {{ type absolute; e 0.9; }}\n    }}",
                stress(10.0, 1e-7)
            ),
            Packing::Implicit => format!(
                "packingModel implicit;\n    implicitCoeffs\n    {{\n        alphaMin 0.0001;\n        \
                 rhoMin 1.0;\n        applyLimiting true;\n        applyGravity false;\n        {}\n    }}",
                stress(5.0, 1e-2)
            ),
        };
        let e = self.e;
        let props = format!(
            "{}solution\n{{\n    active true;\n    coupled true;\n    transient yes;\n    \
             cellValueSourceCorrection off;\n    maxCo 0.3;\n    interpolationSchemes\n    {{\n        \
             rho.water cell;\n        U.water cellPoint;\n        mu.water cell;\n        alpha.water \
             cell;\n    }}\n    averagingMethod {};\n    integrationSchemes {{ U Euler; }}\n    \
             sourceTerms {{ schemes {{ U semiImplicit 1; }} }}\n}}\n\nconstantProperties\n{{\n    \
             rho0 2600;\n    alphaMax {ALPHA_MAX};\n}}\n\ncoarseGraining\n{{\n{}\n}}\n\nsubModels\n{{\n    \
             particleForces\n    {{\n        {}\n        {{\n            alphac alpha.water;\n        }}\n        \
             gravity;\n    }}\n    injectionModels\n    {{\n{injectors}    }}\n    dispersionModel none;\n    \
             patchInteractionModel localInteraction;\n    localInteractionCoeffs\n    {{\n        \
             patches\n        (\n            floor {{ type rebound; e {e}; mu 0; }}\n            walls \
             {{ type rebound; e {e}; mu 0; }}\n        );\n    }}\n    heatTransferModel none;\n    \
             surfaceFilmModel none;\n    {packing}\n    dampingModel none;\n    isotropyModel none;\n    \
             stochasticCollisionModel none;\n    collisionModel none;\n}}\n\ncloudFunctions {{}}\n",
            header("dictionary", "constant", "kinematicCloudProperties"),
            self.averaging,
            self.coarse,
            self.drag,
        );
        std::fs::write(dir.join("constant/kinematicCloudProperties"), props).expect("props");
        let _ = std::fs::remove_file(dir.join("constant/kinematicCloudPositions"));
        common::coarsefoam_ok(&["mesh"], dir);
    }
}

/// Volume of a sphere of diameter `d` (m^3).
pub fn sphere(d: f64) -> f64 {
    std::f64::consts::PI / 6.0 * d * d * d
}

/// `n` bead centres on a jittered lattice filling the box region `lo..hi` (m), deterministic.
pub fn lattice(n: usize, lo: [f64; 3], hi: [f64; 3], seed: u64) -> Vec<[f64; 3]> {
    let vol: f64 = (0..3).map(|k| hi[k] - lo[k]).product();
    let a = (vol / n as f64).cbrt();
    let m: Vec<usize> = (0..3)
        .map(|k| (((hi[k] - lo[k]) / a).floor() as usize).max(1))
        .collect();
    let mut m = [m[0], m[1], m[2]];
    while m[0] * m[1] * m[2] < n {
        // Grow the direction with the widest spacing.
        let k = (0..3)
            .max_by(|&i, &j| {
                let si = (hi[i] - lo[i]) / m[i] as f64;
                let sj = (hi[j] - lo[j]) / m[j] as f64;
                si.total_cmp(&sj)
            })
            .unwrap_or(2);
        m[k] += 1;
    }
    let mut r = seed;
    let mut next = || {
        r = r
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (r >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut out = Vec::with_capacity(n);
    'fill: for k in 0..m[2] {
        for j in 0..m[1] {
            for i in 0..m[0] {
                if out.len() == n {
                    break 'fill;
                }
                let c = [i, j, k];
                let x: [f64; 3] = std::array::from_fn(|q| {
                    let s = (hi[q] - lo[q]) / m[q] as f64;
                    lo[q] + s * (c[q] as f64 + 0.5 + 0.2 * (next() - 0.5))
                });
                out.push(x);
            }
        }
    }
    out
}

/// The parcels' positions (m) and diameters (m) of time directory `time` of case `dir`, from the
/// `positions` (v1912's `(x y z) cell` records) and `d` files of `kinematicCloud`.
pub fn beads_at(dir: &Path, time: &str) -> Vec<([f64; 3], f64)> {
    let cloud = dir.join(time).join("lagrangian/kinematicCloud");
    let text = std::fs::read_to_string(cloud.join("positions")).expect("positions");
    let x: Vec<[f64; 3]> = text
        .lines()
        .filter(|l| l.starts_with('(') && l.contains(')') && l.len() > 2)
        .map(|l| {
            let inner = &l[1..l.find(')').expect("a record")];
            let v: Vec<f64> = inner
                .split_whitespace()
                .map(|w| w.parse().expect("a coordinate"))
                .collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let p = coarsefoam::cloud::parcels::Parcels::read(&dir.join(time), "kinematicCloud")
        .expect("parcels");
    assert_eq!(p.len(), x.len(), "positions and parcels of {time}");
    x.into_iter().zip(p.d.iter().copied()).collect()
}

/// The largest "max cell volume fraction after smoothing" of a run's log.
pub fn max_smoothed_fraction(log: &str) -> f64 {
    log.lines()
        .filter_map(|l| {
            l.strip_prefix("Coarse graining: max cell volume fraction after smoothing = ")
        })
        .map(|v| v.trim().parse::<f64>().expect("a number"))
        .fold(0.0, f64::max)
}
