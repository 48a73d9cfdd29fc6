//! `system/fvSchemes`: discretisation schemes looked up by OpenFOAM's term keys (`ddt(U)`,
//! `div(phi,U)`, `laplacian(nu,U)`, `grad(p)`, `interpolate(HbyA)`), with each section's `default`.

use std::path::{Path, PathBuf};

use crate::foam::Pos;
use crate::foam::{self, Dict, FoamError, FoamResult, Item};

/// Time-derivative schemes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DdtScheme {
    /// First-order implicit.
    Euler,
    /// Second-order implicit on three time levels.
    Backward,
    /// ESI's Crank-Nicolson with off-centring coefficient `psi` in [0, 1] (`CrankNicolson 0.9`:
    /// 1 is centred, 0 is Euler); it carries the previous step's time derivative (`ddt0(U)`).
    CrankNicolson(f64),
}

/// Face interpolation schemes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Interp {
    /// Distance-weighted linear.
    Linear,
    /// Upwind on the sign of a flux (convection terms only).
    Upwind,
    /// TVD blend of linear and upwind, limiter `min(2r/k, 1)` clipped at 0 (convection only).
    LimitedLinear(f64),
    /// TVD blend with van Leer's limiter `(r + |r|)/(1 + |r|)` (convection only).
    VanLeer,
    /// Upwind weights plus the explicit correction `(C_f - C_upwind) · grad` (convection only).
    LinearUpwind,
    /// 3/4 linear + 1/4 linearUpwind (convection only).
    Lust,
    /// limitedLinear with the gradient ratio taken along the direction of the steepest change of a
    /// vector field (`limitedLinearV k`; convection of vectors only).
    LimitedLinearV(f64),
    /// linearUpwind with the correction clipped per face to the linear face value's direction
    /// and size (`linearUpwindV`; convection of vectors only).
    LinearUpwindV,
}

/// Surface-normal gradient schemes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SnGrad {
    /// Non-orthogonal delta with the explicit correction.
    Corrected,
    /// Non-orthogonal delta without the correction.
    Uncorrected,
    /// `1/|d|`, no correction.
    Orthogonal,
    /// The corrected scheme with the correction limited by coefficient `c` in [0, 1] (laplacian
    /// schemes only): at most `c/(1-c)` times the orthogonal part.
    Limited(f64),
}

/// A `Gauss <interpolation> <snGrad>` laplacian scheme.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaplacianScheme {
    /// Interpolation of the diffusivity.
    pub gamma: Interp,
    /// The normal-gradient scheme.
    pub sn_grad: SnGrad,
    /// The gradient scheme of the non-orthogonal correction (`grad(<field>)` in gradSchemes; set
    /// by the solver, Gauss linear from [`FvSchemes::laplacian`]).
    pub grad: GradScheme,
}

/// Gradient schemes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GradScheme {
    /// Gauss theorem with linear face values.
    GaussLinear,
    /// Least squares over the face neighbours (weights `|S_f|/|d|^2` and the linear weights).
    LeastSquares,
    /// A base scheme (`Gauss linear` or `leastSquares`) whose face extrapolation is limited to the
    /// neighbour values' range, widened by `1/k - 1` times it (`k` in [0, 1], 1 the strictest).
    CellLimited {
        /// leastSquares base (else Gauss linear).
        least_squares: bool,
        /// The limiter coefficient.
        k: f64,
    },
}

/// The fvSchemes dictionary.
#[derive(Clone, Debug)]
pub struct FvSchemes {
    /// The file's body.
    pub dict: Dict,
    /// The file read.
    pub path: PathBuf,
}

fn words(items: &[Item]) -> Vec<String> {
    items
        .iter()
        .map(|i| match i {
            Item::Word(w) => w.clone(),
            Item::Label(l) => l.to_string(),
            Item::Scalar(s) => s.to_string(),
            other => other.kind().to_string(),
        })
        .collect()
}

impl FvSchemes {
    /// Reads `system/fvSchemes`.
    pub fn read(case: &Path) -> FoamResult<FvSchemes> {
        let path = case.join("system/fvSchemes");
        let f = foam::read_file(&path)?;
        Ok(FvSchemes { dict: f.body, path })
    }

