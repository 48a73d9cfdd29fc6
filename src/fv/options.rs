//! Finite-volume options (`constant/fvOptions`, else `system/fvOptions`): sources added to a
//! field's equation, as OpenFOAM v1912's `fv::options` adds them (`UEqn == fvOptions(U)`).
//!
//! Supported types:
//!
//! | type | what it adds |
//! |------|--------------|
//! | `vectorSemiImplicitSource` | `Su + Sp U` to a vector equation |
//! | `scalarSemiImplicitSource` | `Su + Sp T` to a scalar equation |
//!
//! Keywords of a semi-implicit source (directly in its dictionary, or in `<type>Coeffs`):
//!
//! | keyword | meaning | default |
//! |---------|---------|---------|
//! | `active` | switch the source on or off | yes |
//! | `timeStart`, `duration` | active only for `timeStart <= t <= timeStart + duration` (s) | always |
//! | `selectionMode` | cells it acts on: `all` (the only mode supported) | required |
//! | `volumeMode` | `absolute`: the rates are totals over the selected volume; `specific`: per m^3 | required |
//! | `injectionRateSuSp` | `{ <field> (<Su> <Sp>); }`, Su in field units/s (per m^3 if specific), Sp in 1/s | required |
//!
//! ```text
//! drivingForce
//! {
//!     type            vectorSemiImplicitSource;
//!     selectionMode   all;
//!     volumeMode      specific;
//!     injectionRateSuSp { U ((8 0 0) 0); }
//! }
//! ```

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use super::matrix::FvMatrix;
use crate::field::{FieldValue, FvMesh};
use crate::foam::{self, Dict, FoamError, FoamResult, Item, value::item_vector};

/// The option types coarsefoam supports (OpenFOAM's type names).
pub const SUPPORTED: &[&str] = &["vectorSemiImplicitSource", "scalarSemiImplicitSource"];

/// How the injection rates relate to the selected cells' volume.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VolumeMode {
    /// The rates are totals over the selected volume (divided by it per cell).
    Absolute,
    /// The rates are per unit volume.
    Specific,
}

/// One field's rates of a semi-implicit source: `Su` (one value per component) and `Sp`.
#[derive(Clone, Debug, PartialEq)]
pub struct SuSp {
    /// Field name (`U`, `T`).
    pub field: String,
    /// Explicit part, per component (field units per s, per m^3 for `specific`).
    pub su: Vec<f64>,
    /// Implicit coefficient (1/s, per m^3 for `specific`).
    pub sp: f64,
}

/// A `vectorSemiImplicitSource` or `scalarSemiImplicitSource` acting on all cells.
#[derive(Clone, Debug, PartialEq)]
pub struct SemiImplicitSource {
    /// The option's name (its dictionary key).
    pub name: String,
    /// 3 for the vector type, 1 for the scalar type.
    pub n_cmpt: usize,
    /// Volume mode.
    pub volume_mode: VolumeMode,
    /// The active time window (start, end) in s, if any.
    pub window: Option<(f64, f64)>,
    /// The rates, per field.
    pub rates: Vec<SuSp>,
}

/// The options of a case.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FvOptions {
    /// The file they were read from, if any.
    pub path: Option<PathBuf>,
    /// The active semi-implicit sources.
    pub sources: Vec<SemiImplicitSource>,
}

impl FvOptions {
    /// Reads `constant/fvOptions`, else `system/fvOptions` (as v1912 looks them up), else none.
    pub fn read(case: &Path) -> FoamResult<FvOptions> {
        for dir in ["constant", "system"] {
            let p = case.join(dir).join("fvOptions");
            if p.exists() || p.with_extension("gz").exists() {
                let f = foam::read_file(&p)?;
                let mut o = FvOptions::from_dict(&f.body)?;
                o.path = Some(p);
                return Ok(o);
            }
        }
        Ok(FvOptions::default())
    }

