//! Finite-volume options (`constant/fvOptions`, else `system/fvOptions`): sources added to a
//! field's equation, as OpenFOAM v1912's `fv::options` adds them (`UEqn == fvOptions(U)`).
//!
//! Supported types:
//!
//! | type | what it adds |
//! |------|--------------|
//! | `vectorSemiImplicitSource` | `Su + Sp U` to a vector equation |
//! | `scalarSemiImplicitSource` | `Su + Sp T` to a scalar equation |
//! | `meanVelocityForce` | a uniform force along `Ubar` that holds the mean velocity at `Ubar` |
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
//! Keywords of `meanVelocityForce`: `fields (U);`, `Ubar` (m/s, the mean velocity to hold; its
//! direction is the force's), `relaxation` (default 1), `selectionMode all`. Its pressure gradient
//! (m/s^2) is read from `<start time>/uniform/<name>Properties` (`gradient`) when present and written
//! there at every write time, as v1912 does.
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
pub const SUPPORTED: &[&str] = &[
    "vectorSemiImplicitSource",
    "scalarSemiImplicitSource",
    "meanVelocityForce",
];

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

/// A `meanVelocityForce`: a uniform force along `Ubar` whose size is corrected after every velocity
/// update so that the volume-averaged velocity along `Ubar` equals `|Ubar|` (v1912's algorithm).
#[derive(Clone, Debug, PartialEq)]
pub struct MeanVelocityForce {
    /// The option's name (its dictionary key).
    pub name: String,
    /// The velocity field it acts on.
    pub field: String,
    /// The mean velocity to hold (m/s).
    pub ubar: Vector3<f64>,
    /// Under-relaxation of the gradient correction.
    pub relaxation: f64,
    /// The pressure gradient of the previous corrections (m/s^2).
    pub grad_p0: f64,
    /// The latest correction of the pressure gradient (m/s^2).
    pub d_grad_p: f64,
    /// The pressure gradient after the latest correction, written at write times (m/s^2).
    pub grad_p: f64,
    /// 1/A of the momentum matrix (s), per cell, kept at `constrain`.
    pub r_a: Vec<f64>,
}

impl MeanVelocityForce {
    fn flow_dir(&self) -> Vector3<f64> {
        self.ubar / self.ubar.norm()
    }

    /// Volume-averaged velocity along `Ubar` (m/s).
    pub fn mag_ubar_ave(&self, mesh: &FvMesh, u: &[Vector3<f64>]) -> f64 {
        let vol: f64 = mesh.v.iter().sum();
        let d = self.flow_dir();
        u.iter()
            .zip(&mesh.v)
            .map(|(u, v)| d.dot(u) * v)
            .sum::<f64>()
            / vol
    }
}

/// The options of a case.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FvOptions {
    /// The file they were read from, if any.
    pub path: Option<PathBuf>,
    /// The active semi-implicit sources.
    pub sources: Vec<SemiImplicitSource>,
    /// The active mean-velocity forces.
    pub mean_velocity: Vec<MeanVelocityForce>,
}

