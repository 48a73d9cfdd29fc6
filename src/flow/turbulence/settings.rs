//! `constant/turbulenceProperties[.<phase>]` as OpenFOAM v1912 reads it: the simulation type, the
//! model's name and its coefficients (from `<model>Coeffs`, else from the `RAS` dictionary itself,
//! else v1912's defaults), and the coefficient dictionary as v1912 prints it with `printCoeffs on`.
//!
//! | keyword (in `RAS`) | meaning | default |
//! |---|---|---|
//! | `RASModel` | model name (`kEpsilon`) | required |
//! | `turbulence` | solve the model's equations (`off`: nut stays as first computed) | required |
//! | `printCoeffs` | print the coefficient dictionary at start-up | `off` |
//! | `kMin`, `epsilonMin`, `omegaMin` | lower bounds of `bound()` | `SMALL` (1e-15) |
//! | `<model>Coeffs` | the model's coefficients | v1912's defaults |
//!
//! ```text
//! simulationType RAS;
//! RAS { RASModel kEpsilon; turbulence on; printCoeffs on; kEpsilonCoeffs { Cmu 0.09; } }
//! ```
//!
//! `simulationType laminar` takes `laminar { laminarModel Stokes; }` (v1912's keyword; `model`,
//! the OpenFOAM Foundation's spelling, is read too) or no `laminar` dictionary.

use std::path::{Path, PathBuf};

use super::les::delta::VanDriest;
use crate::constants::SMALL;
use crate::foam::Pos;
use crate::foam::value::{Entry, Value};
use crate::foam::write::fmt_scalar;
use crate::foam::{self, Dict, FoamError, FoamResult, Item};

/// The RAS models v1912's incompressible library has, for the refusal message.
const V1912_RAS: &[&str] = &[
    "LRR",
    "LamBremhorstKE",
    "LaunderSharmaKE",
    "LienCubicKE",
    "LienLeschziner",
    "RNGkEpsilon",
    "SSG",
    "ShihQuadraticKE",
    "SpalartAllmaras",
    "kEpsilon",
    "kEpsilonPhitF",
    "kOmega",
    "kOmega2006",
    "kOmegaSST",
    "kOmegaSSTLM",
    "kOmegaSSTSAS",
    "kkLOmega",
    "qZeta",
    "realizableKE",
    "v2f",
];

/// The RAS models coarsefoam solves.
pub const ACCEPTED_RAS: &[&str] = &["kEpsilon", "kOmega", "kOmegaSST", "realizableKE"];

/// The LES models v1912's incompressible library has, for the refusal message.
const V1912_LES: &[&str] = &[
    "DeardorffDiffStress",
    "SpalartAllmarasDDES",
    "SpalartAllmarasDES",
    "SpalartAllmarasIDDES",
    "Smagorinsky",
    "WALE",
    "dynamicKEqn",
    "dynamicLagrangian",
    "kEqn",
    "kOmegaSSTDDES",
    "kOmegaSSTDES",
    "kOmegaSSTIDDES",
];

/// The LES models coarsefoam solves.
pub const ACCEPTED_LES: &[&str] = &["Smagorinsky", "WALE", "kEqn"];

/// The LES deltas v1912 has, for the refusal message.
const V1912_DELTAS: &[&str] = &[
    "DeltaOmegaTilde",
    "IDDESDelta",
    "Prandtl",
    "SLADelta",
    "cubeRootVol",
    "maxDeltaxyz",
    "maxDeltaxyzCubeRoot",
    "smooth",
    "vanDriest",
];

/// The LES deltas coarsefoam computes.
pub const ACCEPTED_DELTAS: &[&str] = &["cubeRootVol", "smooth", "vanDriest"];

/// The geometric deltas `smooth` and `vanDriest` take (their `delta` entry).
pub const ACCEPTED_GEOMETRIC_DELTAS: &[&str] = &["cubeRootVol"];

/// A RAS model coarsefoam solves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RasModel {
    /// The standard k-epsilon model (Launder and Spalding), v1912's `kEpsilon`.
    KEpsilon,
    /// Menter's k-omega SST, v1912's `kOmegaSST`.
    KOmegaSst,
    /// Shih et al.'s realizable k-epsilon, v1912's `realizableKE`.
    RealizableKe,
    /// Wilcox's k-omega (1998), v1912's `kOmega`.
    KOmega,
}

