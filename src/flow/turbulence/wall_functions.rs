//! Wall functions as OpenFOAM v1912 applies them to a RAS model's fields, and the near-wall
//! distance they use.
//!
//! | condition | field | what it does |
//! |---|---|---|
//! | `nutkWallFunction` | nut | `nu (y+ kappa / ln(E y+) - 1)` on the wall when `y+ > y+_lam`, else 0, with `y+ = Cmu^1/4 y sqrt(k_c) / nu` |
//! | `nutUWallFunction` | nut | the same with y+ from the wall-cell velocity, `y+ = (kappa |U_c - U_w| y/nu + y+)/(1 + ln(E y+))` iterated from y+_lam |
//! | `nutUSpaldingWallFunction` | nut | `max(0, u_tau^2/|dU/dn| - nu)`, u_tau from Spalding's law by Newton steps (`maxIter` 10, `tolerance` 0.01) seeded with the face's nut |
//! | `kqRWallFunction` | k | zero gradient (written with its `value`) |
//! | `epsilonWallFunction` | epsilon | fixes epsilon in the wall cells and the production G there (below) |
//! | `turbulentIntensityKineticEnergyInlet` | k | inletOutlet with inflow value `1.5 (intensity |U_p|)^2` |
//! | `turbulentMixingLengthDissipationRateInlet` | epsilon | inletOutlet with inflow value `Cmu^3/4 k_p^1.5 / mixingLength` |
//! | `turbulentMixingLengthFrequencyInlet` | omega | inletOutlet with inflow value `k_p^0.5 / (Cmu^1/4 mixingLength)` |
//!
//! `nutkWallFunction` keywords: `Cmu` (0.09), `kappa` (0.41), `E` (9.8); `epsilonWallFunction`:
//! `lowReCorrection` (false); the inlets: `intensity` (required, 0 to 1), `mixingLength` (m,
//! required), `k` (`k`). A wall function on a patch whose mesh type is not `wall` is refused
//! (v1912 aborts).
//!
//! epsilonWallFunction, as v1912 does it: every wall face adds to its cell, weighted by one over
//! the number of epsilonWallFunction faces of that cell (the corner weights),
//! `epsilon_c += w Cmu^3/4 k_c^1.5 / (kappa y)` and
//! `G_c += w (nut_w + nu) |dU/dn|_w Cmu^1/4 sqrt(k_c) / (kappa y)` (Cmu and kappa of the nut wall
//! function; with `lowReCorrection` and `y+ < y+_lam`, `w 2 k_c nu / y^2` and 0). The wall cells'
//! epsilon and G are replaced by these sums before the epsilon equation is built, the patch takes
//! the cells' values, and the epsilon matrix is constrained to them (`fvMatrix::setValues`).

use nalgebra::Vector3;

use crate::case::TimeDir;
use crate::constants::ROOTVSMALL;
use crate::field::{Aliased, FvMesh, TypedPatch, VolField};
use crate::foam::write::WriteOptions;
use crate::foam::{FoamError, FoamResult};
use crate::mesh::PolyMesh;

type V3 = Vector3<f64>;

/// The wall-function conditions and the supported type each is read as.
pub const ALIASES: &[(&str, &str)] = &[
    ("nutkWallFunction", "fixedValue"),
    ("nutUWallFunction", "fixedValue"),
    ("nutUSpaldingWallFunction", "fixedValue"),
    ("kqRWallFunction", "zeroGradient"),
    ("epsilonWallFunction", "fixedValue"),
    ("omegaWallFunction", "fixedValue"),
    ("turbulentIntensityKineticEnergyInlet", "inletOutlet"),
    ("turbulentMixingLengthDissipationRateInlet", "inletOutlet"),
    ("turbulentMixingLengthFrequencyInlet", "inletOutlet"),
];

/// The nut wall function's coefficients on one patch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NutWall {
    /// `Cmu`.
    pub cmu: f64,
    /// `kappa`, von Karman's constant.
    pub kappa: f64,
    /// `E`, the log law's roughness parameter.
    pub e: f64,
    /// The y+ where the viscous and log laws meet, from kappa and E.
    pub y_plus_lam: f64,
}

