//! `system/fvSolution`: linear-solver controls per field, the algorithm dictionaries (PISO, PIMPLE,
//! SIMPLE) and relaxation factors, with OpenFOAM v1912's keys, defaults and lookup rules.
//!
//! | keyword (in `solvers/<field>`) | default | meaning |
//! |---|---|---|
//! | `solver` | required | `PCG`, `PBiCG`, `PBiCGStab`, `smoothSolver`, `GAMG`, `diagonal` |
//! | `preconditioner` | required by PCG/PBiCGStab | `DIC`, `FDIC`, `DILU`, `diagonal`, `none` (word, or `{ preconditioner DIC; }`); `{ preconditioner GAMG; smoother ...; nVcycles 2; tolerance; relTol; GAMG keys }` |
//! | `smoother` | required by smoothSolver/GAMG | `GaussSeidel`, `symGaussSeidel`, `DIC`, `DILU`, `DICGaussSeidel`, ... |
//! | `tolerance` | 1e-6 | normalised residual to reach |
//! | `relTol` | 0 | residual relative to the initial one to reach |
//! | `maxIter` / `minIter` | 1000 / 0 | iteration bounds |
//! | `nSweeps` | 1 | smoothSolver sweeps between residual checks |
//! | GAMG: `nCellsInCoarsestLevel` 10, `mergeLevels` 1, `nPreSweeps` 0, `nPostSweeps` 2, `nFinestSweeps` 2, `maxPreSweeps` 4, `maxPostSweeps` 4, `preSweepsLevelMultiplier` 1, `postSweepsLevelMultiplier` 1, `scaleCorrection` yes for symmetric / no for asymmetric matrices, `interpolateCorrection` no, `directSolveCoarsest` no, `agglomerator` faceAreaPair; `cacheAgglomeration`, `processorAgglomerator` ignored | | |
//!
//! ```text
//! solvers { p { solver PCG; preconditioner DIC; tolerance 1e-6; relTol 0.05; } "(U|k)Final" { ... } }
//! relaxationFactors { fields { p 0.3; } equations { U 0.7; ".*" 1; } }
//! ```

use std::path::{Path, PathBuf};

use crate::foam::{self, Dict, Entry, FoamError, FoamResult, Item, Value};
use crate::linalg::{
    Agglomerator, GamgControls, GamgPreconditionerControls, LinalgError, Preconditioner, Smoother,
    SolverControls, SolverKind,
};

impl From<LinalgError> for FoamError {
    fn from(e: LinalgError) -> Self {
        FoamError::msg(e.to_string())
    }
}

/// The solver names accepted in `solver`.
pub const SOLVER_NAMES: &[&str] = &[
    "GAMG",
    "PBiCG",
    "PBiCGStab",
    "PCG",
    "diagonal",
    "smoothSolver",
];

/// A parsed `system/fvSolution`.
#[derive(Clone, Debug)]
pub struct FvSolution {
    /// The file read.
    pub path: PathBuf,
    /// The whole dictionary.
    pub dict: Dict,
    fields_relax: Option<Dict>,
    equations_relax: Option<Dict>,
    face_weights: Option<std::sync::Arc<[f64]>>,
}

impl FvSolution {
    /// Reads `case/system/fvSolution`.
    pub fn read(case: &Path) -> FoamResult<FvSolution> {
        let path = case.join("system").join("fvSolution");
        let f = foam::read_file(&path)?;
        Self::from_dict(f.body, path)
    }

    /// Interprets a parsed fvSolution dictionary read from `path`.
    pub fn from_dict(dict: Dict, path: PathBuf) -> FoamResult<FvSolution> {
        let (mut fields_relax, mut equations_relax) = (None, None);
        if let Some(r) = dict.opt_dict("relaxationFactors")? {
            if r.contains("fields") || r.contains("equations") {
                fields_relax = r.opt_dict("fields")?.cloned();
                equations_relax = r.opt_dict("equations")?.cloned();
            } else {
                // The old flat form: entries starting with "p" (and "rho") relax fields, everything
                // relaxes equations (OpenFOAM's backward-compatible reading).
                let mut f = Dict::new(r.pos.clone());
                for e in &r.entries {
                    let k = e.key.as_str();
                    if k.starts_with('p') || k.starts_with("rho") {
                        f.entries.push(e.clone());
                    }
                }
                fields_relax = Some(f);
                equations_relax = Some(r.clone());
            }
        }
        Ok(FvSolution {
            path,
            dict,
            fields_relax,
            equations_relax,
            face_weights: None,
        })
    }

