//! CoarseMP-PIC's coarse graining: the particle-centroid (PCM) fields of the cloud are smoothed by a
//! diffusion equation in pseudo time before the carrier sees them, so that a particle larger than a CFD
//! cell no longer gives a cell volume fraction above 1 (the seed paper, after Sun & Xiao 2015; see
//! `reference/coarse-graining.md`).
//!
//! [`DiffusionSmoother`] solves d(phi)/d(tau) = laplacian(phi) from tau = 0 (the PCM field) to
//! tau = T = b^2/4, b the kernel bandwidth (m), with zero-flux boundaries: by explicit sub-steps,
//! by the Chebyshev expansion of the exact solution (chebyshev.rs) or by N backward-Euler steps. In
//! an unbounded uniform medium this convolves the PCM field with exp(-|x|^2/b^2) (normalised): b is set
//! by the particle size, not by the cell size.

mod chebyshev;
mod classes;
mod diffusion;
mod explicit;
mod sizes;

pub use classes::{BINS_PER_OCTAVE, ClassFields, ClassSmoother, PCM_BIN, bin_of, class_bandwidth};
pub use diffusion::{
    DiffusionSmoother, EXPLICIT_MAX_SUBSTEPS, IMPLICIT_PEAK_TOLERANCE, SmoothingError,
    implicit_peak_ratio, implicit_steps_for_peak,
};
pub use explicit::{LIVE_FRACTION, LOCAL_LIMIT};
pub use sizes::{SizeRule, SizeSmoother, own_cell_fraction};

use crate::foam::{Dict, FoamError, FoamResult};

/// Whether to coarse-grain, from the cloud dictionary's optional `coarseGraining` entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Method {
    /// No `method`: smooth where the scene finds particles as large as the smallest cell.
    #[default]
    Auto,
    /// `method none;`: never smooth.
    None,
    /// `method diffusion;`: always smooth.
    Diffusion,
}

/// The `coarseGraining` dictionary of `constant/<cloud>Properties`. MPPICFoam ignores the entry, so
/// a case keeps running in both codes. Keywords (all optional; SediFoam's names):
///
/// | keyword | default | meaning |
/// |---|---|---|
/// | `method` | automatic | `none` or `diffusion`; without it, smoothing runs when d_max >= the smallest cell size |
/// | `bandWidthDiameters` | 3 | each particle's kernel bandwidth b(d) = this x d (> 0); particles with b(d) below the smallest cell stay PCM unless `method diffusion` |
/// | `diffusionBandWidth` | none | one bandwidth b (m) for every particle size instead (not with `bandWidthDiameters`): the smoothed field is the PCM field convolved with exp(-r^2/b^2) |
/// | `diffusionSteps` | automatic | N backward-Euler pseudo-time steps to T = b^2/4 (SediFoam's scheme); without it, explicit sub-steps up to 500 of them (b about 13 dx, see [`DiffusionSmoother::automatic`]), else exp(-T A) by its Chebyshev expansion (the limit of the explicit sub-steps) |
/// | `smoothSources` | true | smooth the cloud's momentum source (UTrans, UCoeff per unit volume) too |
/// | `classSmoothing` | onePass | `onePass`: every size class in one explicit pass (semigroup); `eachClass`: each class on its own (the cost one pass saves; for comparisons) |
///
/// Any other keyword is refused. A bandwidth below the smallest cell is warned, with the kernel it
/// gives on the mesh.
///
/// ```text
/// coarseGraining
/// {
///     method              diffusion;
///     bandWidthDiameters  3;
///     smoothSources       true;
/// }
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct CoarseGrainingSettings {
    /// `method`.
    pub method: Method,
    /// `diffusionBandWidth` (m), if given.
    pub bandwidth: Option<f64>,
    /// `bandWidthDiameters`: b(d) = this x d when no `diffusionBandWidth` is given.
    pub bandwidth_diameters: f64,
    /// `classSmoothing`.
    pub class_pass: ClassPass,
    /// `diffusionSteps`, if given.
    pub steps: Option<usize>,
    /// `smoothSources`: the momentum source is spread as the volume is (Sun & Xiao smooth it too), so a
    /// particle larger than a cell does not push the fluid of one cell alone.
    pub smooth_sources: bool,
}