impl FvOptions {
    /// Reads `constant/fvOptions`, else `system/fvOptions` (as v1912 looks them up), else none.
    pub fn read(case: &crate::case::Case) -> FoamResult<FvOptions> {
        for dir in ["constant", "system"] {
            let p = case.root.join(dir).join("fvOptions");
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
        let mut mean_velocity = Vec::new();
        for e in &d.entries {
            let Some(od) = e.as_dict() else { continue };
            let name = e.key.as_str().to_string();
            let te = od.require("type")?;
            let ty = od.word("type")?;
            let n_cmpt = match ty {
                "vectorSemiImplicitSource" => 3,
                "scalarSemiImplicitSource" => 1,
                "meanVelocityForce" => 0,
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
            if n_cmpt == 0 {
                let fe = c.require("fields")?;
                let field = match fe.stream()? {
                    [Item::List(l)] if l.len() == 1 => l.item(0).and_then(|i| match i {
                        Item::Word(w) => Some(w),
                        _ => None,
                    }),
                    _ => None,
                }
                .ok_or_else(|| {
                    FoamError::at(
                        &fe.pos,
                        format!("fvOption '{name}': 'fields' must name one velocity, e.g. (U)"),
                    )
                })?;
                let ubar = Vector3::from(c.vector("Ubar")?);
                if ubar.norm() == 0.0 {
                    return Err(FoamError::at(
                        &c.require("Ubar")?.pos,
                        format!(
                            "fvOption '{name}': Ubar must not be zero (it gives the direction)"
                        ),
                    ));
                }
                mean_velocity.push(MeanVelocityForce {
                    name,
                    field,
                    ubar,
                    relaxation: c.scalar_or("relaxation", 1.0)?,
                    grad_p0: 0.0,
                    d_grad_p: 0.0,
                    grad_p: 0.0,
                    r_a: Vec::new(),
                });
                continue;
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
            mean_velocity,
        })
    }

    /// Reads the mean-velocity forces' pressure gradients from `start_dir/uniform/<name>Properties`
    /// where those files exist.
    pub fn read_state(&mut self, start_dir: &Path) -> FoamResult<()> {
        let written = self.written_gradients(start_dir)?;
        for (m, g) in self.mean_velocity.iter_mut().zip(written) {
            if let Some(g) = g {
                m.grad_p0 = g;
                m.grad_p = g;
            }
        }
        Ok(())
    }

    /// Each mean-velocity force's pressure gradient as written in `time_dir/uniform/<name>Properties`
    /// (`None` where the file is absent).
    pub fn written_gradients(&self, time_dir: &Path) -> FoamResult<Vec<Option<f64>>> {
        self.mean_velocity
            .iter()
            .map(|m| {
                let p = time_dir
                    .join("uniform")
                    .join(format!("{}Properties", m.name));
                if p.exists() {
                    Ok(Some(foam::read_file(&p)?.body.scalar("gradient")?))
                } else {
                    Ok(None)
                }
            })
            .collect()
    }

    /// Writes `uniform/<name>Properties` of each mean-velocity force into time directory `td`
    /// (named `name`), with the write precision of `opts`.
    pub fn write_state(
        &self,
        td: &crate::case::TimeDir,
        name: &str,
        opts: &foam::write::WriteOptions,
    ) -> FoamResult<()> {
        for m in &self.mean_velocity {
            let object = format!("{}Properties", m.name);
            let mut f =
                foam::FoamFile::new("dictionary", &object, Some(&format!("{name}/uniform")));
            let mut text = String::from("gradient ");
            foam::write::fmt_scalar(m.grad_p, opts.precision, &mut text);
            text.push_str(";\n");
            f.body = foam::parse_str(&text, None)?.body;
            let opts = foam::write::WriteOptions {
                format: foam::write::Format::Ascii,
                compress: false,
                ..*opts
            };
            foam::write::write_file(&td.path(&format!("uniform/{object}"))?, &f, &opts)?;
        }
        Ok(())
    }

    /// Adds the mean-velocity forces' current gradient along `Ubar` to the source of `m`
    /// (`addSup`).
    pub fn add_mean_velocity_force(
        &self,
        mesh: &FvMesh,
        field: &str,
        m: &mut FvMatrix<Vector3<f64>>,
    ) {
        for f in self.mean_velocity.iter().filter(|f| f.field == field) {
            let s = f.flow_dir() * (f.grad_p0 + f.d_grad_p);
            for c in 0..mesh.n_cells {
                m.source[c] += s * mesh.v[c];
            }
        }
    }

    /// Keeps 1/A of the momentum matrix and folds the last correction into the gradient
    /// (`constrain`, after the matrix is assembled).
    pub fn constrain(&mut self, mesh: &FvMesh, field: &str, m: &FvMatrix<Vector3<f64>>) {
        if !self.mean_velocity.iter().any(|f| f.field == field) {
            return;
        }
        let a = m.a(mesh);
        for f in self.mean_velocity.iter_mut().filter(|f| f.field == field) {
            f.r_a = a.iter().map(|a| 1.0 / a).collect();
            f.grad_p0 += f.d_grad_p;
            f.d_grad_p = 0.0;
        }
    }

    /// Corrects the velocity so that its mean along `Ubar` is `|Ubar|` and updates the gradient
    /// (`correct`, after each velocity update); returns the log lines. The caller re-evaluates the
    /// velocity's patches.
    pub fn correct(&mut self, mesh: &FvMesh, field: &str, u: &mut [Vector3<f64>]) -> Vec<String> {
        let vol: f64 = mesh.v.iter().sum();
        let mut lines = Vec::new();
        for f in self.mean_velocity.iter_mut().filter(|f| f.field == field) {
            if f.r_a.len() != u.len() {
                continue;
            }
            let r_a_ave = f.r_a.iter().zip(&mesh.v).map(|(r, v)| r * v).sum::<f64>() / vol;
            let ave = f.mag_ubar_ave(mesh, u);
            f.d_grad_p = f.relaxation * (f.ubar.norm() - ave) / r_a_ave;
            let d = f.flow_dir();
            for (x, r) in u.iter_mut().zip(&f.r_a) {
                *x += d * (r * f.d_grad_p);
            }
            f.grad_p = f.grad_p0 + f.d_grad_p;
            let (mut a, mut g) = (String::new(), String::new());
            foam::write::fmt_scalar(ave, 6, &mut a);
            foam::write::fmt_scalar(f.grad_p, 6, &mut g);
            lines.push(format!(
                "Pressure gradient source: uncorrected Ubar = {a}, pressure gradient = {g}"
            ));
        }
        lines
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
        let e = opts("f { type pressureGradientExplicitSource; }")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("pressureGradientExplicitSource") && e.contains("meanVelocityForce"),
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

    #[test]
    fn mean_velocity_force_restores_the_mean() {
        let mut o = opts(
            "d { type meanVelocityForce; selectionMode all; fields (U); Ubar (0 2 0); \
             relaxation 0.5; }",
        )
        .unwrap();
        let m = box_mesh([2, 1, 1], [3.0, 1.0, 1.0]);
        let mut fv = FvMesh::new(&m, &Geometry::new(&m));
        fv.v = vec![1.0, 2.0];
        let mut mat = FvMatrix::<Vector3<f64>>::new(&fv);
        mat.diag = vec![2.0, 8.0]; // A = diag/V = 2 and 4 per m^3: 1/A = 0.5 and 0.25 s
        o.mean_velocity[0].d_grad_p = 1.0;
        o.constrain(&fv, "U", &mat);
        assert_eq!(o.mean_velocity[0].grad_p0, 1.0);
        assert_eq!(o.mean_velocity[0].r_a, vec![0.5, 0.25]);
        let mut u = vec![Vector3::new(1.0, 1.0, 0.0), Vector3::new(0.0, 0.5, 0.0)];
        // Mean along y: (1 + 2 * 0.5)/3 = 2/3; mean 1/A = (0.5 + 0.5)/3 = 1/3;
        // dGradP = 0.5 (2 - 2/3)/(1/3) = 2, U_y += 1/A * 2.
        let lines = o.correct(&fv, "U", &mut u);
        assert!((o.mean_velocity[0].d_grad_p - 2.0).abs() < 1e-14);
        assert!((o.mean_velocity[0].grad_p - 3.0).abs() < 1e-14);
        assert!((u[0].y - 2.0).abs() < 1e-14 && (u[1].y - 1.0).abs() < 1e-14);
        assert_eq!(u[0].x, 1.0);
        assert!(lines[0].contains("pressure gradient = 3"), "{}", lines[0]);
        let mut mat2 = FvMatrix::<Vector3<f64>>::new(&fv);
        o.add_mean_velocity_force(&fv, "U", &mut mat2);
        assert!((mat2.source[1] - Vector3::new(0.0, 6.0, 0.0)).norm() < 1e-14);
    }
}