    /// controls for a field name such as "p", "pFinal", "U" (regex keys as OpenFOAM; a missing entry is an
    /// error naming the key, the file and the keys that exist)
    pub fn solver(&self, field: &str) -> FoamResult<SolverControls> {
        let solvers = match self.dict.get("solvers") {
            Some(e) => match &e.value {
                Value::Dict(d) => d,
                Value::Stream(_) => {
                    return Err(FoamError::at(
                        &e.pos,
                        "'solvers' must be a dictionary { ... }",
                    ));
                }
            },
            None => {
                return Err(FoamError::at(
                    &self.dict.pos,
                    format!(
                        "{}: no 'solvers' dictionary (needed for field '{field}')",
                        self.path.display()
                    ),
                ));
            }
        };
        let Some(e) = solvers.get(field) else {
            let keys: Vec<&str> = solvers.keys().collect();
            return Err(FoamError::at(
                &solvers.pos,
                format!(
                    "keyword '{field}' is undefined in 'solvers' of {}; entries there: {}",
                    self.path.display(),
                    if keys.is_empty() {
                        "none".to_string()
                    } else {
                        keys.join(" ")
                    }
                ),
            ));
        };
        let mut c = solver_controls(e)?;
        if let Some(w) = &self.face_weights {
            c.set_face_weights(w.clone());
        }
        Ok(c)
    }

    /// Gives every GAMG (solver or preconditioner) returned by [`FvSolution::solver`] the mesh's
    /// faceAreaPair weights (from `linalg::face_area_pair_weights` of the internal-face area vectors),
    /// as OpenFOAM agglomerates; one shared `Arc` also lets the agglomeration be cached between
    /// solves. Without it GAMG pairs cells by `|upper|` and re-agglomerates at every solve.
    pub fn set_face_weights(&mut self, w: std::sync::Arc<[f64]>) {
        self.face_weights = Some(w);
    }

    /// The algorithm dictionary `name` (`PISO`, `PIMPLE`, `SIMPLE`), if present.
    pub fn algorithm(&self, name: &str) -> Option<&Dict> {
        self.dict.get(name).and_then(Entry::as_dict)
    }

    /// Relaxation factor for the field `field` (`relaxationFactors/fields`); in the final iteration
    /// `<field>Final` first, as OpenFOAM's `GeometricField::relax`. `None`: no relaxation.
    pub fn field_relaxation(&self, field: &str, final_iter: bool) -> Option<f64> {
        relaxation(self.fields_relax.as_ref(), field, final_iter)
    }

    /// Relaxation factor for the equation of `field` (`relaxationFactors/equations`); in the final
    /// iteration `<field>Final` first, as OpenFOAM's `fvMatrix::relax`. `None`: no relaxation.
    pub fn equation_relaxation(&self, field: &str, final_iter: bool) -> Option<f64> {
        relaxation(self.equations_relax.as_ref(), field, final_iter)
    }
}

/// OpenFOAM's relax / relaxationFactor pair: a name is relaxed if it is found or a `default` exists;
/// the factor is the entry, else a positive default. A non-numeric entry counts as absent.
fn relaxation(d: Option<&Dict>, field: &str, final_iter: bool) -> Option<f64> {
    let d = d?;
    let factor = |name: &str| -> Option<f64> {
        if d.contains(name) {
            d.scalar(name).ok()
        } else {
            d.scalar("default")
                .ok()
                .filter(|&v| v > crate::constants::SMALL)
        }
    };
    let relaxed = |name: &str| d.contains(name) || d.contains("default");
    if final_iter {
        let fin = format!("{field}Final");
        if relaxed(&fin) {
            return factor(&fin);
        }
    }
    if relaxed(field) {
        return factor(field);
    }
    None
}

/// The position of `key` in `d`, or of `d` itself.
fn pos_of(d: &Dict, key: &str) -> foam::Pos {
    d.get(key)
        .map(|e| e.pos.clone())
        .unwrap_or_else(|| d.pos.clone())
}