    /// From a parsed dictionary (tests).
    pub fn from_dict(dict: Dict) -> FvSchemes {
        FvSchemes {
            dict,
            path: PathBuf::from("system/fvSchemes"),
        }
    }

    /// The scheme words for `key` in `section`, falling back to the section's `default` unless it is
    /// `none` (OpenFOAM's rule); an error names the key OpenFOAM would look up.
    pub fn lookup(&self, section: &str, key: &str) -> FoamResult<(Vec<String>, Pos)> {
        let sec = self.dict.opt_dict(section)?.ok_or_else(|| {
            FoamError::file(
                &self.path,
                format!("no '{section}' dictionary (needed for '{key}')"),
            )
        })?;
        if let Some(e) = sec.get(key) {
            return Ok((words(e.stream()?), e.pos.clone()));
        }
        if let Some(e) = sec.get_exact("default") {
            let w = words(e.stream()?);
            if w.first().map(String::as_str) != Some("none") {
                return Ok((w, e.pos.clone()));
            }
        }
        Err(FoamError::at(
            &sec.pos,
            format!(
                "keyword '{key}' is undefined in '{section}' and there is no default; the solver \
                 needs an entry '{key}' in {}/{section}",
                self.path.display()
            ),
        ))
    }

    fn unsupported(pos: &Pos, key: &str, got: &[String], accepted: &str) -> FoamError {
        FoamError::at(
            pos,
            format!(
                "'{key}': unsupported scheme '{}'; supported: {accepted}",
                got.join(" ")
            ),
        )
    }

    /// The ddt scheme for `key` (e.g. `ddt(U)`).
    pub fn ddt(&self, key: &str) -> FoamResult<DdtScheme> {
        let (w, pos) = self.lookup("ddtSchemes", key)?;
        match w.iter().map(String::as_str).collect::<Vec<_>>()[..] {
            ["Euler"] => Ok(DdtScheme::Euler),
            ["backward"] => Ok(DdtScheme::Backward),
            ["CrankNicolson", k] => match k.parse::<f64>() {
                Ok(k) if (0.0..=1.0).contains(&k) => Ok(DdtScheme::CrankNicolson(k)),
                _ => Err(FoamError::at(
                    &pos,
                    format!(
                        "'{key}': CrankNicolson's off-centring coefficient must be a number in \
                         [0, 1] (e.g. CrankNicolson 0.9), got '{k}' (a ramp Function1 dictionary \
                         is not supported)"
                    ),
                )),
            },
            _ => Err(Self::unsupported(
                &pos,
                key,
                &w,
                "Euler, backward, CrankNicolson <psi in [0, 1]>",
            )),
        }
    }

    /// The convection scheme for `key` (e.g. `div(phi,U)`): `Gauss linear` or `Gauss upwind`.
    pub fn div(&self, key: &str) -> FoamResult<Interp> {
        let (w, pos) = self.lookup("divSchemes", key)?;
        match w.iter().map(String::as_str).collect::<Vec<_>>()[..] {
            ["Gauss", "linear"] => Ok(Interp::Linear),
            ["Gauss", "upwind"] => Ok(Interp::Upwind),
            ["Gauss", "vanLeer"] => Ok(Interp::VanLeer),
            ["Gauss", s @ ("linearUpwind" | "LUST" | "linearUpwindV"), g] => {
                // The gradient named is looked up in gradSchemes.
                self.grad(g)?;
                Ok(match s {
                    "LUST" => Interp::Lust,
                    "linearUpwindV" => Interp::LinearUpwindV,
                    _ => Interp::LinearUpwind,
                })
            }
            ["Gauss", s @ ("limitedLinear" | "limitedLinearV"), k] => match k.parse::<f64>() {
                Ok(k) if (0.0..=1.0).contains(&k) => Ok(if s == "limitedLinearV" {
                    Interp::LimitedLinearV(k)
                } else {
                    Interp::LimitedLinear(k)
                }),
                _ => Err(FoamError::at(
                    &pos,
                    format!(
                        "'{key}': limitedLinear's coefficient must be a number in [0, 1], got '{k}'"
                    ),
                )),
            },
            _ => Err(Self::unsupported(
                &pos,
                key,
                &w,
                "Gauss linear, Gauss upwind, Gauss limitedLinear <k in [0,1]>, Gauss \
                 limitedLinearV <k in [0,1]>, Gauss vanLeer, Gauss linearUpwind <grad key>, \
                 Gauss linearUpwindV <grad key>, Gauss LUST <grad key>",
            )),
        }
    }