impl NutWall {
    /// From the patch's dictionary (v1912's defaults 0.09, 0.41, 9.8); a coefficient that is
    /// not positive is refused at its line (`field`, `patch` name it).
    fn read(a: &Aliased, field: &str, patch: &str) -> FoamResult<NutWall> {
        let coeff = |key: &str, default: f64, why: &str| -> FoamResult<f64> {
            let v = a.dict.scalar_or(key, default)?;
            if v > 0.0 {
                return Ok(v);
            }
            let pos = a.dict.get(key).map(|e| e.pos.clone()).unwrap_or_default();
            Err(FoamError::at(
                &pos,
                format!(
                    "field '{field}', patch '{patch}': {} {key} {v}: must be positive ({why})",
                    a.type_name
                ),
            ))
        };
        let cmu = coeff("Cmu", 0.09, "y+ = Cmu^1/4 y sqrt(k) / nu")?;
        let kappa = coeff("kappa", 0.41, "von Karman's constant")?;
        let e = coeff("E", 9.8, "the log law's ln(E y+)")?;
        Ok(NutWall {
            cmu,
            kappa,
            e,
            y_plus_lam: y_plus_lam(kappa, e),
        })
    }

    /// The entries v1912 writes for it (after `type`).
    fn entries(&self, precision: usize) -> Vec<(&'static str, String)> {
        vec![
            ("Cmu", super::log::num(self.cmu, precision)),
            ("kappa", super::log::num(self.kappa, precision)),
            ("E", super::log::num(self.e, precision)),
        ]
    }
}

/// v1912's `yPlusLam`: ten fixed-point iterations of `y+ = ln(E y+)/kappa` from 11.
pub fn y_plus_lam(kappa: f64, e: f64) -> f64 {
    let mut y = 11.0;
    for _ in 0..10 {
        y = (e * y).max(1.0).ln() / kappa;
    }
    y
}

/// Which nut wall function, with its own keywords.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NutKind {
    /// `nutkWallFunction`: y+ from the wall cell's k.
    K,
    /// `nutUWallFunction`: y+ from the wall-parallel velocity (a fixed-point iteration).
    U,
    /// `nutUSpaldingWallFunction`: u_tau from Spalding's law by Newton iterations.
    USpalding {
        /// `maxIter` (10).
        max_iter: u32,
        /// `tolerance` (0.01).
        tolerance: f64,
    },
}

impl NutKind {
    /// OpenFOAM's type name.
    fn name(self) -> &'static str {
        match self {
            NutKind::K => "nutkWallFunction",
            NutKind::U => "nutUWallFunction",
            NutKind::USpalding { .. } => "nutUSpaldingWallFunction",
        }
    }
}

/// The turbulence conditions of one field's patch (wall functions and the derived inlets).
#[derive(Clone, Debug, PartialEq)]
pub enum Role {
    /// A nut wall function with its coefficients.
    Nut(NutWall, NutKind),
    /// `kqRWallFunction`.
    KqR,
    /// `epsilonWallFunction`, with `lowReCorrection`.
    Epsilon {
        /// Use the viscous-sublayer values below y+_lam.
        low_re: bool,
    },
    /// `turbulentIntensityKineticEnergyInlet` (k): inflow faces take `1.5 (I |U_p|)^2`.
    IntensityInlet {
        /// `intensity`, a fraction of the patch velocity (0 to 1).
        intensity: f64,
    },
    /// `turbulentMixingLengthDissipationRateInlet` (epsilon): inflow faces take
    /// `Cmu^3/4 k_p^1.5 / L` (Cmu the model's).
    MixingLengthInlet {
        /// `mixingLength` L (m).
        length: f64,
        /// `k`, the name of the kinetic-energy field.
        k: String,
    },
    /// `turbulentMixingLengthFrequencyInlet` (omega): inflow faces take
    /// `sqrt(k_p) / (Cmu^1/4 L)` (Cmu the model's, else 0.09).
    FrequencyInlet {
        /// `mixingLength` L (m).
        length: f64,
        /// `k`, the name of the kinetic-energy field.
        k: String,
    },
    /// `omegaWallFunction`.
    Omega {
        /// `blended` (default true): omega = sqrt(omega_vis^2 + omega_log^2), else switched at
        /// y+_lam.
        blended: bool,
        /// `beta1` (0.075) of the viscous value 6 nu/(beta1 y^2).
        beta1: f64,
    },
}