impl Default for CoarseGrainingSettings {
    fn default() -> Self {
        CoarseGrainingSettings {
            method: Method::Auto,
            bandwidth: None,
            bandwidth_diameters: DEFAULT_BANDWIDTH_DIAMETERS,
            class_pass: ClassPass::OnePass,
            steps: None,
            smooth_sources: true,
        }
    }
}

/// How the explicit scheme smooths the size classes (`classSmoothing`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ClassPass {
    /// Every class in one pass, the cost of the largest bandwidth alone.
    #[default]
    OnePass,
    /// Each class on its own.
    EachClass,
}

/// The keywords of the `coarseGraining` dictionary.
pub const KEYWORDS: &[&str] = &[
    "method",
    "bandWidthDiameters",
    "diffusionBandWidth",
    "diffusionSteps",
    "smoothSources",
    "classSmoothing",
];

/// The bandwidth, in particle diameters, when neither `bandWidthDiameters` nor `diffusionBandWidth` is
/// given: at b = 3 d a 14 mm bead in 10 mm cells sees alpha_c ~ 0.995 (reference/coarse-graining.md).
pub const DEFAULT_BANDWIDTH_DIAMETERS: f64 = 3.0;

impl CoarseGrainingSettings {
    /// Reads the optional `coarseGraining` sub-dictionary of the cloud dictionary `cloud`.
    pub fn read(cloud: &Dict) -> FoamResult<Self> {
        let Some(d) = cloud.opt_dict("coarseGraining")? else {
            return Ok(Self::default());
        };
        let at = |key: &str| d.get(key).map_or_else(|| d.pos.clone(), |e| e.pos.clone());
        if let Some(e) = d
            .entries
            .iter()
            .find(|e| !KEYWORDS.contains(&e.key.as_str()))
        {
            return Err(FoamError::at(
                &e.pos,
                format!(
                    "coarseGraining: unknown keyword '{}'; accepted: {}",
                    e.key.as_str(),
                    KEYWORDS.join(" ")
                ),
            ));
        }
        let method = match d.get("method") {
            None => Method::Auto,
            Some(_) => match d.word("method")? {
                "none" => Method::None,
                "diffusion" => Method::Diffusion,
                w => {
                    return Err(FoamError::at(
                        &at("method"),
                        format!("coarseGraining.method '{w}': accepted: none diffusion"),
                    ));
                }
            },
        };
        let bandwidth = match d.get("diffusionBandWidth") {
            None => None,
            Some(_) => {
                let b = d.scalar("diffusionBandWidth")?;
                if !(b.is_finite() && b > 0.0) {
                    return Err(FoamError::at(
                        &at("diffusionBandWidth"),
                        format!(
                            "coarseGraining.diffusionBandWidth {b}: a length above 0 (m) is accepted"
                        ),
                    ));
                }
                Some(b)
            }
        };
        let bandwidth_diameters = match d.get("bandWidthDiameters") {
            None => DEFAULT_BANDWIDTH_DIAMETERS,
            Some(_) => {
                let c = d.scalar("bandWidthDiameters")?;
                if !(c.is_finite() && c > 0.0) {
                    return Err(FoamError::at(
                        &at("bandWidthDiameters"),
                        format!(
                            "coarseGraining.bandWidthDiameters {c}: a number above 0 (the kernel \
                             bandwidth in particle diameters, e.g. 3) is accepted"
                        ),
                    ));
                }
                if bandwidth.is_some() {
                    return Err(FoamError::at(
                        &at("bandWidthDiameters"),
                        "coarseGraining: bandWidthDiameters and diffusionBandWidth both given; \
                         accepted: one of them (a bandwidth per particle size, or one for all)",
                    ));
                }
                c
            }
        };
        let class_pass = match d.get("classSmoothing") {
            None => ClassPass::OnePass,
            Some(_) => match d.word("classSmoothing")? {
                "onePass" => ClassPass::OnePass,
                "eachClass" => ClassPass::EachClass,
                w => {
                    return Err(FoamError::at(
                        &at("classSmoothing"),
                        format!("coarseGraining.classSmoothing '{w}': accepted: onePass eachClass"),
                    ));
                }
            },
        };
        let steps = match d.get("diffusionSteps") {
            None => None,
            Some(_) => {
                let n = d.label("diffusionSteps")?;
                if n < 1 {
                    return Err(FoamError::at(
                        &at("diffusionSteps"),
                        format!("coarseGraining.diffusionSteps {n}: 1 or more is accepted"),
                    ));
                }
                Some(n as usize)
            }
        };
        Ok(CoarseGrainingSettings {
            method,
            bandwidth,
            bandwidth_diameters,
            class_pass,
            steps,
            smooth_sources: d.switch_or("smoothSources", true)?,
        })
    }

