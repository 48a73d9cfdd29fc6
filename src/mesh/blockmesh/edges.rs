//! Curved block edges: circular arcs, polylines and splines, each a map from a parameter in [0, 1]
//! to a point, as blockMesh evaluates them.

use crate::constants::SMALL;
use nalgebra::Vector3;

/// A 3-vector (m, before `scale`).
pub type V3 = Vector3<f64>;

/// The shape of a curved edge.
#[derive(Clone, Debug)]
pub enum EdgeShape {
    /// Straight line (an explicit `line` entry).
    Line,
    /// Circular arc through the start, a middle point and the end.
    Arc {
        /// Centre of the circle.
        centre: V3,
        /// Unit vector from the centre to the start point.
        e1: V3,
        /// Unit vector in the arc plane, 90 degrees ahead of `e1`.
        e2: V3,
        /// Radius.
        radius: f64,
        /// Swept angle (degrees).
        angle_deg: f64,
    },
    /// Straight segments through the knots, parameterised by length.
    PolyLine(Knots),
    /// Catmull-Rom spline through the knots (`spline`).
    CatmullRom(Knots),
    /// Uniform cubic B-spline with the knots as control points (`BSpline`).
    BSpline(Knots),
}

/// Knots of a polyline or spline, with their normalised cumulative chord lengths.
#[derive(Clone, Debug)]
pub struct Knots {
    /// All knots, start and end vertices included.
    pub points: Vec<V3>,
    /// Cumulative chord length of each knot over the total (0 .. 1).
    pub param: Vec<f64>,
}

impl Knots {
    /// Knots from the start point, the intermediate points and the end point.
    pub fn new(points: Vec<V3>) -> Self {
        let mut param = vec![0.0; points.len()];
        for i in 1..points.len() {
            param[i] = param[i - 1] + (points[i] - points[i - 1]).norm();
        }
        if let Some(&len) = param.last() {
            let n = param.len();
            for p in param.iter_mut().take(n.saturating_sub(1)).skip(1) {
                *p /= len;
            }
            param[n - 1] = 1.0;
        }
        Knots { points, param }
    }

    fn segments(&self) -> usize {
        self.points.len() - 1
    }

    /// Segment and local parameter of a global parameter strictly inside (0, 1).
    fn local(&self, lambda: f64) -> (usize, f64) {
        let mut seg = 1;
        while seg < self.param.len() - 1 && self.param[seg] < lambda {
            seg += 1;
        }
        seg -= 1;
        let l = (lambda - self.param[seg]) / (self.param[seg + 1] - self.param[seg]);
        (seg, l)
    }

    fn ends(&self, seg: usize) -> (V3, V3, V3, V3) {
        let p0 = self.points[seg];
        let p1 = self.points[seg + 1];
        let e0 = if seg == 0 {
            2.0 * p0 - p1
        } else {
            self.points[seg - 1]
        };
        let e1 = if seg + 1 == self.segments() {
            2.0 * p1 - p0
        } else {
            self.points[seg + 2]
        };
        (e0, p0, p1, e1)
    }
}

/// A curved edge between two block vertices.
#[derive(Clone, Debug)]
pub struct CurvedEdge {
    /// Start vertex.
    pub start: usize,
    /// End vertex.
    pub end: usize,
    /// Start point.
    pub p_start: V3,
    /// End point.
    pub p_end: V3,
    /// The curve.
    pub shape: EdgeShape,
}

impl CurvedEdge {
    /// A circular arc from `p1` through `p2` to `p3`; `None` if the three points are collinear.
    pub fn arc(start: usize, end: usize, p1: V3, p2: V3, p3: V3) -> Option<Self> {
        let a = p2 - p1;
        let b = p3 - p1;
        let asqr = a.dot(&a);
        let bsqr = b.dot(&b);
        let adotb = a.dot(&b);
        let denom = asqr * bsqr - adotb * adotb;
        if denom.abs() < 1e-300 || !denom.is_finite() {
            return None;
        }
        let fact = 0.5 * (bsqr - adotb) / denom;
        let centre = 0.5 * a + fact * a.cross(&b).cross(&a) + p1;
        let r1 = p1 - centre;
        let r2 = p2 - centre;
        let r3 = p3 - centre;
        let c = (r3.dot(&r1) / (r3.norm() * r1.norm())).clamp(-1.0, 1.0);
        let mut angle = c.acos().to_degrees();
        if r1.cross(&r2).dot(&r1.cross(&r3)) < 0.0 {
            angle = 360.0 - angle;
        }
        let axis = if angle <= 180.0 {
            let ax = r1.cross(&r3);
            if ax.norm() / (r1.norm() * r3.norm()) < 0.001 {
                r1.cross(&r2)
            } else {
                ax
            }
        } else {
            r3.cross(&r1)
        };
        let e3 = axis.normalize();
        let e1 = (r1 - r1.dot(&e3) * e3).normalize();
        let e2 = e3.cross(&e1);
        Some(CurvedEdge {
            start,
            end,
            p_start: p1,
            p_end: p3,
            shape: EdgeShape::Arc {
                centre,
                e1,
                e2,
                radius: r3.norm(),
                angle_deg: angle,
            },
        })
    }

    /// +1 if this edge runs from `s` to `e`, -1 if from `e` to `s`, 0 if it is another edge.
    pub fn compare(&self, s: usize, e: usize) -> i32 {
        if self.start == s && self.end == e {
            1
        } else if self.start == e && self.end == s {
            -1
        } else {
            0
        }
    }