impl Role {
    /// How the patch is written.
    pub fn typed(&self, precision: usize) -> TypedPatch {
        match self {
            Role::Nut(n, kind) => {
                let mut words = n.entries(precision);
                if let NutKind::USpalding {
                    max_iter,
                    tolerance,
                } = kind
                {
                    if *max_iter != 10 {
                        words.push(("maxIter", max_iter.to_string()));
                    }
                    if *tolerance != 0.01 {
                        words.push(("tolerance", super::log::num(*tolerance, precision)));
                    }
                }
                TypedPatch {
                    type_name: kind.name(),
                    before: Vec::new(),
                    words,
                }
            }
            Role::IntensityInlet { intensity } => TypedPatch {
                type_name: "turbulentIntensityKineticEnergyInlet",
                before: Vec::new(),
                words: vec![("intensity", super::log::num(*intensity, precision))],
            },
            Role::MixingLengthInlet { length, k } => TypedPatch {
                type_name: "turbulentMixingLengthDissipationRateInlet",
                before: Vec::new(),
                words: vec![
                    ("mixingLength", super::log::num(*length, precision)),
                    ("phi", "phi".into()),
                    ("k", k.clone()),
                ],
            },
            Role::FrequencyInlet { length, k } => TypedPatch {
                type_name: "turbulentMixingLengthFrequencyInlet",
                before: Vec::new(),
                words: vec![
                    ("mixingLength", super::log::num(*length, precision)),
                    ("phi", "phi".into()),
                    ("k", k.clone()),
                ],
            },
            Role::KqR => TypedPatch {
                type_name: "kqRWallFunction",
                before: Vec::new(),
                words: Vec::new(),
            },
            Role::Omega { blended, beta1 } => TypedPatch {
                type_name: "omegaWallFunction",
                before: vec![
                    ("blended", if *blended { "1" } else { "0" }.into()),
                    ("beta1", super::log::num(*beta1, precision)),
                ],
                words: Vec::new(),
            },
            Role::Epsilon { low_re } => TypedPatch {
                type_name: "epsilonWallFunction",
                before: vec![("lowReCorrection", if *low_re { "1" } else { "0" }.into())],
                words: Vec::new(),
            },
        }
    }
}