    /// The bandwidth (m) of particles of diameter `d` (m).
    pub fn bandwidth_for(&self, d: f64) -> f64 {
        self.bandwidth.unwrap_or(self.bandwidth_diameters * d)
    }
}

/// A box of `n` cells and size `l` (m) as an FvMesh, for the smoothing tests.
#[cfg(test)]
pub(crate) fn test_box(n: [usize; 3], l: [f64; 3]) -> crate::field::FvMesh {
    let m = crate::mesh::boxmesh::box_mesh(n, l);
    let g = crate::mesh::Geometry::new(&m);
    crate::field::FvMesh::new(&m, &g)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> FoamResult<CoarseGrainingSettings> {
        let f =
            crate::foam::parse_str(text, Some(std::path::Path::new("kinematicCloudProperties")))?;
        CoarseGrainingSettings::read(&f.body)
    }

    #[test]
    fn absent_is_automatic_with_defaults() {
        let s = read("solution { active true; }").unwrap();
        assert_eq!(s, CoarseGrainingSettings::default());
        assert_eq!(s.bandwidth_for(0.014), 3.0 * 0.014);
    }

    #[test]
    fn reads_the_keywords() {
        let s =
            read("coarseGraining { method diffusion; diffusionBandWidth 0.05; diffusionSteps 3; }")
                .unwrap();
        assert_eq!(s.method, Method::Diffusion);
        assert_eq!(s.bandwidth_for(0.014), 0.05);
        assert_eq!(s.steps, Some(3));
        assert!(s.smooth_sources);
        let s =
            read("coarseGraining { bandWidthDiameters 2.5; classSmoothing eachClass; }").unwrap();
        assert_eq!(s.bandwidth_for(0.014), 2.5 * 0.014);
        assert_eq!(s.class_pass, ClassPass::EachClass);
        assert!(
            !read("coarseGraining { smoothSources off; }")
                .unwrap()
                .smooth_sources
        );
        assert_eq!(
            read("coarseGraining { method none; }").unwrap().method,
            Method::None
        );
    }

    #[test]
    fn bad_values_name_the_keyword_and_line() {
        for (text, key) in [
            (
                "coarseGraining\n{\n    method gauss;\n}",
                "accepted: none diffusion",
            ),
            (
                "coarseGraining\n{\n    diffusionBandWidth -1;\n}",
                "diffusionBandWidth",
            ),
            (
                "coarseGraining\n{\n    diffusionSteps 0;\n}",
                "diffusionSteps",
            ),
            (
                "coarseGraining\n{\n    bandWidthDiameters 0;\n}",
                "bandWidthDiameters 0: a number above 0",
            ),
            (
                "coarseGraining\n{\n    bandWidthDiameters -2;\n}",
                "bandWidthDiameters -2",
            ),
            (
                "coarseGraining\n{\n    bandwidthDiameters 3;\n}",
                "unknown keyword 'bandwidthDiameters'; accepted: method bandWidthDiameters",
            ),
            (
                "coarseGraining\n{\n    diffusionBandWidth 0.04;\n    bandWidthDiameters 3;\n}",
                "both given",
            ),
            (
                "coarseGraining\n{\n    classSmoothing twice;\n}",
                "accepted: onePass eachClass",
            ),
        ] {
            let e = read(text).unwrap_err().to_string();
            let line = if key == "both given" { ":4:" } else { ":3:" };
            assert!(e.contains(key) && e.contains(line), "{e}");
        }
    }
}