fn non_negative(d: &Dict, key: &str, default: usize) -> FoamResult<usize> {
    let v = d.label_or(key, default as i64)?;
    usize::try_from(v).map_err(|_| {
        FoamError::at(
            &pos_of(d, key),
            format!("keyword '{key}' must be a non-negative integer, found {v}"),
        )
    })
}

/// A `preconditioner` or `smoother` entry: a word, or a dictionary holding the word under the same key.
fn named_choice<'a>(d: &'a Dict, key: &str) -> FoamResult<(&'a str, foam::Pos)> {
    let e = d.require(key)?;
    match &e.value {
        Value::Dict(sub) => Ok((sub.word(key)?, pos_of(sub, key))),
        Value::Stream(_) => Ok((d.word(key)?, e.pos.clone())),
    }
}

/// Turns one `solvers` entry into controls (also the pre-2.0 form `p PCG { ... };`).
pub fn solver_controls(e: &Entry) -> FoamResult<SolverControls> {
    let owned;
    let (d, solver_name, solver_pos): (&Dict, String, foam::Pos) = match &e.value {
        Value::Dict(d) => {
            let name = d.word("solver")?.to_string();
            (d, name, pos_of(d, "solver"))
        }
        Value::Stream(s) => match s.as_slice() {
            [Item::Word(name), Item::Dict(d)] => {
                owned = d.clone();
                (&owned, name.clone(), e.pos.clone())
            }
            [Item::Word(name)] => {
                owned = Dict::new(e.pos.clone());
                (&owned, name.clone(), e.pos.clone())
            }
            _ => {
                return Err(FoamError::at(
                    &e.pos,
                    format!(
                        "solver entry '{}' must be a dictionary {{ solver ...; }}",
                        e.key.as_str()
                    ),
                ));
            }
        },
    };
    let precond = || -> FoamResult<Preconditioner> {
        let (name, pos) = named_choice(d, "preconditioner")?;
        Preconditioner::from_name(name).ok_or_else(|| {
            FoamError::at(
                &pos,
                format!(
                    "unknown preconditioner '{name}'; accepted: {}",
                    Preconditioner::NAMES.join(" ")
                ),
            )
        })
    };
    let smoother = || -> FoamResult<Smoother> {
        let (name, pos) = named_choice(d, "smoother")?;
        Smoother::from_name(name).ok_or_else(|| {
            FoamError::at(
                &pos,
                format!(
                    "unknown smoother '{name}'; accepted: {}",
                    Smoother::NAMES.join(" ")
                ),
            )
        })
    };
    let kind = match solver_name.as_str() {
        "PCG" => SolverKind::Pcg {
            precond: precond()?,
        },
        "PBiCG" => SolverKind::PBiCG {
            precond: precond()?,
        },
        "PBiCGStab" => SolverKind::PBiCGStab {
            precond: precond()?,
        },
        "smoothSolver" => SolverKind::Smooth {
            smoother: smoother()?,
            n_sweeps: d.label_or("nSweeps", 1)?,
        },
        "GAMG" => SolverKind::Gamg(Box::new(gamg_controls(d, smoother()?)?)),
        "diagonal" => SolverKind::Diagonal,
        other => {
            return Err(FoamError::at(
                &solver_pos,
                format!(
                    "unknown solver '{other}'; accepted: {}",
                    SOLVER_NAMES.join(" ")
                ),
            ));
        }
    };
    let mut c = SolverControls::new(kind);
    c.tolerance = d.scalar_or("tolerance", 1e-6)?;
    c.rel_tol = d.scalar_or("relTol", 0.0)?;
    c.max_iter = non_negative(d, "maxIter", SolverControls::DEFAULT_MAX_ITER)?;
    c.min_iter = non_negative(d, "minIter", 0)?;
    c.origin = Some(format!("{} (solvers/{})", e.pos, e.key.as_str()));
    let uses_gamg = matches!(
        c.kind,
        SolverKind::Pcg {
            precond: Preconditioner::Gamg
        } | SolverKind::PBiCG {
            precond: Preconditioner::Gamg
        } | SolverKind::PBiCGStab {
            precond: Preconditioner::Gamg
        }
    );
    if uses_gamg {
        // GAMG as a preconditioner reads its controls from the preconditioner dictionary.
        let empty = Dict::new(pos_of(d, "preconditioner"));
        let pd = d.opt_dict("preconditioner")?.unwrap_or(&empty);
        let (sname, spos) = named_choice(pd, "smoother")?;
        let sm = Smoother::from_name(sname).ok_or_else(|| {
            FoamError::at(
                &spos,
                format!(
                    "unknown smoother '{sname}'; accepted: {}",
                    Smoother::NAMES.join(" ")
                ),
            )
        })?;
        c.gamg_preconditioner = Some(Box::new(GamgPreconditionerControls {
            gamg: gamg_controls(pd, sm)?,
            tolerance: pd.scalar_or("tolerance", 1e-6)?,
            rel_tol: pd.scalar_or("relTol", 0.0)?,
            n_vcycles: non_negative(pd, "nVcycles", 2)?.max(1),
        }));
    }
    Ok(c)
}