    /// The gradient scheme the convection scheme of `key` uses on field `field`: the one named
    /// by linearUpwind/LUST, `grad(field)` for the vector-limited schemes, `grad(magSqr(field))`
    /// for the magSqr-limited ones, Gauss linear (unused) for the others.
    pub fn div_grad(&self, key: &str, field: &str) -> FoamResult<GradScheme> {
        let (w, _) = self.lookup("divSchemes", key)?;
        match self.div(key)? {
            Interp::LinearUpwind | Interp::LinearUpwindV | Interp::Lust => self.grad(&w[2]),
            Interp::LimitedLinearV(_) => self.grad(&format!("grad({field})")),
            Interp::LimitedLinear(_) | Interp::VanLeer => {
                self.grad(&format!("grad(magSqr({field}))"))
            }
            Interp::Linear | Interp::Upwind => Ok(GradScheme::GaussLinear),
        }
    }

    /// The laplacian scheme for `key` (e.g. `laplacian(nu,U)`).
    pub fn laplacian(&self, key: &str) -> FoamResult<LaplacianScheme> {
        let (w, pos) = self.lookup("laplacianSchemes", key)?;
        let sn = match w.iter().map(String::as_str).collect::<Vec<_>>()[..] {
            ["Gauss", "linear", "limited", "corrected", c] | ["Gauss", "linear", "limited", c] => {
                match c.parse::<f64>() {
                    Ok(c) if (0.0..=1.0).contains(&c) => SnGrad::Limited(c),
                    _ => {
                        return Err(FoamError::at(
                            &pos,
                            format!(
                                "'{key}': the limited coefficient must be a number in [0, 1], \
                                 got '{c}'"
                            ),
                        ));
                    }
                }
            }
            ["Gauss", "linear", "corrected"] => SnGrad::Corrected,
            ["Gauss", "linear", "uncorrected"] => SnGrad::Uncorrected,
            ["Gauss", "linear", "orthogonal"] => SnGrad::Orthogonal,
            _ => {
                return Err(Self::unsupported(
                    &pos,
                    key,
                    &w,
                    "Gauss linear corrected, Gauss linear uncorrected, Gauss linear orthogonal, \
                     Gauss linear limited corrected <c>, Gauss linear limited <c>",
                ));
            }
        };
        Ok(LaplacianScheme {
            gamma: Interp::Linear,
            sn_grad: sn,
            grad: GradScheme::GaussLinear,
        })
    }

    /// The gradient scheme for `key` (e.g. `grad(p)`).
    pub fn grad(&self, key: &str) -> FoamResult<GradScheme> {
        let (w, pos) = self.lookup("gradSchemes", key)?;
        let words: Vec<&str> = w.iter().map(String::as_str).collect();
        let base = |b: &[&str]| match b {
            ["Gauss", "linear"] => Some(false),
            ["leastSquares"] => Some(true),
            _ => None,
        };
        let accepted = "Gauss linear, leastSquares, cellLimited Gauss linear <k>, cellLimited \
                        leastSquares <k>";
        match words[..] {
            ["Gauss", "linear"] => Ok(GradScheme::GaussLinear),
            ["leastSquares"] => Ok(GradScheme::LeastSquares),
            ["cellLimited", ref rest @ .., k] if base(rest).is_some() => match k.parse::<f64>() {
                Ok(k) if k > 0.0 && k <= 1.0 => Ok(GradScheme::CellLimited {
                    least_squares: base(rest) == Some(true),
                    k,
                }),
                _ => Err(FoamError::at(
                    &pos,
                    format!(
                        "'{key}': cellLimited's coefficient must be a number in (0, 1], got '{k}'"
                    ),
                )),
            },
            _ => Err(Self::unsupported(&pos, key, &w, accepted)),
        }
    }

    /// The interpolation scheme for `key` (e.g. `interpolate(HbyA)`, `flux(HbyA)`).
    pub fn interpolation(&self, key: &str) -> FoamResult<Interp> {
        let (w, pos) = self.lookup("interpolationSchemes", key)?;
        match w.iter().map(String::as_str).collect::<Vec<_>>()[..] {
            ["linear"] => Ok(Interp::Linear),
            _ => Err(Self::unsupported(&pos, key, &w, "linear")),
        }
    }

