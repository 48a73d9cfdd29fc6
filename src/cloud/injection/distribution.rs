//! Size distributions (`sizeDistribution`), with v1912's keywords and meanings.
//!
//! | `type` | keywords (in `<type>Distribution { }`) | sample |
//! |---|---|---|
//! | `fixedValue` | `value` (m) | the value; draws no random number |
//! | `uniform` | `minValue`, `maxValue` (m) | min + u (max - min) |
//! | `normal` | `expectation`, `variance`, `minValue`, `maxValue` | mu + v erfInv(A + u (B - A)), A = erf((min - mu)/v), B = erf((max - mu)/v); v1912's `variance` is sqrt(2) sigma |
//! | `RosinRammler` | `d`, `n`, `minValue`, `maxValue` | min + d (-ln(1 - u K))^(1/n), K = 1 - exp(-((max - min)/d)^n) |
//! | `exponential` | `lambda`, `minValue`, `maxValue` | -ln(exp(-lambda min) - u (exp(-lambda min) - exp(-lambda max)))/lambda |
//! | `general` | `distribution ((x0 y0) (x1 y1) ...)` | inverse of the piecewise-linear pdf's CDF |
//!
//! ```text
//! sizeDistribution
//! {
//!     type        normal;
//!     normalDistribution
//!     {
//!         expectation 0.01; variance 0.002; minValue 0.005; maxValue 0.02;
//!     }
//! }
//! ```

use crate::foam::{Dict, FoamError, FoamResult};

use crate::cloud::random::Rand48;

/// A particle-size distribution (diameters in m).
#[derive(Clone, Debug, PartialEq)]
pub enum SizeDistribution {
    /// Always `value`.
    FixedValue(f64),
    /// Uniform in [min, max].
    Uniform {
        /// Smallest diameter (m).
        min: f64,
        /// Largest diameter (m).
        max: f64,
    },
    /// Truncated normal, v1912 parameterisation.
    Normal {
        /// `expectation` (m).
        mu: f64,
        /// `variance` as v1912 uses it: sqrt(2) times the standard deviation (m).
        v: f64,
        /// Smallest diameter (m).
        min: f64,
        /// Largest diameter (m).
        max: f64,
    },
    /// Truncated Rosin-Rammler (v1912 keys `d`, `n`).
    RosinRammler {
        /// Scale `d` (m).
        d: f64,
        /// Shape `n`.
        n: f64,
        /// Smallest diameter (m).
        min: f64,
        /// Largest diameter (m).
        max: f64,
    },
    /// Truncated exponential.
    Exponential {
        /// Rate `lambda` (1/m).
        lambda: f64,
        /// Smallest diameter (m).
        min: f64,
        /// Largest diameter (m).
        max: f64,
    },
    /// Piecewise-linear pdf through the given points.
    General {
        /// Abscissae (m), increasing.
        x: Vec<f64>,
        /// Pdf values (any scale), normalised internally.
        y: Vec<f64>,
        /// Cumulative integral at each abscissa, normalised to end at 1.
        cdf: Vec<f64>,
    },
}

/// The distribution types accepted.
pub const ACCEPTED: &str = "fixedValue uniform normal RosinRammler exponential general";

fn positive(d: &Dict, key: &str) -> FoamResult<f64> {
    let v = d.scalar(key)?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        let pos = d.get(key).map(|e| e.pos.clone()).unwrap_or_default();
        Err(FoamError::at(
            &pos,
            format!("keyword '{key}' must be a positive number, found {v}"),
        ))
    }
}

fn range(d: &Dict) -> FoamResult<(f64, f64)> {
    let min = d.scalar("minValue")?;
    let max = d.scalar("maxValue")?;
    if !(min >= 0.0 && max > min && max.is_finite()) {
        return Err(FoamError::at(
            &d.pos,
            format!("need 0 <= minValue < maxValue, found minValue {min}, maxValue {max}"),
        ));
    }
    Ok((min, max))
}

/// Winitzki's approximation of the inverse error function (a = 0.147), as v1912 uses it.
pub fn erf_inv(y: f64) -> f64 {
    let a = 0.147;
    let k = 2.0 / (std::f64::consts::PI * a) + 0.5 * (1.0 - y * y).ln();
    let h = ((k * k - (1.0 - y * y).ln() / a).sqrt() - k).sqrt();
    if y < 0.0 { -h } else { h }
}

