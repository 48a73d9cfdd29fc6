//! CoarseMP-PIC's coarse graining: the particle-centroid (PCM) fields of the cloud are smoothed by a
//! diffusion equation in pseudo time before the carrier sees them, so that a particle larger than a CFD
//! cell no longer gives a cell volume fraction above 1 (the seed paper, after Sun & Xiao 2015; see
//! `reference/coarse-graining.md`).
//!
//! [`DiffusionSmoother`] solves d(phi)/d(tau) = laplacian(phi) from tau = 0 (the PCM field) to
//! tau = T = b^2/4, b the kernel bandwidth (m), in N backward-Euler steps with zero-flux boundaries. In
//! an unbounded uniform medium this convolves the PCM field with exp(-|x|^2/b^2) (normalised): b is set
//! by the particle size, not by the cell size.

mod classes;
mod diffusion;
mod explicit;

pub use classes::{BINS_PER_OCTAVE, ClassSmoother, bin_of, class_bandwidth};
pub use diffusion::{
    DiffusionSmoother, EXPLICIT_MAX_SUBSTEPS, IMPLICIT_PEAK_TOLERANCE, SmoothingError,
    implicit_peak_ratio, implicit_steps_for_peak,
};
pub use explicit::{LIVE_FRACTION, LOCAL_LIMIT};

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
/// | `diffusionBandWidth` | 3 d_max | kernel bandwidth b (m): the smoothed field is the PCM field convolved with exp(-r^2/b^2) |
/// | `diffusionSteps` | automatic | N backward-Euler pseudo-time steps to T = b^2/4 (SediFoam's scheme); without it, explicit sub-steps up to b = 40 dx (see [`DiffusionSmoother::automatic`]), else the implicit steps whose kernel peak is within 5 % of the Gaussian's (38) |
/// | `smoothSources` | true | smooth the cloud's momentum source (UTrans, UCoeff per unit volume) too |
///
/// ```text
/// coarseGraining
/// {
///     method              diffusion;
///     diffusionBandWidth  0.042;
///     smoothSources       true;
/// }
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct CoarseGrainingSettings {
    /// `method`.
    pub method: Method,
    /// `diffusionBandWidth` (m), if given.
    pub bandwidth: Option<f64>,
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
            steps: None,
            smooth_sources: true,
        }
    }
}

/// The bandwidth, in largest particle diameters, when `diffusionBandWidth` is not given: at b = 3 d a
/// 14 mm bead in 10 mm cells sees alpha_c ~ 0.995 (reference/coarse-graining.md).
pub const DEFAULT_BANDWIDTH_DIAMETERS: f64 = 3.0;

impl CoarseGrainingSettings {
    /// Reads the optional `coarseGraining` sub-dictionary of the cloud dictionary `cloud`.
    pub fn read(cloud: &Dict) -> FoamResult<Self> {
        let Some(d) = cloud.opt_dict("coarseGraining")? else {
            return Ok(Self::default());
        };
        let at = |key: &str| d.get(key).map_or_else(|| d.pos.clone(), |e| e.pos.clone());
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
            steps,
            smooth_sources: d.switch_or("smoothSources", true)?,
        })
    }

    /// The bandwidth to use (m) for particles up to `d_max` (m) across.
    pub fn bandwidth_for(&self, d_max: f64) -> f64 {
        self.bandwidth
            .unwrap_or(DEFAULT_BANDWIDTH_DIAMETERS * d_max)
    }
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
        ] {
            let e = read(text).unwrap_err().to_string();
            assert!(e.contains(key) && e.contains(":3:"), "{e}");
        }
    }
}