    /// The point at parameter `lambda` in [0, 1].
    pub fn position(&self, lambda: f64) -> V3 {
        match &self.shape {
            EdgeShape::Line => self.p_start + lambda * (self.p_end - self.p_start),
            EdgeShape::Arc {
                centre,
                e1,
                e2,
                radius,
                angle_deg,
            } => {
                if lambda < SMALL {
                    return self.p_start;
                }
                if lambda > 1.0 - SMALL {
                    return self.p_end;
                }
                let th = (lambda * angle_deg).to_radians();
                centre + e1 * (radius * th.cos()) + e2 * (radius * th.sin())
            }
            EdgeShape::PolyLine(k) => {
                if lambda < SMALL {
                    return k.points[0];
                }
                if lambda > 1.0 - SMALL {
                    return k.points[k.segments()];
                }
                let (seg, mu) = k.local(lambda);
                let (p0, p1) = (k.points[seg], k.points[seg + 1]);
                if mu <= 0.0 {
                    p0
                } else if mu >= 1.0 {
                    p1
                } else {
                    p0 + mu * (p1 - p0)
                }
            }
            EdgeShape::CatmullRom(k) => {
                if lambda < SMALL {
                    return k.points[0];
                }
                if lambda > 1.0 - SMALL {
                    return k.points[k.segments()];
                }
                let (seg, mu) = k.local(lambda);
                let (e0, p0, p1, e1) = k.ends(seg);
                if mu <= 0.0 {
                    return p0;
                }
                if mu >= 1.0 {
                    return p1;
                }
                0.5 * ((2.0 * p0)
                    + mu * ((-e0 + p1)
                        + mu * ((2.0 * e0 - 5.0 * p0 + 4.0 * p1 - e1)
                            + mu * (-e0 + 3.0 * p0 - 3.0 * p1 + e1))))
            }
            EdgeShape::BSpline(k) => {
                if lambda < SMALL {
                    return k.points[0];
                }
                if lambda > 1.0 - SMALL {
                    return k.points[k.segments()];
                }
                let (seg, mu) = k.local(lambda);
                let (e0, p0, p1, e1) = k.ends(seg);
                (1.0 / 6.0)
                    * ((e0 + 4.0 * p0 + p1)
                        + mu * ((-3.0 * e0 + 3.0 * p1)
                            + mu * ((3.0 * e0 - 6.0 * p0 + 3.0 * p1)
                                + mu * (-e0 + 3.0 * p0 - 3.0 * p1 + e1))))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> V3 {
        V3::new(x, y, z)
    }

    #[test]
    fn quarter_arc_points_lie_on_the_circle() {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let e = CurvedEdge::arc(0, 1, v(1.0, 0.0, 0.0), v(s, s, 0.0), v(0.0, 1.0, 0.0)).unwrap();
        let EdgeShape::Arc {
            centre,
            radius,
            angle_deg,
            ..
        } = e.shape
        else {
            panic!("not an arc")
        };
        assert!(centre.norm() < 1e-14, "{centre}");
        assert!((radius - 1.0).abs() < 1e-15);
        assert!((angle_deg - 90.0).abs() < 1e-12);
        for k in 0..=10 {
            let l = k as f64 / 10.0;
            let p = e.position(l);
            assert!((p.norm() - 1.0).abs() < 1e-14);
            let th = p.y.atan2(p.x).to_degrees();
            assert!((th - 90.0 * l).abs() < 1e-10, "{l}: {th}");
            assert!(p.z.abs() < 1e-15);
        }
    }

    #[test]
    fn arc_over_180_degrees() {
        // Start (1,0,0), through (0,-1,0), end (0,1,0): 270 degrees the long way round.
        let e =
            CurvedEdge::arc(0, 1, v(1.0, 0.0, 0.0), v(0.0, -1.0, 0.0), v(0.0, 1.0, 0.0)).unwrap();
        let EdgeShape::Arc { angle_deg, .. } = e.shape else {
            panic!()
        };
        assert!((angle_deg - 270.0).abs() < 1e-12);
        let mid = e.position(0.5);
        let s = std::f64::consts::FRAC_1_SQRT_2;
        assert!((mid - v(-s, -s, 0.0)).norm() < 1e-14, "{mid}");
    }

    #[test]
    fn collinear_arc_is_refused() {
        assert!(
            CurvedEdge::arc(0, 1, v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(2.0, 0.0, 0.0)).is_none()
        );
    }

    #[test]
    fn polyline_is_parameterised_by_length() {
        let k = Knots::new(vec![v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(1.0, 3.0, 0.0)]);
        let e = CurvedEdge {
            start: 0,
            end: 1,
            p_start: k.points[0],
            p_end: k.points[2],
            shape: EdgeShape::PolyLine(k),
        };
        assert!((e.position(0.125) - v(0.5, 0.0, 0.0)).norm() < 1e-15);
        assert!((e.position(0.625) - v(1.0, 1.5, 0.0)).norm() < 1e-15);
        assert_eq!(e.position(1.0), v(1.0, 3.0, 0.0));
    }

    #[test]
    fn splines_pass_through_their_ends() {
        let pts = vec![v(0.0, 0.0, 0.0), v(1.0, 1.0, 0.0), v(2.0, 0.0, 0.0)];
        for shape in [
            EdgeShape::CatmullRom(Knots::new(pts.clone())),
            EdgeShape::BSpline(Knots::new(pts.clone())),
        ] {
            let e = CurvedEdge {
                start: 0,
                end: 1,
                p_start: pts[0],
                p_end: pts[2],
                shape,
            };
            assert_eq!(e.position(0.0), pts[0]);
            assert_eq!(e.position(1.0), pts[2]);
        }
        // Catmull-Rom interpolates its middle knot.
        let e = CurvedEdge {
            start: 0,
            end: 1,
            p_start: pts[0],
            p_end: pts[2],
            shape: EdgeShape::CatmullRom(Knots::new(pts.clone())),
        };
        assert!((e.position(0.5) - pts[1]).norm() < 1e-15);
    }
}