impl SizeDistribution {
    /// Reads a `sizeDistribution { type T; TDistribution { ... } }` dictionary.
    pub fn from_dict(d: &Dict) -> FoamResult<SizeDistribution> {
        let ty = d.word("type")?;
        let coeffs_name = format!("{ty}Distribution");
        let c = match d.opt_dict(&coeffs_name)? {
            Some(c) => c,
            None if ACCEPTED.split(' ').any(|a| a == ty) => {
                return Err(FoamError::at(
                    &d.pos,
                    format!(
                        "sizeDistribution of type '{ty}' needs a sub-dictionary '{coeffs_name}'"
                    ),
                ));
            }
            None => d,
        };
        let out = match ty {
            "fixedValue" => SizeDistribution::FixedValue(positive(c, "value")?),
            "uniform" => {
                let (min, max) = range(c)?;
                SizeDistribution::Uniform { min, max }
            }
            "normal" => {
                let (min, max) = range(c)?;
                SizeDistribution::Normal {
                    mu: c.scalar("expectation")?,
                    v: positive(c, "variance")?,
                    min,
                    max,
                }
            }
            "RosinRammler" => {
                let (min, max) = range(c)?;
                SizeDistribution::RosinRammler {
                    d: positive(c, "d")?,
                    n: positive(c, "n")?,
                    min,
                    max,
                }
            }
            "exponential" => {
                let (min, max) = range(c)?;
                SizeDistribution::Exponential {
                    lambda: positive(c, "lambda")?,
                    min,
                    max,
                }
            }
            "general" => {
                let e = c.require("distribution")?;
                let pts = e
                    .stream()?
                    .first()
                    .and_then(|i| i.as_list())
                    .and_then(|l| l.to_tuples(2))
                    .ok_or_else(|| {
                        FoamError::at(
                            &e.pos,
                            "keyword 'distribution' must be a list of (x y) pairs",
                        )
                    })?;
                let x: Vec<f64> = pts.iter().step_by(2).copied().collect();
                let y: Vec<f64> = pts.iter().skip(1).step_by(2).copied().collect();
                if x.len() < 2
                    || x.windows(2).any(|w| w[1] <= w[0])
                    || y.iter().any(|v| *v < 0.0)
                    || x[0] < 0.0
                {
                    return Err(FoamError::at(
                        &e.pos,
                        "'distribution' needs at least two (x y) pairs with increasing x >= 0 and y >= 0",
                    ));
                }
                let mut cdf = vec![0.0];
                for i in 1..x.len() {
                    let last = cdf[i - 1];
                    cdf.push(last + 0.5 * (y[i] + y[i - 1]) * (x[i] - x[i - 1]));
                }
                let total = cdf[cdf.len() - 1];
                if total <= 0.0 {
                    return Err(FoamError::at(&e.pos, "'distribution' has zero area"));
                }
                for v in &mut cdf {
                    *v /= total;
                }
                SizeDistribution::General { x, y, cdf }
            }
            other => {
                let pos = d.get("type").map(|e| e.pos.clone()).unwrap_or_default();
                return Err(FoamError::at(
                    &pos,
                    format!("unknown sizeDistribution type '{other}'; accepted: {ACCEPTED}"),
                ));
            }
        };
        Ok(out)
    }

    /// Draws one diameter (m), consuming random numbers as v1912 does.
    pub fn sample(&self, rng: &mut Rand48) -> f64 {
        match self {
            SizeDistribution::FixedValue(v) => *v,
            SizeDistribution::Uniform { min, max } => min + rng.sample01() * (max - min),
            SizeDistribution::Normal { mu, v, min, max } => {
                let a = libm::erf((min - mu) / v);
                let b = libm::erf((max - mu) / v);
                let u = rng.sample01();
                (mu + v * erf_inv(a + u * (b - a))).clamp(*min, *max)
            }
            SizeDistribution::RosinRammler { d, n, min, max } => {
                let k = 1.0 - (-((max - min) / d).powf(*n)).exp();
                let u = rng.sample01();
                min + d * (-(1.0 - u * k).ln()).powf(1.0 / n)
            }
            SizeDistribution::Exponential { lambda, min, max } => {
                let u = rng.sample01();
                let emin = (-lambda * min).exp();
                let emax = (-lambda * max).exp();
                -(emin - u * (emin - emax)).ln() / lambda
            }
            SizeDistribution::General { x, y, cdf } => {
                let u = rng.sample01();
                let n = cdf.partition_point(|c| *c <= u).clamp(1, x.len() - 1);
                let (x0, x1) = (x[n - 1], x[n]);
                // The pdf normalised like the cdf.
                let area: f64 = (1..x.len())
                    .map(|i| 0.5 * (y[i] + y[i - 1]) * (x[i] - x[i - 1]))
                    .sum();
                let (y0, y1) = (y[n - 1] / area, y[n] / area);
                let k = (y1 - y0) / (x1 - x0);
                let r = u - cdf[n - 1];
                if k.abs() <= 1e-15 {
                    if y0 > 0.0 { x0 + r / y0 } else { x0 }
                } else {
                    // Solve y0 s + k s^2 / 2 = r for s = x - x0 >= 0.
                    let disc = (y0 * y0 + 2.0 * k * r).max(0.0);
                    x0 + (disc.sqrt() - y0) / k
                }
            }
        }
    }