/// The roles of a field's patches from what [`crate::field::VolField::read_aliased`] returned;
/// an error for a wall function on a patch that is not a wall, or on the wrong field.
pub fn roles(
    mesh: &FvMesh,
    field: &str,
    aliased: &[Option<Aliased>],
    accepted: &[&str],
) -> FoamResult<Vec<Option<Role>>> {
    let mut out = Vec::with_capacity(aliased.len());
    for (p, a) in mesh.patches.iter().zip(aliased) {
        let Some(a) = a else {
            out.push(None);
            continue;
        };
        let pos = a
            .dict
            .get("type")
            .map(|e| e.pos.clone())
            .unwrap_or_default();
        if !accepted.contains(&a.type_name.as_str()) {
            return Err(FoamError::at(
                &pos,
                format!(
                    "field '{field}', patch '{}': '{}' does not apply to {field}; accepted wall \
                     functions here: {}",
                    p.name,
                    a.type_name,
                    if accepted.is_empty() {
                        "none".to_string()
                    } else {
                        accepted.join(", ")
                    }
                ),
            ));
        }
        let inlet = a.type_name.ends_with("Inlet");
        if !inlet && p.kind != "wall" {
            return Err(FoamError::at(
                &pos,
                format!(
                    "field '{field}', patch '{}': '{}' needs a wall patch, and the mesh patch is of \
                     type '{}' (set its type to wall in constant/polyMesh/boundary, or use another \
                     condition)",
                    p.name, a.type_name, p.kind
                ),
            ));
        }
        out.push(Some(match a.type_name.as_str() {
            "nutkWallFunction" => Role::Nut(NutWall::read(a, field, &p.name)?, NutKind::K),
            "nutUWallFunction" => Role::Nut(NutWall::read(a, field, &p.name)?, NutKind::U),
            "nutUSpaldingWallFunction" => {
                let max_iter = a.dict.label_or("maxIter", 10)?;
                let tolerance = a.dict.scalar_or("tolerance", 0.01)?;
                if max_iter < 1 || tolerance <= 0.0 {
                    return Err(FoamError::at(
                        &pos,
                        format!(
                            "field '{field}', patch '{}': nutUSpaldingWallFunction needs maxIter \
                             >= 1 and tolerance > 0 (given {max_iter}, {tolerance})",
                            p.name
                        ),
                    ));
                }
                Role::Nut(
                    NutWall::read(a, field, &p.name)?,
                    NutKind::USpalding {
                        max_iter: max_iter as u32,
                        tolerance,
                    },
                )
            }
            "kqRWallFunction" => Role::KqR,
            "turbulentIntensityKineticEnergyInlet" => {
                let intensity = a.dict.scalar("intensity")?;
                if !(0.0..=1.0).contains(&intensity) {
                    let pos = a
                        .dict
                        .get("intensity")
                        .map(|e| e.pos.clone())
                        .unwrap_or_default();
                    return Err(FoamError::at(
                        &pos,
                        format!(
                            "field '{field}', patch '{}': intensity {intensity}: a fraction of the \
                             mean velocity, 0 to 1",
                            p.name
                        ),
                    ));
                }
                for (k, d) in [("U", "U"), ("phi", "phi")] {
                    if a.dict.word_or(k, d)? != d {
                        return Err(FoamError::at(
                            &pos,
                            format!("{}: '{k}' other than '{d}' is not supported", a.type_name),
                        ));
                    }
                }
                Role::IntensityInlet { intensity }
            }
            "turbulentMixingLengthDissipationRateInlet" | "turbulentMixingLengthFrequencyInlet" => {
                if a.dict.word_or("phi", "phi")? != "phi" {
                    return Err(FoamError::at(
                        &pos,
                        format!("{}: 'phi' other than 'phi' is not supported", a.type_name),
                    ));
                }
                let length = a.dict.scalar("mixingLength")?;
                if length <= 0.0 {
                    let pos = a
                        .dict
                        .get("mixingLength")
                        .map(|e| e.pos.clone())
                        .unwrap_or_default();
                    return Err(FoamError::at(
                        &pos,
                        format!(
                            "field '{field}', patch '{}': mixingLength {length}: must be positive \
                             (m)",
                            p.name
                        ),
                    ));
                }
                let k = a.dict.word_or("k", "k")?.to_string();
                if a.type_name == "turbulentMixingLengthFrequencyInlet" {
                    Role::FrequencyInlet { length, k }
                } else {
                    Role::MixingLengthInlet { length, k }
                }
            }
            "omegaWallFunction" => {
                let beta1 = a.dict.scalar_or("beta1", 0.075)?;
                if beta1 <= 0.0 {
                    let pos = a
                        .dict
                        .get("beta1")
                        .map(|e| e.pos.clone())
                        .unwrap_or_default();
                    return Err(FoamError::at(
                        &pos,
                        format!(
                            "field '{field}', patch '{}': omegaWallFunction beta1 {beta1}: must be \
                             positive (omega_vis = 6 nu / (beta1 y^2))",
                            p.name
                        ),
                    ));
                }
                Role::Omega {
                    blended: a.dict.switch_or("blended", true)?,
                    beta1,
                }
            }
            _ => Role::Epsilon {
                low_re: a.dict.switch_or("lowReCorrection", false)?,
            },
        }));
    }
    Ok(out)
}

/// The distance (m) from each wall-patch face's cell centre to the nearest of the wall faces
/// that share a point with it (v1912's `nearWallDist`, `y` of the wall functions); empty for
/// Writes a model's fields into a time directory being written, each patch with the type and
/// entries of its role (a wall function or derived inlet), the rest as the field's own conditions.
pub fn write_with_roles(
    mesh: &FvMesh,
    td: &TimeDir,
    name: &str,
    opts: &WriteOptions,
    fields: &[(&VolField<f64>, &Vec<Option<Role>>)],
) -> FoamResult<()> {
    for (f, roles) in fields {
        let typed: Vec<Option<TypedPatch>> = roles
            .iter()
            .map(|r| r.as_ref().map(|r| r.typed(opts.precision)))
            .collect();
        f.write_typed(mesh, &td.path(&f.name)?, name, opts, &typed)?;
    }
    Ok(())
}