fn gamg_controls(d: &Dict, smoother: Smoother) -> FoamResult<GamgControls> {
    let def = GamgControls::default();
    let agglomerator = match d.word_or("agglomerator", "faceAreaPair")? {
        "faceAreaPair" => Agglomerator::FaceAreaPair,
        "algebraicPair" => Agglomerator::AlgebraicPair,
        other => {
            return Err(FoamError::at(
                &pos_of(d, "agglomerator"),
                format!("unknown agglomerator '{other}'; accepted: algebraicPair faceAreaPair"),
            ));
        }
    };
    Ok(GamgControls {
        smoother,
        agglomerator,
        n_cells_in_coarsest_level: non_negative(
            d,
            "nCellsInCoarsestLevel",
            def.n_cells_in_coarsest_level,
        )?
        .max(1),
        merge_levels: non_negative(d, "mergeLevels", def.merge_levels)?.max(1),
        n_pre_sweeps: non_negative(d, "nPreSweeps", def.n_pre_sweeps)?,
        pre_sweeps_level_multiplier: non_negative(
            d,
            "preSweepsLevelMultiplier",
            def.pre_sweeps_level_multiplier,
        )?,
        max_pre_sweeps: non_negative(d, "maxPreSweeps", def.max_pre_sweeps)?,
        n_post_sweeps: non_negative(d, "nPostSweeps", def.n_post_sweeps)?,
        post_sweeps_level_multiplier: non_negative(
            d,
            "postSweepsLevelMultiplier",
            def.post_sweeps_level_multiplier,
        )?,
        max_post_sweeps: non_negative(d, "maxPostSweeps", def.max_post_sweeps)?,
        n_finest_sweeps: non_negative(d, "nFinestSweeps", def.n_finest_sweeps)?,
        interpolate_correction: d.switch_or("interpolateCorrection", def.interpolate_correction)?,
        scale_correction: match d.get("scaleCorrection") {
            Some(_) => Some(d.switch("scaleCorrection")?),
            None => def.scale_correction,
        },
        direct_solve_coarsest: d.switch_or("directSolveCoarsest", def.direct_solve_coarsest)?,
        face_weights: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> FvSolution {
        let f = foam::parse_str(text, Some(Path::new("system/fvSolution"))).unwrap();
        FvSolution::from_dict(f.body, PathBuf::from("system/fvSolution")).unwrap()
    }

    const TEXT: &str = r#"
solvers
{
    p { solver PCG; preconditioner DIC; tolerance 1e-06; relTol 0.05; }
    pFinal { $p; relTol 0; }
    "(U|k)" { solver smoothSolver; smoother symGaussSeidel; nSweeps 2; tolerance 1e-05; relTol 0.1; }
    "(U|k)Final" { $U; relTol 0; minIter 1; }
    Phi { solver GAMG; smoother DIC; nCellsInCoarsestLevel 20; cacheAgglomeration on; maxIter 50; }
    T { solver PBiCGStab; preconditioner { preconditioner DILU; } }
    bad { solver PCG; preconditioner DIX; }
    bad2 { solver ICCX; }
    bad3 { solver PCG; preconditioner { preconditioner GAMG; smoother GaussSeidel; } }
    old PCG { preconditioner DIC; tolerance 1e-3; };
}
PIMPLE { nOuterCorrectors 1; nCorrectors 2; }
relaxationFactors { fields { p 0.3; } equations { U 0.7; ".*Final" 1; } }
"#;

    #[test]
    fn reads_solver_entries() {
        let s = parse(TEXT);
        let p = s.solver("p").unwrap();
        assert_eq!(
            p.kind,
            SolverKind::Pcg {
                precond: Preconditioner::Dic
            }
        );
        assert_eq!(
            (p.tolerance, p.rel_tol, p.max_iter, p.min_iter),
            (1e-6, 0.05, 1000, 0)
        );
        assert_eq!(s.solver("pFinal").unwrap().rel_tol, 0.0);
        let u = s.solver("UFinal").unwrap();
        assert_eq!(
            u.kind,
            SolverKind::Smooth {
                smoother: Smoother::SymGaussSeidel,
                n_sweeps: 2
            }
        );
        assert_eq!((u.tolerance, u.rel_tol, u.min_iter), (1e-5, 0.0, 1));
        assert_eq!(s.solver("k").unwrap().rel_tol, 0.1);
        let SolverKind::Gamg(g) = s.solver("Phi").unwrap().kind else {
            panic!("not GAMG")
        };
        assert_eq!(g.smoother, Smoother::Dic);
        assert_eq!(g.n_cells_in_coarsest_level, 20);
        assert_eq!(
            (g.n_pre_sweeps, g.n_post_sweeps, g.n_finest_sweeps),
            (0, 2, 2)
        );
        assert_eq!(s.solver("Phi").unwrap().max_iter, 50);
        let mut s2 = s.clone();
        let w: std::sync::Arc<[f64]> = vec![1.0, 2.0].into();
        s2.set_face_weights(w.clone());
        let SolverKind::Gamg(g2) = s2.solver("Phi").unwrap().kind else {
            panic!("not GAMG")
        };
        assert!(std::sync::Arc::ptr_eq(
            g2.face_weights.as_ref().unwrap(),
            &w
        ));
        assert_eq!(
            s.solver("T").unwrap().kind,
            SolverKind::PBiCGStab {
                precond: Preconditioner::Dilu
            }
        );
        let old = s.solver("old").unwrap();
        assert_eq!(old.tolerance, 1e-3);
    }

    #[test]
    fn errors_name_place_and_choices() {
        let s = parse(TEXT);
        let e = s.solver("bad").unwrap_err().to_string();
        assert!(
            e.contains("system/fvSolution:") && e.contains("DIX") && e.contains("DIC DILU"),
            "{e}"
        );
        let e = s.solver("bad2").unwrap_err().to_string();
        assert!(
            e.contains("ICCX") && e.contains("GAMG PBiCG PBiCGStab PCG"),
            "{e}"
        );
        let g = s.solver("bad3").unwrap();
        assert_eq!(
            g.kind,
            SolverKind::Pcg {
                precond: Preconditioner::Gamg
            }
        );
        let gp = g.gamg_preconditioner.expect("GAMG preconditioner controls");
        assert_eq!(
            (gp.gamg.smoother, gp.n_vcycles, gp.tolerance),
            (Smoother::GaussSeidel, 2, 1e-6)
        );
        let e = s.solver("rho").unwrap_err().to_string();
        assert!(
            e.contains("'rho'") && e.contains("pFinal") && e.contains("system/fvSolution"),
            "{e}"
        );
    }

    #[test]
    fn relaxation_lookup() {
        let s = parse(TEXT);
        assert_eq!(s.field_relaxation("p", false), Some(0.3));
        // no pFinal entry and no default: the final iteration uses p's factor, as OpenFOAM v1912 does
        assert_eq!(s.field_relaxation("p", true), Some(0.3));
        assert_eq!(s.field_relaxation("U", false), None);
        assert_eq!(s.equation_relaxation("U", false), Some(0.7));
        assert_eq!(s.equation_relaxation("U", true), Some(1.0));
        assert_eq!(s.equation_relaxation("k", false), None);
        assert!(s.algorithm("PIMPLE").is_some());
        assert!(s.algorithm("PISO").is_none());
        let old = parse("relaxationFactors { p 0.3; U 0.7; }");
        assert_eq!(old.field_relaxation("p", false), Some(0.3));
        assert_eq!(old.field_relaxation("U", false), None);
        assert_eq!(old.equation_relaxation("U", false), Some(0.7));
    }
}