    /// Smallest diameter the distribution can give (m).
    pub fn min_value(&self) -> f64 {
        match self {
            SizeDistribution::FixedValue(v) => *v,
            SizeDistribution::Uniform { min, .. }
            | SizeDistribution::Normal { min, .. }
            | SizeDistribution::RosinRammler { min, .. }
            | SizeDistribution::Exponential { min, .. } => *min,
            SizeDistribution::General { x, .. } => x[0],
        }
    }

    /// Largest diameter the distribution can give (m): what the scene uses to decide whether
    /// coarse graining is needed.
    pub fn max_value(&self) -> f64 {
        match self {
            SizeDistribution::FixedValue(v) => *v,
            SizeDistribution::Uniform { max, .. }
            | SizeDistribution::Normal { max, .. }
            | SizeDistribution::RosinRammler { max, .. }
            | SizeDistribution::Exponential { max, .. } => *max,
            SizeDistribution::General { x, .. } => x[x.len() - 1],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foam::parse_str;

    fn dist(text: &str) -> FoamResult<SizeDistribution> {
        SizeDistribution::from_dict(&parse_str(text, None)?.body)
    }

    #[test]
    fn reads_and_samples_within_bounds() {
        let mut r = Rand48::new(0);
        let f = dist("type fixedValue; fixedValueDistribution { value 0.014; }").unwrap();
        assert_eq!(f.sample(&mut r), 0.014);
        assert_eq!(r, Rand48::new(0), "fixedValue draws nothing");
        for text in [
            "type uniform; uniformDistribution { minValue 1e-3; maxValue 3e-2; }",
            "type normal; normalDistribution { expectation 1e-2; variance 5e-3; minValue 1e-3; maxValue 3e-2; }",
            "type RosinRammler; RosinRammlerDistribution { d 1e-2; n 3; minValue 1e-3; maxValue 3e-2; }",
            "type exponential; exponentialDistribution { lambda 100; minValue 1e-3; maxValue 3e-2; }",
            "type general; generalDistribution { distribution ((1e-3 0) (1e-2 1) (3e-2 0)); }",
        ] {
            let d = dist(text).unwrap();
            for _ in 0..2000 {
                let x = d.sample(&mut r);
                assert!((1e-3..=3e-2).contains(&x), "{text}: {x}");
            }
        }
    }

    #[test]
    fn general_is_the_inverse_cdf() {
        // A triangle pdf on [0, 2] peaking at 1: the median is 1, the quartile sqrt(0.5).
        let d = dist("type general; generalDistribution { distribution ((0 0) (1 1) (2 0)); }")
            .unwrap();
        let SizeDistribution::General { .. } = d else {
            panic!()
        };
        let mut r = Rand48::new(7);
        let mut v: Vec<f64> = (0..20001).map(|_| d.sample(&mut r)).collect();
        v.sort_by(f64::total_cmp);
        assert!((v[10000] - 1.0).abs() < 0.02, "median {}", v[10000]);
        assert!(
            (v[5000] - 0.5f64.sqrt()).abs() < 0.02,
            "quartile {}",
            v[5000]
        );
    }

    #[test]
    fn normal_variance_is_sqrt2_sigma_as_in_v1912() {
        let d = dist(
            "type normal; normalDistribution { expectation 0; variance 1; minValue -1000; maxValue 1000; }",
        );
        // minValue < 0 is refused for diameters.
        assert!(d.is_err());
        let d = dist("type normal; normalDistribution { expectation 10; variance 1.4142135623730951; minValue 0; maxValue 20; }").unwrap();
        let mut r = Rand48::new(3);
        let n = 40000;
        let xs: Vec<f64> = (0..n).map(|_| d.sample(&mut r)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        assert!((mean - 10.0).abs() < 0.03, "{mean}");
        assert!(
            (sd - 1.0).abs() < 0.03,
            "sigma {sd} should be variance/sqrt(2) = 1"
        );
    }

    #[test]
    fn bad_input_lists_what_is_accepted() {
        let e = dist("type lognormal;").unwrap_err();
        assert!(
            e.message.contains("accepted: fixedValue uniform normal"),
            "{e}"
        );
        let e = dist("type fixedValue; fixedValueDistribution { value -1; }").unwrap_err();
        assert!(e.message.contains("positive"), "{e}");
        let e = dist("type normal;").unwrap_err();
        assert!(e.message.contains("normalDistribution"), "{e}");
    }
}