/// patches that are not walls.
pub fn near_wall_distance(mesh: &FvMesh, poly: &PolyMesh) -> Vec<Vec<f64>> {
    mesh.patches
        .iter()
        .map(|p| {
            if p.kind != "wall" {
                return Vec::new();
            }
            let nbrs = point_neighbour_faces(poly, p.start, p.size);
            (0..p.size)
                .map(|i| {
                    let c = mesh.c[p.face_cells[i] as usize];
                    nbrs[i]
                        .iter()
                        .map(|&j| {
                            face_distance(
                                &c,
                                poly.faces.get(p.start + j),
                                &poly.points,
                                &mesh.cf[p.start + j],
                            )
                        })
                        .fold(f64::INFINITY, f64::min)
                })
                .collect()
        })
        .collect()
}

/// For each face of the patch of `size` faces from `start`, the patch faces (local numbers) that
/// share a point with it, itself included.
pub fn point_neighbour_faces(poly: &PolyMesh, start: usize, size: usize) -> Vec<Vec<usize>> {
    let faces: Vec<&[usize]> = (0..size).map(|i| poly.faces.get(start + i)).collect();
    let mut point_faces: std::collections::HashMap<usize, Vec<usize>> =
        std::collections::HashMap::new();
    for (i, f) in faces.iter().enumerate() {
        for &pt in *f {
            point_faces.entry(pt).or_default().push(i);
        }
    }
    faces
        .iter()
        .map(|f| {
            let mut seen: Vec<usize> = Vec::new();
            for pt in *f {
                for &j in point_faces.get(pt).map_or(&[][..], |v| v.as_slice()) {
                    if !seen.contains(&j) {
                        seen.push(j);
                    }
                }
            }
            seen
        })
        .collect()
}

/// The distance from `p` to a face: to its triangles (each edge and the face centre), as v1912's
/// `face::nearestPoint`.
pub fn face_distance(p: &V3, face: &[usize], points: &[V3], centre: &V3) -> f64 {
    if face.len() == 3 {
        return triangle_distance(p, &points[face[0]], &points[face[1]], &points[face[2]]);
    }
    let n = face.len();
    (0..n)
        .map(|i| triangle_distance(p, &points[face[i]], &points[face[(i + 1) % n]], centre))
        .fold(f64::INFINITY, f64::min)
}

/// The distance from `p` to the triangle (a, b, c) (the closest point by Voronoi regions).
fn triangle_distance(p: &V3, a: &V3, b: &V3, c: &V3) -> f64 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.norm();
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return bp.norm();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (p - (a + ab * v)).norm();
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return cp.norm();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (p - (a + ac * w)).norm();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (p - (b + (c - b) * w)).norm();
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (p - (a + ab * v + ac * w)).norm()
}

/// nut on a nutkWallFunction patch: from the face cells' k and the molecular nu.
pub fn nutk(n: &NutWall, y: &[f64], k_cells: &[f64], face_cells: &[u32], nu: f64) -> Vec<f64> {
    let cmu25 = n.cmu.powf(0.25);
    face_cells
        .iter()
        .zip(y)
        .map(|(c, y)| {
            let y_plus = cmu25 * y * k_cells[*c as usize].sqrt() / nu;
            if n.y_plus_lam < y_plus {
                nu * (y_plus * n.kappa / (n.e * y_plus).ln() - 1.0)
            } else {
                0.0
            }
        })
        .collect()
}