    /// The options of a dictionary whose sub-dictionaries are the options.
    pub fn from_dict(d: &Dict) -> FoamResult<FvOptions> {
        let mut sources = Vec::new();
        for e in &d.entries {
            let Some(od) = e.as_dict() else { continue };
            let name = e.key.as_str().to_string();
            let te = od.require("type")?;
            let ty = od.word("type")?;
            let n_cmpt = match ty {
                "vectorSemiImplicitSource" => 3,
                "scalarSemiImplicitSource" => 1,
                other => {
                    return Err(FoamError::at(
                        &te.pos,
                        format!(
                            "fvOption '{name}': unknown type '{other}'; supported: {}",
                            SUPPORTED.join(" ")
                        ),
                    ));
                }
            };
            if !od.switch_or("active", true)? {
                continue;
            }
            // v1912 reads the coefficients from `<type>Coeffs` when it is there.
            let c = od.opt_dict(&format!("{ty}Coeffs"))?.unwrap_or(od);
            let window = if c.contains("timeStart") {
                let s = c.scalar("timeStart")?;
                Some((s, s + c.scalar("duration")?))
            } else {
                None
            };
            let se = c.require("selectionMode")?;
            match c.word("selectionMode")? {
                "all" => {}
                other => {
                    return Err(FoamError::at(
                        &se.pos,
                        format!(
                            "fvOption '{name}': selectionMode '{other}' is not supported; \
                             supported: all"
                        ),
                    ));
                }
            }
            let ve = c.require("volumeMode")?;
            let volume_mode = match c.word("volumeMode")? {
                "absolute" => VolumeMode::Absolute,
                "specific" => VolumeMode::Specific,
                other => {
                    return Err(FoamError::at(
                        &ve.pos,
                        format!(
                            "fvOption '{name}': volumeMode '{other}' is unknown; accepted: \
                             absolute specific"
                        ),
                    ));
                }
            };
            let inj = c.dict("injectionRateSuSp")?;
            let mut rates = Vec::new();
            for fe in &inj.entries {
                let bad = || {
                    FoamError::at(
                        &fe.pos,
                        format!(
                            "fvOption '{name}', injectionRateSuSp '{}': expected ({} Sp), e.g. \
                             {}",
                            fe.key.as_str(),
                            if n_cmpt == 3 { "(Sux Suy Suz)" } else { "Su" },
                            if n_cmpt == 3 { "((1 0 0) 0)" } else { "(1 0)" }
                        ),
                    )
                };
                let items = match fe.stream() {
                    Ok([Item::List(l)]) if l.len() == 2 => l.items(),
                    _ => return Err(bad()),
                };
                let su = if n_cmpt == 3 {
                    item_vector(&items[0]).ok_or_else(bad)?.to_vec()
                } else {
                    vec![items[0].as_f64().ok_or_else(bad)?]
                };
                let sp = items[1].as_f64().ok_or_else(bad)?;
                rates.push(SuSp {
                    field: fe.key.as_str().to_string(),
                    su,
                    sp,
                });
            }
            sources.push(SemiImplicitSource {
                name,
                n_cmpt,
                volume_mode,
                window,
                rates,
            });
        }
        Ok(FvOptions {
            path: None,
            sources,
        })
    }

    /// True if some source acts on field `field` (of `n_cmpt` components).
    pub fn applies_to(&self, field: &str, n_cmpt: usize) -> bool {
        self.sources
            .iter()
            .any(|s| s.n_cmpt == n_cmpt && s.rates.iter().any(|r| r.field == field))
    }

    /// Subtracts the sources acting on `field` at time `t` (s) from `m` (the matrix of the equation
    /// `m == fvOptions(field)`): `Su` explicitly, `Sp psi` implicitly where `Sp > 0` and explicitly
    /// with the current `psi` where `Sp < 0` (OpenFOAM's `fvm::SuSp`).
    pub fn subtract_from<T: FieldValue>(
        &self,
        mesh: &FvMesh,
        field: &str,
        t: f64,
        psi: &[T],
        m: &mut FvMatrix<T>,
    ) {
        let vol: f64 = mesh.v.iter().sum();
        for s in &self.sources {
            if s.n_cmpt != T::N {
                continue;
            }
            if let Some((a, b)) = s.window
                && !(t >= a && t <= b)
            {
                continue;
            }
            let v_dash = match s.volume_mode {
                VolumeMode::Absolute => vol,
                VolumeMode::Specific => 1.0,
            };
            for r in s.rates.iter().filter(|r| r.field == field) {
                let mut su = T::zero();
                for (d, x) in r.su.iter().enumerate() {
                    su.set_cmpt(d, x / v_dash);
                }
                let sp = r.sp / v_dash;
                for c in 0..mesh.n_cells {
                    let v = mesh.v[c];
                    m.source[c] += su * v;
                    m.diag[c] -= v * sp.max(0.0);
                    m.source[c] += psi[c] * (v * sp.min(0.0));
                }
            }
        }
    }
}

