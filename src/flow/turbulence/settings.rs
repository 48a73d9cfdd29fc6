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

use crate::constants::SMALL;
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
pub const ACCEPTED_RAS: &[&str] = &["kEpsilon", "kOmegaSST"];

/// A RAS model coarsefoam solves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RasModel {
    /// The standard k-epsilon model (Launder and Spalding), v1912's `kEpsilon`.
    KEpsilon,
    /// Menter's k-omega SST, v1912's `kOmegaSST`.
    KOmegaSst,
}

/// A coefficient's default as v1912 adds it to the dictionary.
#[derive(Clone, Copy, Debug)]
enum Coef {
    /// A number.
    Num(f64),
    /// A switch (`F3`, `decayControl`), printed `false`/`true`.
    Switch(bool),
}

impl RasModel {
    /// OpenFOAM's type name.
    pub fn name(self) -> &'static str {
        match self {
            RasModel::KEpsilon => "kEpsilon",
            RasModel::KOmegaSst => "kOmegaSST",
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

/// What `simulationType` selects.
#[derive(Clone, Debug)]
pub enum Simulation {
    /// Laminar (Stokes).
    Laminar,
    /// A RAS model.
    Ras(RasSettings),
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
        "LES" => Err(FoamError::at(
            pos,
            "simulationType LES: not supported yet; coarsefoam accepts laminar and RAS (RASModel \
             kEpsilon)",
        )),
        other => Err(FoamError::at(
            pos,
            format!("simulationType '{other}': accepted: laminar, RAS (LES is not supported yet)"),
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
    let print_coeffs = ras.switch_or("printCoeffs", false)?;
    let coeff_name = format!("{}Coeffs", model.name());
    let (coeff_dict, dict_name) = match ras.opt_dict(&coeff_name)? {
        Some(d) => (d, coeff_name.as_str()),
        None => (ras, "RAS"),
    };
    let mut coeffs = Vec::new();
    let mut printed = coeff_dict.clone();
    for (k, default) in model.defaults() {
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
    if let Some((_, cmu)) = coeffs.iter().find(|(k, _)| *k == "Cmu")
        && *cmu <= 0.0
    {
        let p = coeff_dict
            .get("Cmu")
            .map(|e| e.pos.clone())
            .unwrap_or_default();
        return Err(FoamError::at(
            &p,
            format!("Cmu {cmu}: must be positive (nut = Cmu k^2/epsilon)"),
        ));
    }
    let bound = |k: &str| -> FoamResult<f64> {
        let v = ras.scalar_or(k, SMALL)?;
        if v < 0.0 {
            let p = ras.get(k).map(|e| e.pos.clone()).unwrap_or_default();
            return Err(FoamError::at(&p, format!("{k} {v}: must be >= 0")));
        }
        Ok(v)
    };
    let mut banner = vec![
        "Selecting turbulence model type RAS".to_string(),
        format!("Selecting RAS turbulence model {}", model.name()),
    ];
    if model == RasModel::KOmegaSst {
        banner.push("Selecting patchDistMethod meshWave".into());
    }
    if print_coeffs {
        let mut s = String::new();
        push_dict(dict_name, &printed, 0, &mut s);
        banner.extend(s.lines().map(str::to_string));
    }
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
            "simulationType RAS;\nRAS { RASModel realizableKE; turbulence on; }\n",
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