/// Sets nut on every nut wall-function patch of `roles` (v1912 evaluates them when nut's
/// conditions are corrected): `y` the near-wall distances, `k_cells` the cells' k, `u` the
/// velocity (its patch and wall-cell values), `nu` the molecular viscosity. The patch values nut
/// holds on entry (the last step's: v1912's fixed-value patches ignore the model's assignment of
/// nut) seed nutUSpaldingWallFunction's iteration, as v1912's do.
pub fn apply_nut_walls(
    nut: &mut VolField<f64>,
    roles: &[Option<Role>],
    mesh: &FvMesh,
    y: &[Vec<f64>],
    k_cells: &[f64],
    u: &VolField<V3>,
    nu: f64,
) {
    let mut sn = Vec::new();
    for (pi, r) in roles.iter().enumerate() {
        let Some(Role::Nut(w, kind)) = r else {
            continue;
        };
        let p = &mesh.patches[pi];
        let mag_up: Vec<f64> = p
            .face_cells
            .iter()
            .zip(&u.patches[pi].value)
            .map(|(c, uw)| (u.internal[*c as usize] - uw).norm())
            .collect();
        nut.patches[pi].value = match kind {
            NutKind::K => nutk(w, &y[pi], k_cells, &p.face_cells, nu),
            NutKind::U => mag_up
                .iter()
                .zip(&y[pi])
                .map(|(m, y)| nut_u(w, *m, *y, nu))
                .collect(),
            NutKind::USpalding {
                max_iter,
                tolerance,
            } => {
                u.patches[pi].sn_grad(p, &u.internal, &mut sn);
                (0..p.size)
                    .map(|i| {
                        let g = sn[i].norm();
                        let seed = nut.patches[pi].value[i];
                        let ut = spalding_u_tau(
                            w,
                            (*max_iter, *tolerance),
                            mag_up[i],
                            g,
                            y[pi][i],
                            nu,
                            seed,
                        );
                        (ut * ut / (g + ROOTVSMALL) - nu).max(0.0)
                    })
                    .collect()
            }
        };
    }
}

/// nutUWallFunction's nut on one face: y+ by v1912's fixed-point iteration from y+_lam
/// (`y+ <- (kappa Re_y + y+)/(1 + ln(E y+))`, at most 10 times, until the change is below 1 %
/// of y+_lam), then the log law above y+_lam, 0 below.
fn nut_u(w: &NutWall, mag_up: f64, y: f64, nu: f64) -> f64 {
    let kappa_re = w.kappa * mag_up * y / nu;
    let mut yp = w.y_plus_lam;
    let r = 1.0 / yp;
    let mut iter = 0;
    loop {
        let last = yp;
        yp = (kappa_re + yp) / (1.0 + (w.e * yp).ln());
        iter += 1;
        if (r * (yp - last)).abs() <= 0.01 || iter >= 10 {
            break;
        }
    }
    let y_plus = yp.max(0.0);
    if w.y_plus_lam < y_plus {
        nu * (y_plus * w.kappa / (w.e * y_plus).ln() - 1.0)
    } else {
        0.0
    }
}

/// nutUSpaldingWallFunction's u_tau on one face by Newton iterations on Spalding's law,
/// seeded with `sqrt((nut_w + nu) |dU/dn|)` (`seed` the face's nut_w); `limits` are
/// (maxIter, tolerance) on the relative change.
fn spalding_u_tau(
    w: &NutWall,
    (max_iter, tolerance): (u32, f64),
    mag_up: f64,
    mag_grad_u: f64,
    y: f64,
    nu: f64,
    seed: f64,
) -> f64 {
    let mut ut = ((seed + nu) * mag_grad_u).sqrt();
    if ut <= ROOTVSMALL {
        return 0.0;
    }
    let mut iter = 0;
    loop {
        let ku = (w.kappa * mag_up / ut).min(50.0);
        let fku = ku.exp() - 1.0 - ku * (1.0 + 0.5 * ku);
        let f = -ut * y / nu + mag_up / ut + 1.0 / w.e * (fku - 1.0 / 6.0 * ku * (ku * ku));
        let df = y / nu + mag_up / (ut * ut) + 1.0 / w.e * ku * fku / ut;
        let next = ut + f / df;
        let err = ((ut - next) / ut).abs();
        ut = next;
        iter += 1;
        if !(ut > ROOTVSMALL && err > tolerance && iter < max_iter) {
            break;
        }
    }
    ut.max(0.0)
}

/// What epsilonWallFunction computes for the wall cells of all its patches together.
pub struct EpsilonWall {
    /// The cells, each once, in the order of their first wall face.
    pub cells: Vec<usize>,
    /// epsilon per cell of `cells`.
    pub epsilon: Vec<f64>,
    /// G per cell of `cells`.
    pub g: Vec<f64>,
}

/// One epsilonWallFunction patch's inputs.
pub struct EpsilonPatch<'a> {
    /// Patch index.
    pub patch: usize,
    /// lowReCorrection.
    pub low_re: bool,
    /// The nut wall function of the same patch.
    pub nut: NutWall,
    /// nut's patch values.
    pub nut_w: &'a [f64],
    /// |dU/dn| on the faces (1/s).
    pub mag_grad_u: Vec<f64>,
}