/// A per-cell explicit momentum source (m/s^2, a force per unit mass), for manufactured solutions
/// and other code that drives the carrier directly.
pub type CellSource = Vec<Vector3<f64>>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Geometry;
    use crate::mesh::boxmesh::box_mesh;

    fn opts(text: &str) -> FoamResult<FvOptions> {
        FvOptions::from_dict(&foam::parse_str(text, None).unwrap().body)
    }

    #[test]
    fn semi_implicit_source_adds_su_and_susp() {
        let o = opts(
            "f { type vectorSemiImplicitSource; selectionMode all; volumeMode absolute; \
             injectionRateSuSp { U ((6 0 -3) -2); } }\n\
             g { type vectorSemiImplicitSource; active no; selectionMode all; \
             volumeMode specific; injectionRateSuSp { U ((1 1 1) 0); } }",
        )
        .unwrap();
        assert_eq!(o.sources.len(), 1);
        assert!(o.applies_to("U", 3) && !o.applies_to("T", 1));
        // Two cells of 1 m^3 and 2 m^3: absolute rates are divided by the 3 m^3 selected.
        let m = box_mesh([2, 1, 1], [3.0, 1.0, 1.0]);
        let mut fv = FvMesh::new(&m, &Geometry::new(&m));
        fv.v = vec![1.0, 2.0];
        let mut mat = FvMatrix::<Vector3<f64>>::new(&fv);
        let psi = vec![Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.0, 3.0, 0.0)];
        o.subtract_from(&fv, "U", 0.0, &psi, &mut mat);
        // Su/V' V = (2 0 -1) V; Sp = -2/3 < 0: explicit, + V Sp psi.
        assert_eq!(mat.diag, vec![0.0, 0.0]);
        let e0 = Vector3::new(2.0, 0.0, -1.0) + psi[0] * (-2.0 / 3.0);
        let e1 = Vector3::new(4.0, 0.0, -2.0) + psi[1] * (2.0 * -2.0 / 3.0);
        assert!((mat.source[0] - e0).norm() < 1e-15, "{}", mat.source[0]);
        assert!((mat.source[1] - e1).norm() < 1e-15);
        // A positive Sp goes to the diagonal (with the minus sign of `== fvOptions`).
        let o = opts(
            "f { type scalarSemiImplicitSource; selectionMode all; volumeMode specific; \
             timeStart 1; duration 2; injectionRateSuSp { T (0.5 4); } }",
        )
        .unwrap();
        let mut mat = FvMatrix::<f64>::new(&fv);
        o.subtract_from(&fv, "T", 0.5, &[1.0, 1.0], &mut mat);
        assert_eq!(mat.diag, vec![0.0, 0.0], "inactive before timeStart");
        o.subtract_from(&fv, "T", 2.0, &[1.0, 1.0], &mut mat);
        assert_eq!(mat.diag, vec![-4.0, -8.0]);
        assert_eq!(mat.source, vec![0.5, 1.0]);
    }

    #[test]
    fn bad_options_are_refused_with_what_is_accepted() {
        let e = opts("f { type meanVelocityForce; }")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("meanVelocityForce") && e.contains("vectorSemiImplicitSource"),
            "{e}"
        );
        let e = opts(
            "f { type vectorSemiImplicitSource; selectionMode cellZone; volumeMode specific; \
             injectionRateSuSp { U ((1 0 0) 0); } }",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("cellZone") && e.contains("supported: all"),
            "{e}"
        );
        let e = opts(
            "f { type vectorSemiImplicitSource; selectionMode all; volumeMode specific; \
             injectionRateSuSp { U (1 0); } }",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("((1 0 0) 0)"), "{e}");
    }
}