    /// The normal-gradient scheme for `key` (e.g. `snGrad(p)`).
    pub fn sn_grad(&self, key: &str) -> FoamResult<SnGrad> {
        let (w, pos) = self.lookup("snGradSchemes", key)?;
        match w.iter().map(String::as_str).collect::<Vec<_>>()[..] {
            ["corrected"] => Ok(SnGrad::Corrected),
            ["uncorrected"] => Ok(SnGrad::Uncorrected),
            ["orthogonal"] => Ok(SnGrad::Orthogonal),
            _ => Err(Self::unsupported(
                &pos,
                key,
                &w,
                "corrected, uncorrected, orthogonal",
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn schemes(text: &str) -> FvSchemes {
        FvSchemes::from_dict(foam::parse_str(text, None).unwrap().body)
    }

    #[test]
    fn key_then_default_then_error() {
        let s = schemes(
            "ddtSchemes { default Euler; }\n\
             divSchemes { default none; div(phi,U) Gauss linear; }\n\
             laplacianSchemes { default Gauss linear corrected; }\n\
             gradSchemes { default Gauss linear; }\n",
        );
        assert_eq!(s.ddt("ddt(U)").unwrap(), DdtScheme::Euler);
        assert_eq!(s.div("div(phi,U)").unwrap(), Interp::Linear);
        assert_eq!(
            s.laplacian("laplacian(nu,U)").unwrap().sn_grad,
            SnGrad::Corrected
        );
        let e = s.div("div(phiHbyA,U)").unwrap_err().to_string();
        assert!(
            e.contains("'div(phiHbyA,U)'") && e.contains("divSchemes"),
            "{e}"
        );
        let e = s
            .interpolation("interpolate(HbyA)")
            .unwrap_err()
            .to_string();
        assert!(e.contains("interpolationSchemes"), "{e}");
    }

    #[test]
    fn new_schemes_parse_and_bad_coefficients_are_errors() {
        let s = schemes(
            "ddtSchemes { default backward; }\n\
             gradSchemes { default Gauss linear; }\n\
             divSchemes { a Gauss limitedLinear 1; b Gauss vanLeer; c Gauss linearUpwind grad(U);\n\
             d Gauss LUST grad(U); e Gauss limitedLinear 2; }\n\
             laplacianSchemes { a Gauss linear limited corrected 0.33; b Gauss linear limited 0.5;\n\
             c Gauss linear limited corrected x; }\n",
        );
        assert_eq!(s.ddt("ddt(U)").unwrap(), DdtScheme::Backward);
        assert_eq!(s.div("a").unwrap(), Interp::LimitedLinear(1.0));
        assert_eq!(s.div("b").unwrap(), Interp::VanLeer);
        assert_eq!(s.div("c").unwrap(), Interp::LinearUpwind);
        assert_eq!(s.div("d").unwrap(), Interp::Lust);
        let e = s.div("e").unwrap_err().to_string();
        assert!(
            e.contains("[0, 1]") && e.contains("'2'") && e.contains(":4:"),
            "{e}"
        );
        assert_eq!(s.laplacian("a").unwrap().sn_grad, SnGrad::Limited(0.33));
        assert_eq!(s.laplacian("b").unwrap().sn_grad, SnGrad::Limited(0.5));
        let e = s.laplacian("c").unwrap_err().to_string();
        assert!(e.contains("'x'"), "{e}");
    }

    #[test]
    fn linear_upwind_needs_its_gradient_scheme() {
        let s = schemes(
            "gradSchemes { default none; }\n\
             divSchemes { div(phi,U) Gauss linearUpwind grad(U); }\n",
        );
        let e = s.div("div(phi,U)").unwrap_err().to_string();
        assert!(e.contains("'grad(U)'") && e.contains("gradSchemes"), "{e}");
    }

    #[test]
    fn unsupported_scheme_lists_the_supported() {
        let s = schemes("divSchemes { div(phi,U) Gauss QUICK; }\n");
        let e = s.div("div(phi,U)").unwrap_err().to_string();
        assert!(e.contains("QUICK") && e.contains("Gauss upwind"), "{e}");
        assert!(e.contains(":1:"), "{e}");
    }
}