/// The wall cells' epsilon and G (v1912's `calculateTurbulenceFields`).
pub fn epsilon_wall(
    mesh: &FvMesh,
    patches: &[EpsilonPatch],
    y: &[Vec<f64>],
    k: &[f64],
    nu: f64,
) -> EpsilonWall {
    let mut count = vec![0u32; mesh.n_cells];
    for ep in patches {
        for c in &mesh.patches[ep.patch].face_cells {
            count[*c as usize] += 1;
        }
    }
    let mut slot = vec![usize::MAX; mesh.n_cells];
    let mut out = EpsilonWall {
        cells: Vec::new(),
        epsilon: Vec::new(),
        g: Vec::new(),
    };
    for ep in patches {
        let p = &mesh.patches[ep.patch];
        let cmu25 = ep.nut.cmu.powf(0.25);
        let cmu75 = ep.nut.cmu.powf(0.75);
        let kappa = ep.nut.kappa;
        for (i, &c) in p.face_cells.iter().enumerate() {
            let c = c as usize;
            let yi = y[ep.patch][i];
            let kc = k[c];
            let w = 1.0 / f64::from(count[c]);
            let y_plus = cmu25 * yi * kc.sqrt() / nu;
            let (mut e, mut g) = (
                w * cmu75 * kc.powf(1.5) / (kappa * yi),
                w * (ep.nut_w[i] + nu) * ep.mag_grad_u[i] * cmu25 * kc.sqrt() / (kappa * yi),
            );
            if ep.low_re && y_plus < ep.nut.y_plus_lam {
                e = w * 2.0 * kc * nu / (yi * yi);
                g = 0.0;
            }
            if slot[c] == usize::MAX {
                slot[c] = out.cells.len();
                out.cells.push(c);
                out.epsilon.push(0.0);
                out.g.push(0.0);
            }
            out.epsilon[slot[c]] += e;
            out.g[slot[c]] += g;
        }
    }
    out
}

/// v1912's `updateCoeffs` of a model field's inlet conditions as its matrix is built: the
/// inflow fraction of every inletOutlet-type patch from the flux `phi`, and the inflow values of
/// the derived inlets (`u`: the velocity, `k`: the kinetic energy, `cmu`: the model's Cmu).
pub fn update_inlets(
    f: &mut crate::field::VolField<f64>,
    roles: &[Option<Role>],
    mesh: &FvMesh,
    phi: &crate::field::SurfaceField,
    u: &crate::field::VolField<Vector3<f64>>,
    k: Option<&crate::field::VolField<f64>>,
    cmu: f64,
) {
    for (pi, r) in roles.iter().enumerate() {
        let inlet = match r {
            Some(Role::IntensityInlet { intensity }) => u.patches[pi]
                .value
                .iter()
                .map(|v| 1.5 * (intensity * intensity) * v.norm_squared())
                .collect(),
            Some(Role::MixingLengthInlet { length, .. }) => {
                let Some(k) = k else { continue };
                let cmu75 = cmu.powf(0.75);
                k.patches[pi]
                    .value
                    .iter()
                    .map(|kp| cmu75 * kp * kp.sqrt() / length)
                    .collect()
            }
            Some(Role::FrequencyInlet { length, .. }) => {
                let Some(k) = k else { continue };
                let cmu25 = cmu.powf(0.25);
                k.patches[pi]
                    .value
                    .iter()
                    .map(|kp| kp.sqrt() / (cmu25 * length))
                    .collect()
            }
            _ => continue,
        };
        if let crate::field::Bc::InletOutlet { inlet: iv, .. } = &mut f.patches[pi].bc {
            *iv = inlet;
        }
    }
    f.update_fluxes(mesh, phi);
}

/// One omegaWallFunction patch's inputs.
pub struct OmegaPatch<'a> {
    /// Patch index.
    pub patch: usize,
    /// `blended`.
    pub blended: bool,
    /// `beta1`.
    pub beta1: f64,
    /// The nut wall function of the same patch.
    pub nut: NutWall,
    /// nut's patch values.
    pub nut_w: &'a [f64],
    /// |dU/dn| on the faces (1/s).
    pub mag_grad_u: Vec<f64>,
}