/// A coefficient's default as v1912 adds it to the dictionary.
#[derive(Clone, Copy, Debug)]
enum Coef {
    /// A number.
    Num(f64),
    /// A switch (`F3`, `decayControl`), printed `false`/`true`.
    Switch(bool),
}

/// An LES model coarsefoam solves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LesModel {
    /// v1912's `Smagorinsky`: k from the local equilibrium of the filtered strain.
    Smagorinsky,
    /// v1912's `kEqn`: one transport equation for the sub-grid k.
    KEqn,
    /// v1912's `WALE` (wall-adapting local eddy viscosity).
    Wale,
}

impl LesModel {
    /// OpenFOAM's type name.
    pub fn name(self) -> &'static str {
        match self {
            LesModel::Smagorinsky => "Smagorinsky",
            LesModel::KEqn => "kEqn",
            LesModel::Wale => "WALE",
        }
    }

    /// The coefficients in the order v1912 looks them up (LESeddyViscosity's `Ce` first).
    fn defaults(self) -> &'static [(&'static str, Coef)] {
        use Coef::Num;
        match self {
            LesModel::Smagorinsky | LesModel::KEqn => &[("Ce", Num(1.048)), ("Ck", Num(0.094))],
            LesModel::Wale => &[("Ce", Num(1.048)), ("Ck", Num(0.094)), ("Cw", Num(0.325))],
        }
    }
}

/// The LES filter width.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Delta {
    /// `cubeRootVol`: `deltaCoeff V^(1/3)` (3-D), `deltaCoeff sqrt(V / thickness)` (2-D).
    CubeRootVol {
        /// `deltaCoeff` (1).
        delta_coeff: f64,
    },
    /// `smooth`: cubeRootVol (from `smoothCoeffs`) with no cell more than `maxDeltaRatio` times
    /// narrower than a neighbour.
    Smooth {
        /// The geometric delta's `deltaCoeff`.
        delta_coeff: f64,
        /// `maxDeltaRatio` (no default in v1912).
        max_delta_ratio: f64,
    },
    /// `vanDriest`: cubeRootVol (from `vanDriestCoeffs`) damped near walls.
    VanDriest {
        /// The geometric delta's `deltaCoeff`.
        delta_coeff: f64,
        /// `kappa`, `Aplus`, `Cdelta`.
        coeffs: VanDriest,
    },
}

impl Delta {
    /// The geometric (cubeRootVol) delta's `deltaCoeff`.
    pub fn delta_coeff(&self) -> f64 {
        match *self {
            Delta::CubeRootVol { delta_coeff }
            | Delta::Smooth { delta_coeff, .. }
            | Delta::VanDriest { delta_coeff, .. } => delta_coeff,
        }
    }
}

impl RasModel {
    /// OpenFOAM's type name.
    pub fn name(self) -> &'static str {
        match self {
            RasModel::KEpsilon => "kEpsilon",
            RasModel::KOmegaSst => "kOmegaSST",
            RasModel::RealizableKe => "realizableKE",
            RasModel::KOmega => "kOmega",
        }
    }

    /// The coefficients in the order v1912 looks them up, with its defaults.
    fn defaults(self) -> &'static [(&'static str, Coef)] {
        use Coef::{Num, Switch};
        match self {
            RasModel::KEpsilon => &[
                ("Cmu", Num(0.09)),
                ("C1", Num(1.44)),
                ("C2", Num(1.92)),
                ("C3", Num(0.0)),
                ("sigmak", Num(1.0)),
                ("sigmaEps", Num(1.3)),
            ],
            RasModel::KOmega => &[
                ("betaStar", Num(0.09)),
                ("beta", Num(0.072)),
                ("gamma", Num(0.52)),
                ("alphaK", Num(0.5)),
                ("alphaOmega", Num(0.5)),
            ],
            RasModel::RealizableKe => &[
                ("A0", Num(4.0)),
                ("C2", Num(1.9)),
                ("sigmak", Num(1.0)),
                ("sigmaEps", Num(1.2)),
            ],
            RasModel::KOmegaSst => &[
                ("alphaK1", Num(0.85)),
                ("alphaK2", Num(1.0)),
                ("alphaOmega1", Num(0.5)),
                ("alphaOmega2", Num(0.856)),
                ("gamma1", Num(5.0 / 9.0)),
                ("gamma2", Num(0.44)),
                ("beta1", Num(0.075)),
                ("beta2", Num(0.0828)),
                ("betaStar", Num(0.09)),
                ("a1", Num(0.31)),
                ("b1", Num(1.0)),
                ("c1", Num(10.0)),
                ("F3", Switch(false)),
                ("decayControl", Switch(false)),
                ("kInf", Num(0.0)),
                ("omegaInf", Num(0.0)),
            ],
        }
    }
}

