//! Cell-size grading along a block edge: sections of geometric expansion, and the division of the
//! parameter range [0, 1] that they produce (what blockMesh calls `lineDivide`).

/// One section of a multi-grading: share of the edge length, share of the divisions, and the ratio of
/// the last to the first cell size in the section (all dimensionless).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GradingSection {
    /// Fraction of the edge parameter range covered by this section (normalised to sum 1).
    pub block_fraction: f64,
    /// Fraction of the edge divisions in this section (normalised to sum 1).
    pub div_fraction: f64,
    /// Last cell size over first cell size in this section.
    pub expansion: f64,
}

/// The grading of one block edge: one or more sections, in order from the edge start.
#[derive(Clone, Debug, PartialEq)]
pub struct Grading(pub Vec<GradingSection>);

impl Grading {
    /// A single section with expansion ratio `ratio` (1 is uniform).
    pub fn simple(ratio: f64) -> Self {
        Grading(vec![GradingSection {
            block_fraction: 1.0,
            div_fraction: 1.0,
            expansion: ratio,
        }])
    }

    /// Sections as written `(blockFraction nDivFraction expansion)`, normalised so both fractions sum
    /// to one (as blockMesh does for a list, even of one section).
    pub fn sections(mut sections: Vec<GradingSection>) -> Self {
        let sb: f64 = sections.iter().map(|s| s.block_fraction).sum();
        let sn: f64 = sections.iter().map(|s| s.div_fraction).sum();
        for s in &mut sections {
            s.block_fraction /= sb;
            s.div_fraction /= sn;
        }
        Grading(sections)
    }

    /// The same grading seen from the other end of the edge.
    pub fn inverse(&self) -> Self {
        Grading(
            self.0
                .iter()
                .rev()
                .map(|s| GradingSection {
                    expansion: 1.0 / s.expansion,
                    ..*s
                })
                .collect(),
        )
    }

    /// Parameter values `0 = t_0 < t_1 < ... < t_n = 1` of the `n + 1` points of an edge divided into
    /// `n` cells with this grading.
    pub fn divisions(&self, n: usize) -> Vec<f64> {
        let mut t = vec![0.0; n + 1];
        t[n] = 1.0;
        let gd = &self.0;
        if n >= gd.len() && !gd.is_empty() {
            // Divisions per section, rounded; the largest section takes the remainder so the total is n.
            let mut per: Vec<i64> = Vec::with_capacity(gd.len());
            let mut sum = 0i64;
            let mut largest = 0usize;
            for (i, s) in gd.iter().enumerate() {
                let d = (s.div_fraction * n as f64 + 0.5) as i64;
                per.push(d);
                sum += d;
                if s.div_fraction > gd[largest].div_fraction {
                    largest = i;
                }
            }
            if sum != n as i64 {
                per[largest] += n as i64 - sum;
            }
            let mut start_t = 0.0;
            let mut start_i = 1usize;
            for (s, &d) in gd.iter().zip(&per) {
                let d = d.max(0) as usize;
                let end_i = (start_i + d).min(n + 1);
                if s.expansion == 1.0 {
                    for (i, ti) in t.iter_mut().enumerate().take(end_i).skip(start_i) {
                        *ti = start_t + s.block_fraction * (i - start_i + 1) as f64 / d as f64;
                    }
                } else {
                    // Geometric progression whose last/first cell ratio is the expansion.
                    let r = if d > 1 {
                        s.expansion.powf(1.0 / (d as f64 - 1.0))
                    } else {
                        0.0
                    };
                    let denom = 1.0 - r.powf(d as f64);
                    for (i, ti) in t.iter_mut().enumerate().take(end_i).skip(start_i) {
                        *ti = start_t
                            + s.block_fraction * (1.0 - r.powf((i - start_i + 1) as f64)) / denom;
                    }
                }
                if end_i >= 1 {
                    start_t = t[end_i - 1];
                }
                start_i = end_i;
            }
        } else {
            for (i, ti) in t.iter_mut().enumerate().take(n).skip(1) {
                *ti = i as f64 / n as f64;
            }
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sizes(t: &[f64]) -> Vec<f64> {
        t.windows(2).map(|w| w[1] - w[0]).collect()
    }

    #[test]
    fn uniform_divisions() {
        let t = Grading::simple(1.0).divisions(4);
        assert_eq!(t, vec![0.0, 0.25, 0.5, 0.75, 1.0]);
    }

    #[test]
    fn geometric_last_over_first_is_the_ratio() {
        for &(ratio, n) in &[(4.0, 10usize), (0.25, 7), (10.0, 2), (1.5, 33)] {
            let t = Grading::simple(ratio).divisions(n);
            let dx = sizes(&t);
            assert!(
                (dx[n - 1] / dx[0] - ratio).abs() < 1e-12 * ratio,
                "{ratio} {n}"
            );
            // Constant ratio between neighbours.
            let r = ratio.powf(1.0 / (n as f64 - 1.0));
            for w in dx.windows(2) {
                assert!((w[1] / w[0] - r).abs() < 1e-12);
            }
            assert_eq!(t[n], 1.0);
        }
    }

    #[test]
    fn one_cell_section() {
        assert_eq!(Grading::simple(3.0).divisions(1), vec![0.0, 1.0]);
    }

    #[test]
    fn multi_grading_sections() {
        // 20% of the length with 30% of 10 cells expanding 4x, 60% with 40% uniform, 20% with 30% at 1/4.
        let g = Grading::sections(vec![
            GradingSection {
                block_fraction: 0.2,
                div_fraction: 0.3,
                expansion: 4.0,
            },
            GradingSection {
                block_fraction: 0.6,
                div_fraction: 0.4,
                expansion: 1.0,
            },
            GradingSection {
                block_fraction: 0.2,
                div_fraction: 0.3,
                expansion: 0.25,
            },
        ]);
        let t = g.divisions(10);
        assert!((t[3] - 0.2).abs() < 1e-15);
        assert!((t[7] - 0.8).abs() < 1e-15);
        let dx = sizes(&t);
        assert!((dx[2] / dx[0] - 4.0).abs() < 1e-12);
        assert!((dx[4] - 0.15).abs() < 1e-15);
        assert!((dx[9] / dx[7] - 0.25).abs() < 1e-12);
    }

    #[test]
    fn inverse_reverses_sections() {
        let g = Grading::sections(vec![
            GradingSection {
                block_fraction: 1.0,
                div_fraction: 1.0,
                expansion: 2.0,
            },
            GradingSection {
                block_fraction: 3.0,
                div_fraction: 1.0,
                expansion: 1.0,
            },
        ]);
        let i = g.inverse();
        assert_eq!(i.0[0].block_fraction, 0.75);
        assert_eq!(i.0[1].expansion, 0.5);
        let a = g.divisions(8);
        let b = i.divisions(8);
        for k in 0..=8 {
            assert!((a[k] - (1.0 - b[8 - k])).abs() < 1e-14);
        }
    }

    #[test]
    fn fewer_divisions_than_sections_is_uniform() {
        let g = Grading::sections(vec![
            GradingSection {
                block_fraction: 1.0,
                div_fraction: 1.0,
                expansion: 2.0,
            },
            GradingSection {
                block_fraction: 1.0,
                div_fraction: 1.0,
                expansion: 2.0,
            },
            GradingSection {
                block_fraction: 1.0,
                div_fraction: 1.0,
                expansion: 2.0,
            },
        ]);
        assert_eq!(g.divisions(2), vec![0.0, 0.5, 1.0]);
    }
}