/// The wall cells' omega and G (v1912's omegaWallFunction `calculate`, corner-weighted as
/// epsilonWallFunction): `omega_vis = 6 nu/(beta1 y^2)`, `omega_log = sqrt(k)/(Cmu^1/4 kappa y)`,
/// blended as `sqrt(vis^2 + log^2)` or switched at y+_lam (then G only in the log region).
pub fn omega_wall(
    mesh: &FvMesh,
    patches: &[OmegaPatch],
    y: &[Vec<f64>],
    k: &[f64],
    nu: f64,
) -> EpsilonWall {
    let mut count = vec![0u32; mesh.n_cells];
    for op in patches {
        for c in &mesh.patches[op.patch].face_cells {
            count[*c as usize] += 1;
        }
    }
    let mut slot = vec![usize::MAX; mesh.n_cells];
    let mut out = EpsilonWall {
        cells: Vec::new(),
        epsilon: Vec::new(),
        g: Vec::new(),
    };
    for op in patches {
        let p = &mesh.patches[op.patch];
        let cmu25 = op.nut.cmu.powf(0.25);
        let kappa = op.nut.kappa;
        for (i, &c) in p.face_cells.iter().enumerate() {
            let c = c as usize;
            let yi = y[op.patch][i];
            let kc = k[c];
            let w = 1.0 / f64::from(count[c]);
            let y_plus = cmu25 * yi * kc.sqrt() / nu;
            let omega_vis = 6.0 * nu / (op.beta1 * (yi * yi));
            let omega_log = kc.sqrt() / (cmu25 * kappa * yi);
            let mut include_g = true;
            let o = if op.blended {
                w * (omega_vis * omega_vis + omega_log * omega_log).sqrt()
            } else if op.nut.y_plus_lam < y_plus {
                w * omega_log
            } else {
                include_g = false;
                w * omega_vis
            };
            let g = if include_g {
                w * (op.nut_w[i] + nu) * op.mag_grad_u[i] * cmu25 * kc.sqrt() / (kappa * yi)
            } else {
                0.0
            };
            if slot[c] == usize::MAX {
                slot[c] = out.cells.len();
                out.cells.push(c);
                out.epsilon.push(0.0);
                out.g.push(0.0);
            }
            out.epsilon[slot[c]] += o;
            out.g[slot[c]] += g;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn y_plus_lam_is_v1912s() {
        // v1912's value for kappa 0.41, E 9.8 (11.53 to four digits, the usual quote).
        let y = y_plus_lam(0.41, 9.8);
        assert!((y - 11.53).abs() < 5e-3, "{y}");
        assert!(((9.8f64 * y).ln() / 0.41 - y).abs() < 1e-3);
    }

    #[test]
    fn triangle_distance_regions() {
        let (a, b, c) = (V3::zeros(), V3::new(1.0, 0.0, 0.0), V3::new(0.0, 1.0, 0.0));
        let d = |p: V3| triangle_distance(&p, &a, &b, &c);
        assert!((d(V3::new(0.2, 0.2, 0.5)) - 0.5).abs() < 1e-15);
        assert!((d(V3::new(-1.0, -1.0, 0.0)) - 2f64.sqrt()).abs() < 1e-15);
        assert!((d(V3::new(0.5, -2.0, 0.0)) - 2.0).abs() < 1e-15);
        assert!((d(V3::new(1.0, 1.0, 0.0)) - 0.5f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn nutk_is_zero_in_the_viscous_layer_and_log_law_above() {
        let n = NutWall {
            cmu: 0.09,
            kappa: 0.41,
            e: 9.8,
            y_plus_lam: y_plus_lam(0.41, 9.8),
        };
        // y+ = 0.09^0.25 * y * sqrt(k) / nu
        let nu = 1e-5;
        let v = nutk(&n, &[1e-4, 1e-2], &[1.0], &[0, 0], nu);
        assert_eq!(v[0], 0.0);
        let yp = 0.09f64.powf(0.25) * 1e-2 / nu;
        assert!((v[1] - nu * (yp * 0.41 / (9.8 * yp).ln() - 1.0)).abs() < 1e-18);
    }
}