/// The `RAS` dictionary, typed.
#[derive(Clone, Debug)]
pub struct RasSettings {
    /// The model.
    pub model: RasModel,
    /// `turbulence`: solve the equations.
    pub turbulence: bool,
    /// The coefficients by name, as read or defaulted (in v1912's look-up order).
    pub coeffs: Vec<(&'static str, f64)>,
    /// `kMin` (m^2/s^2).
    pub k_min: f64,
    /// `epsilonMin` (m^2/s^3).
    pub epsilon_min: f64,
    /// `omegaMin` (1/s).
    pub omega_min: f64,
    /// The start-up log lines v1912 prints (model selection, and the coefficient dictionary if
    /// `printCoeffs on`).
    pub banner: Vec<String>,
    /// The file read (for error messages).
    pub path: PathBuf,
}

impl RasSettings {
    /// The coefficient `name` (one of the model's; 0 if not).
    pub fn coeff(&self, name: &str) -> f64 {
        self.coeffs
            .iter()
            .find(|(n, _)| *n == name)
            .map_or(0.0, |(_, v)| *v)
    }
}

/// The `LES` dictionary, typed.
#[derive(Clone, Debug)]
pub struct LesSettings {
    /// The model.
    pub model: LesModel,
    /// The filter width.
    pub delta: Delta,
    /// Where the LES dictionary names it (for the model's refusals).
    pub delta_pos: Pos,
    /// `turbulence`: solve the equations.
    pub turbulence: bool,
    /// The coefficients by name, as read or defaulted (in v1912's look-up order).
    pub coeffs: Vec<(&'static str, f64)>,
    /// `kMin` (m^2/s^2).
    pub k_min: f64,
    /// The start-up log lines v1912 prints.
    pub banner: Vec<String>,
    /// The file read (for error messages).
    pub path: PathBuf,
}

impl LesSettings {
    /// The coefficient `name` (one of the model's; 0 if not).
    pub fn coeff(&self, name: &str) -> f64 {
        self.coeffs
            .iter()
            .find(|(n, _)| *n == name)
            .map_or(0.0, |(_, v)| *v)
    }
}

/// What `simulationType` selects.
#[derive(Clone, Debug)]
pub enum Simulation {
    /// Laminar (Stokes).
    Laminar,
    /// A RAS model.
    Ras(RasSettings),
    /// An LES model.
    Les(LesSettings),
}

/// Reads the turbulence properties of the case (`phase`: the continuous phase, whose
/// `turbulenceProperties.<phase>` comes first). No file at all means laminar.
pub fn read(case: &Path, phase: Option<&str>) -> FoamResult<Simulation> {
    let constant = case.join("constant");
    let mut candidates = Vec::new();
    if let Some(p) = phase {
        candidates.push(constant.join(format!("turbulenceProperties.{p}")));
    }
    candidates.push(constant.join("turbulenceProperties"));
    let Some(path) = candidates.into_iter().find(|p| p.is_file()) else {
        return Ok(Simulation::Laminar);
    };
    let f = foam::read_file(&path)?;
    let (kind, pos) = f.body.single("simulationType")?;
    let kind = kind.as_word().unwrap_or_default();
    match kind {
        "laminar" => read_laminar(&f.body).map(|()| Simulation::Laminar),
        "RAS" => read_ras(&f.body, &path).map(Simulation::Ras),
        "LES" => read_les(&f.body, &path).map(Simulation::Les),
        other => Err(FoamError::at(
            pos,
            format!("simulationType '{other}': accepted: laminar, RAS, LES"),
        )),
    }
}

/// The `laminar` dictionary: Stokes only.
fn read_laminar(body: &Dict) -> FoamResult<()> {
    let Some(lam) = body.opt_dict("laminar")? else {
        return Ok(());
    };
    let key = if lam.contains("laminarModel") {
        "laminarModel"
    } else if lam.contains("model") {
        "model"
    } else {
        return Err(lam.missing("laminarModel"));
    };
    let (m, pos) = lam.single(key)?;
    let m = m.as_word().unwrap_or_default();
    if m != "Stokes" {
        return Err(FoamError::at(
            pos,
            format!(
                "{key} {m}: coarsefoam accepts Stokes only (v1912's Maxwell and \
                 generalisedNewtonian are not supported)"
            ),
        ));
    }
    Ok(())
}

/// The `RAS` dictionary.
fn read_ras(body: &Dict, path: &Path) -> FoamResult<RasSettings> {
    let ras = body.dict("RAS")?;
    let (name, pos) = ras.single("RASModel")?;
    let name = name.as_word().unwrap_or_default();
    let model = match name {
        "kEpsilon" => RasModel::KEpsilon,
        "kOmegaSST" => RasModel::KOmegaSst,
        "realizableKE" => RasModel::RealizableKe,
        "kOmega" => RasModel::KOmega,
        other => {
            let known = if V1912_RAS.contains(&other) {
                "a v1912 model coarsefoam does not solve yet"
            } else {
                "not a v1912 RAS model"
            };
            return Err(FoamError::at(
                pos,
                format!(
                    "RASModel '{other}' ({known}); coarsefoam accepts: {}",
                    ACCEPTED_RAS.join(", ")
                ),
            ));
        }
    };
    let turbulence = ras.switch("turbulence")?;
    let (coeffs, printed) = read_coeffs(ras, "RAS", model.name(), model.defaults())?;
    positive(ras, model.name(), &coeffs, "Cmu", "nut = Cmu k^2/epsilon")?;
    positive(
        ras,
        model.name(),
        &coeffs,
        "A0",
        "Cmu = 1/(A0 + As Us k/epsilon)",
    )?;
    let bound = |k: &str| lower_bound(ras, k);
    let mut banner = vec![
        "Selecting turbulence model type RAS".to_string(),
        format!("Selecting RAS turbulence model {}", model.name()),
    ];
    if model == RasModel::KOmegaSst {
        banner.push("Selecting patchDistMethod meshWave".into());
    }
    banner.extend(printed);
    Ok(RasSettings {
        model,
        turbulence,
        coeffs,
        k_min: bound("kMin")?,
        epsilon_min: bound("epsilonMin")?,
        omega_min: bound("omegaMin")?,
        banner,
        path: path.to_path_buf(),
    })
}

/// The `LES` dictionary.
fn read_les(body: &Dict, path: &Path) -> FoamResult<LesSettings> {
    let les = body.dict("LES")?;
    let (name, pos) = les.single("LESModel")?;
    let name = name.as_word().unwrap_or_default();
    let model = match name {
        "Smagorinsky" => LesModel::Smagorinsky,
        "kEqn" => LesModel::KEqn,
        "WALE" => LesModel::Wale,
        other => {
            let known = if V1912_LES.contains(&other) {
                "a v1912 model coarsefoam does not solve yet"
            } else {
                "not a v1912 LES model"
            };
            return Err(FoamError::at(
                pos,
                format!(
                    "LESModel '{other}' ({known}); coarsefoam accepts: {}",
                    ACCEPTED_LES.join(", ")
                ),
            ));
        }
    };
    let turbulence = les.switch("turbulence")?;
    let (coeffs, printed) = read_coeffs(les, "LES", model.name(), model.defaults())?;
    for c in ["Ck", "Ce", "Cw"] {
        positive(les, model.name(), &coeffs, c, "a model constant")?;
    }
    let k_min = lower_bound(les, "kMin")?;
    lower_bound(les, "epsilonMin")?;
    lower_bound(les, "omegaMin")?;
    let (delta, delta_lines) = read_delta(les)?;
    let delta_pos = les.single("delta")?.1.clone();
    let mut banner = vec![
        "Selecting turbulence model type LES".to_string(),
        format!("Selecting LES turbulence model {}", model.name()),
    ];
    banner.extend(delta_lines);
    banner.extend(printed);
    Ok(LesSettings {
        model,
        delta,
        delta_pos,
        turbulence,
        coeffs,
        k_min,
        banner,
        path: path.to_path_buf(),
    })
}

/// `Err` at the entry `name` of `d` (or at `d` when it is absent).
fn err_at(d: &Dict, name: &str, msg: String) -> FoamError {
    let p = d.get(name).map(|e| e.pos.clone()).unwrap_or_default();
    FoamError::at(&p, msg)
}

/// A positive scalar entry of `d` (`default` when absent).
fn positive_or(d: &Dict, name: &str, default: f64, what: &str) -> FoamResult<f64> {
    let v = d.scalar_or(name, default)?;
    if v <= 0.0 {
        return Err(err_at(
            d,
            name,
            format!("{what} {name} {v}: must be positive"),
        ));
    }
    Ok(v)
}

/// The `delta` entry of `d` as v1912's `LESdelta::New` reads it: the delta's name, its position
/// and the selection line it prints.
fn delta_entry(d: &Dict) -> FoamResult<(String, Pos, String)> {
    let (name, pos) = d.single("delta")?;
    let name = name.as_word().unwrap_or_default().to_string();
    let line = format!("Selecting LES delta type {name}");
    Ok((name, pos.clone(), line))
}

/// cubeRootVol's `deltaCoeff` from `d`'s `cubeRootVolCoeffs` (else `d`), default 1.
fn cube_root_vol_coeff(d: &Dict) -> FoamResult<f64> {
    let c = d.opt_dict("cubeRootVolCoeffs")?.unwrap_or(d);
    positive_or(c, "deltaCoeff", 1.0, "cubeRootVol's")
}

/// The geometric delta of `smooth` or `vanDriest` (`outer`), from `d` (its `<outer>Coeffs`):
/// cubeRootVol's deltaCoeff and its selection line.
fn geometric_delta(d: &Dict, outer: &str) -> FoamResult<(f64, String)> {
    let (name, pos, line) = delta_entry(d)?;
    if name != "cubeRootVol" {
        return Err(FoamError::at(
            &pos,
            format!(
                "{outer}'s geometric delta '{name}': coarsefoam accepts: {}",
                ACCEPTED_GEOMETRIC_DELTAS.join(", ")
            ),
        ));
    }
    Ok((cube_root_vol_coeff(d)?, line))
}

/// The LES dictionary's `delta` (v1912's `LESdelta::New` and the deltas' constructors): the
/// delta and the selection lines v1912 prints (the geometric delta's after `smooth`'s or
/// `vanDriest`'s).
fn read_delta(les: &Dict) -> FoamResult<(Delta, Vec<String>)> {
    let (name, pos, line) = delta_entry(les)?;
    let mut lines = vec![line];
    let delta = match name.as_str() {
        "cubeRootVol" => Delta::CubeRootVol {
            delta_coeff: cube_root_vol_coeff(les)?,
        },
        "smooth" => {
            // v1912 takes the geometric delta from smoothCoeffs, or from the LES dictionary
            // itself when there is none (where `delta` names smooth again).
            let d = les.opt_dict("smoothCoeffs")?.unwrap_or(les);
            let (delta_coeff, l) = geometric_delta(d, "smooth")?;
            lines.push(l);
            d.require("maxDeltaRatio")?;
            let max_delta_ratio = d.scalar("maxDeltaRatio")?;
            if max_delta_ratio < 1.0 {
                return Err(err_at(
                    d,
                    "maxDeltaRatio",
                    format!("smooth's maxDeltaRatio {max_delta_ratio}: must be at least 1"),
                ));
            }
            Delta::Smooth {
                delta_coeff,
                max_delta_ratio,
            }
        }
        "vanDriest" => {
            // v1912 requires vanDriestCoeffs (its geometric delta's dictionary); kappa is the
            // LES dictionary's.
            let d = les.dict("vanDriestCoeffs")?;
            let (delta_coeff, l) = geometric_delta(d, "vanDriest")?;
            lines.push(l);
            let calc_interval = d.label_or("calcInterval", 1)?;
            if calc_interval != 1 {
                return Err(err_at(
                    d,
                    "calcInterval",
                    format!(
                        "vanDriest's calcInterval {calc_interval}: coarsefoam recomputes the \
                         delta at every step only (calcInterval 1)"
                    ),
                ));
            }
            Delta::VanDriest {
                delta_coeff,
                coeffs: VanDriest {
                    kappa: positive_or(les, "kappa", 0.41, "vanDriest's")?,
                    a_plus: positive_or(d, "Aplus", 26.0, "vanDriest's")?,
                    c_delta: positive_or(d, "Cdelta", 0.158, "vanDriest's")?,
                },
            }
        }
        other => {
            let known = if V1912_DELTAS.contains(&other) {
                "a v1912 delta coarsefoam does not compute yet"
            } else {
                "not a v1912 LES delta"
            };
            return Err(FoamError::at(
                &pos,
                format!(
                    "delta '{other}' ({known}); coarsefoam accepts: {}",
                    ACCEPTED_DELTAS.join(", ")
                ),
            ));
        }
    };
    Ok((delta, lines))
}

/// A model's coefficients from `<model>Coeffs` in `dict` (else from `dict` itself, named
/// `dict_name`) or v1912's `defaults`, and the lines `printCoeffs on` prints (none if off).
#[allow(clippy::type_complexity)]
fn read_coeffs(
    dict: &Dict,
    dict_name: &str,
    model: &str,
    defaults: &[(&'static str, Coef)],
) -> FoamResult<(Vec<(&'static str, f64)>, Vec<String>)> {
    let print_coeffs = dict.switch_or("printCoeffs", false)?;
    let coeff_name = format!("{model}Coeffs");
    let (coeff_dict, dict_name) = match dict.opt_dict(&coeff_name)? {
        Some(d) => (d, coeff_name.as_str()),
        None => (dict, dict_name),
    };
    let mut coeffs = Vec::new();
    let mut printed = coeff_dict.clone();
    for (k, default) in defaults {
        let (v, item) = match default {
            Coef::Num(x) => (coeff_dict.scalar_or(k, *x)?, Item::Scalar(*x)),
            Coef::Switch(b) => {
                let v = coeff_dict.switch_or(k, *b)?;
                if v {
                    let p = coeff_dict.get(k).map(|e| e.pos.clone()).unwrap_or_default();
                    return Err(FoamError::at(
                        &p,
                        format!("{k} on: not supported yet (accepted: {k} off)"),
                    ));
                }
                (0.0, Item::Word(b.to_string()))
            }
        };
        if !coeff_dict.contains(k) {
            printed.entries.push(Entry {
                key: foam::Key::Word((*k).to_string()),
                value: Value::Stream(vec![item]),
                pos: coeff_dict.pos.clone(),
            });
        }
        coeffs.push((*k, v));
    }
    let mut lines = Vec::new();
    if print_coeffs {
        let mut s = String::new();
        push_dict(dict_name, &printed, 0, &mut s);
        lines.extend(s.lines().map(str::to_string));
    }
    Ok((coeffs, lines))
}

/// Refuses a coefficient `name` of `model` (if it has one) that is not positive.
fn positive(
    dict: &Dict,
    model: &str,
    coeffs: &[(&'static str, f64)],
    name: &str,
    why: &str,
) -> FoamResult<()> {
    let Some((_, v)) = coeffs.iter().find(|(k, _)| *k == name) else {
        return Ok(());
    };
    if *v > 0.0 {
        return Ok(());
    }
    let d = dict
        .opt_dict(&format!("{model}Coeffs"))
        .ok()
        .flatten()
        .unwrap_or(dict);
    let p = d.get(name).map(|e| e.pos.clone()).unwrap_or_default();
    Err(FoamError::at(
        &p,
        format!("{name} {v}: must be positive ({why})"),
    ))
}

/// A lower bound `kMin`/`epsilonMin`/`omegaMin` (SMALL by default; negative refused).
fn lower_bound(dict: &Dict, k: &str) -> FoamResult<f64> {
    let v = dict.scalar_or(k, SMALL)?;
    if v < 0.0 {
        let p = dict.get(k).map(|e| e.pos.clone()).unwrap_or_default();
        return Err(FoamError::at(&p, format!("{k} {v}: must be >= 0")));
    }
    Ok(v)
}

/// A dictionary as v1912's `Info << name << dict` prints it: the name, then the entries between
/// braces, keywords padded to 16 columns, numbers at the log precision (writePrecision).
pub fn push_dict(name: &str, d: &Dict, indent: usize, out: &mut String) {
    let pad = " ".repeat(indent);
    out.push_str(&format!("{pad}{name}\n{pad}{{\n"));
    for e in &d.entries {
        let key = e.key.as_str();
        match &e.value {
            Value::Dict(sub) => push_dict(key, sub, indent + 4, out),
            Value::Stream(items) => {
                out.push_str(&pad);
                out.push_str("    ");
                out.push_str(key);
                if !items.is_empty() {
                    out.push_str(&" ".repeat(16usize.saturating_sub(key.len()).max(1)));
                    let words: Vec<String> = items.iter().map(item_text).collect();
                    out.push_str(&words.join(" "));
                }
                out.push_str(";\n");
            }
        }
    }
    out.push_str(&format!("{pad}}}\n"));
}

/// One token as v1912 prints it.
fn item_text(it: &Item) -> String {
    match it {
        Item::Word(w) => w.clone(),
        Item::Label(i) => i.to_string(),
        Item::Scalar(x) => {
            let mut s = String::new();
            fmt_scalar(*x, crate::linalg::log_precision(), &mut s);
            s
        }
        other => other
            .as_f64()
            .map(|x| {
                let mut s = String::new();
                fmt_scalar(x, crate::linalg::log_precision(), &mut s);
                s
            })
            .unwrap_or_else(|| format!("{other:?}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(name: &str, body: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("coarsefoam-turbset-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("constant")).ok();
        std::fs::write(dir.join("constant/turbulenceProperties"), body).ok();
        dir
    }

    fn err(d: &Path) -> String {
        read(d, None)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    }

    #[test]
    fn kepsilon_defaults_and_print_as_v1912() {
        let d = case(
            "ke",
            "simulationType RAS;\nRAS\n{\n    RASModel kEpsilon;\n    turbulence on;\n    \
             printCoeffs on;\n}\n",
        );
        let Ok(Simulation::Ras(s)) = read(&d, None) else {
            panic!("{}", err(&d))
        };
        assert_eq!(s.model, RasModel::KEpsilon);
        assert_eq!(s.coeff("Cmu"), 0.09);
        assert_eq!(s.coeff("sigmaEps"), 1.3);
        assert_eq!(s.k_min, SMALL);
        // v1912's pimpleFoam pitzDaily log, line for line.
        let want = "Selecting turbulence model type RAS\nSelecting RAS turbulence model kEpsilon\n\
                    RAS\n{\n    RASModel        kEpsilon;\n    turbulence      on;\n    \
                    printCoeffs     on;\n    Cmu             0.09;\n    C1              1.44;\n    \
                    C2              1.92;\n    C3              0;\n    sigmak          1;\n    \
                    sigmaEps        1.3;\n}";
        assert_eq!(s.banner.join("\n"), want);
    }

    #[test]
    fn coeffs_dictionary_overrides() {
        let d = case(
            "coeffs",
            "simulationType RAS;\nRAS { RASModel kEpsilon; turbulence on; printCoeffs on;\n\
             kEpsilonCoeffs { C2 1.9; } }\n",
        );
        let Ok(Simulation::Ras(s)) = read(&d, None) else {
            panic!("{}", err(&d))
        };
        assert_eq!(s.coeff("C2"), 1.9);
        assert_eq!(s.coeff("C1"), 1.44);
        assert_eq!(s.banner[2], "kEpsilonCoeffs");
        assert_eq!(s.banner[4], "    C2              1.9;");
    }

    #[test]
    fn bad_input_is_refused_with_the_accepted_names() {
        let d = case(
            "unknown",
            "simulationType RAS;\nRAS { RASModel kEpsilonn; turbulence on; }\n",
        );
        let e = err(&d);
        assert!(
            e.contains("kEpsilonn") && e.contains("accepts: kEpsilon"),
            "{e}"
        );
        let d = case(
            "sst",
            "simulationType RAS;\nRAS { RASModel LaunderSharmaKE; turbulence on; }\n",
        );
        assert!(err(&d).contains("does not solve yet"), "{}", err(&d));
        let d = case(
            "cmu",
            "simulationType RAS;\nRAS { RASModel kEpsilon; turbulence on; \
             kEpsilonCoeffs { Cmu -0.09; } }\n",
        );
        let e = err(&d);
        assert!(e.contains("Cmu") && e.contains("positive"), "{e}");
        let d = case("les", "simulationType LES;\n");
        assert!(err(&d).contains("LES"), "{}", err(&d));
        let d = case(
            "lam",
            "simulationType laminar;\nlaminar { laminarModel Stokes; }\n",
        );
        assert!(matches!(read(&d, None), Ok(Simulation::Laminar)));
        let d = case(
            "max",
            "simulationType laminar;\nlaminar { laminarModel Maxwell; }\n",
        );
        assert!(err(&d).contains("Maxwell"), "{}", err(&d));
    }
}
