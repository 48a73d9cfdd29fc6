//! Injection: when parcels enter, where, with which diameter, velocity and `nParticle`, following
//! v1912's `InjectionModel` driver (`reference/mppicfoam-v1912.md` section 6). Locating a point in the
//! mesh is the caller's (the tracker's) job, passed in as a closure, so this module knows no geometry.

pub mod distribution;

use std::f64::consts::PI;
use std::path::Path;

use crate::constants::{ROOTVSMALL, VSMALL};
use crate::foam::{FoamError, FoamResult};

use crate::cloud::random::Rand48;
use crate::cloud::settings::{Injector, InjectorKind, ParcelBasis};

/// A point located in the mesh: barycentric coordinates, cell, tet face, tet point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Located {
    /// Position (m).
    pub x: [f64; 3],
    /// Barycentric coordinates in the tet.
    pub coords: [f64; 4],
    /// Cell.
    pub cell: usize,
    /// Tet face.
    pub tet_face: usize,
    /// Tet point.
    pub tet_pt: usize,
}

/// A parcel to add this step.
#[derive(Clone, Debug)]
pub struct NewParcel {
    /// Where.
    pub at: Located,
    /// Velocity (m/s).
    pub u: [f64; 3],
    /// Diameter (m).
    pub d: f64,
    /// Density (kg/m^3).
    pub rho: f64,
    /// Particles per parcel.
    pub n_particle: f64,
    /// Time of injection within the step (s).
    pub time_inj: f64,
    /// `typeId` (the injector's id).
    pub type_id: i64,
}

/// The triangles of a patch with what patch injection needs (m).
#[derive(Clone, Debug, Default)]
pub struct PatchTriangles {
    /// Triangle corners.
    pub tris: Vec<[[f64; 3]; 3]>,
    /// Centre of the owner cell of each triangle's face.
    pub cell_centre: Vec<[f64; 3]>,
    /// Outward unit normal of each triangle's face.
    pub normal: Vec<[f64; 3]>,
    /// Cumulative triangle areas (m^2): entry k is the area of triangles 0..=k.
    pub cum_area: Vec<f64>,
    /// Patch area as the sum of the face area magnitudes, in face order (m^2); the area draw scales
    /// by this (v1912 does), not by the triangle sum.
    pub area: f64,
}

fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Splits a face (corners in order, `area` its area vector) into triangles the way v1912's
/// `face::triangles` splits a quad: from the corner with the largest interior angle (the first
/// one on ties, so rounding in the corner coordinates decides on a square), triangles
/// (s, s+1, s+2) and (s+2, s+3, s). Triangles are copied; larger faces are fanned from corner 0
/// (v1912 splits those recursively; not reproduced).
pub fn split_face(corners: &[[f64; 3]], area: [f64; 3]) -> Vec<[usize; 3]> {
    let n = corners.len();
    if n < 3 {
        return Vec::new();
    }
    if n != 4 {
        return (1..n - 1).map(|k| [0, k, k + 1]).collect();
    }
    // Unit edge vectors: edge i runs from corner i to corner i+1.
    let edges: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let e = sub3(corners[(i + 1) % n], corners[i]);
            let m = dot3(e, e).sqrt() + VSMALL;
            [e[0] / m, e[1] / m, e[2] / m]
        })
        .collect();
    let mut start = 0;
    let mut best = f64::NEG_INFINITY;
    for i in 0..n {
        let left = edges[(i + n - 1) % n];
        let right = edges[i];
        let turn = cross3(right, left);
        let angle = dot3(left, right).clamp(-1.0, 1.0).acos();
        let interior = if dot3(turn, area) > 0.0 {
            std::f64::consts::PI + angle
        } else {
            std::f64::consts::PI - angle
        };
        if interior > best {
            best = interior;
            start = i;
        }
    }
    let (s1, s2, s3) = ((start + 1) % n, (start + 2) % n, (start + 3) % n);
    vec![[start, s1, s2], [s2, s3, start]]
}

/// An injector with its state across steps.
#[derive(Clone, Debug)]
pub struct InjectorState {
    /// Settings.
    pub settings: Injector,
    /// Manual injection: the located points (file order; out-of-bounds points removed when allowed).
    located: Vec<Located>,
    /// Manual injection: diameters sampled once, in file order (m).
    diameters: Vec<f64>,
    /// Patch injection: the patch's triangles.
    patch: PatchTriangles,
    /// Total volume to inject (m^3).
    pub volume_total: f64,
    /// Mass injected so far (kg).
    pub mass_injected: f64,
    /// Parcels added so far.
    pub parcels_added: u64,
    /// Calls of `inject` (every step, as v1912 counts them).
    pub n_injections: u64,
    /// Start of the not-yet-injected time window (s).
    pub time_step0: f64,
    /// Time of the previous `inject` call (s).
    time0: f64,
    /// Volume of parcels dropped for having too few particles, carried to the next ones (m^3).
    pub delayed_volume: f64,
}

/// The line of the `k`-th point in a positions file, for error messages (best effort: counts `(`
/// after the list's opening parenthesis).
fn point_line(file: &Path, k: usize) -> Option<usize> {
    let bytes = crate::foam::parse::read_bytes(file).ok()?;
    let text = String::from_utf8_lossy(&bytes);
    let body = text.find("// * *").map_or(0, |i| i + 6);
    let mut depth = 0;
    let mut seen = 0usize;
    for (i, c) in text[body..].char_indices() {
        match c {
            '(' => {
                depth += 1;
                if depth == 2 {
                    if seen == k {
                        return Some(text[..body + i].matches('\n').count() + 1);
                    }
                    seen += 1;
                }
            }
            ')' => depth -= 1,
            _ => {}
        }
    }
    None
}

/// Integral of a piecewise-linear profile `(t, value)` from `a` to `b` (constant beyond its ends).
fn integrate(profile: &[(f64, f64)], a: f64, b: f64) -> f64 {
    if profile.len() == 1 {
        return profile[0].1 * (b - a);
    }
    let value = |t: f64| -> f64 {
        let k = profile.partition_point(|p| p.0 <= t);
        if k == 0 {
            profile[0].1
        } else if k == profile.len() {
            profile[k - 1].1
        } else {
            let (t0, v0) = profile[k - 1];
            let (t1, v1) = profile[k];
            v0 + (v1 - v0) * (t - t0) / (t1 - t0)
        }
    };
    // Exact for piecewise-linear data: trapezoids between the breakpoints inside [a, b].
    let mut pts = vec![a];
    pts.extend(profile.iter().map(|p| p.0).filter(|&t| t > a && t < b));
    pts.push(b);
    pts.windows(2)
        .map(|w| 0.5 * (value(w[0]) + value(w[1])) * (w[1] - w[0]))
        .sum()
}

impl InjectorState {
    /// Prepares an injector: for manual injection, locates every point (`locate` returns `None` outside
    /// the mesh) and samples every diameter in file order from `rng`, as v1912's constructor does;
    /// for patch injection, takes the patch's triangles from `patch_triangles`.
    pub fn new(
        settings: Injector,
        start_time: f64,
        rng: &mut Rand48,
        locate: &dyn Fn([f64; 3]) -> Option<Located>,
        patch_triangles: &dyn Fn(&str) -> Option<PatchTriangles>,
    ) -> FoamResult<InjectorState> {
        let mut located = Vec::new();
        let mut diameters = Vec::new();
        let mut volume_total = 0.0;
        let mut patch = PatchTriangles::default();
        match &settings.kind {
            InjectorKind::Manual {
                positions,
                file,
                ignore_out_of_bounds,
            } => {
                for (k, p) in positions.iter().enumerate() {
                    match locate(*p) {
                        Some(l) => located.push(l),
                        None if *ignore_out_of_bounds => {}
                        None => {
                            let line =
                                point_line(file, k).map_or(String::new(), |l| format!(":{l}"));
                            return Err(FoamError::msg(format!(
                                "{}{line}: point {k} ({} {} {}) of injector '{}' is outside the mesh (set ignoreOutOfBounds yes to skip such points)",
                                file.display(),
                                p[0],
                                p[1],
                                p[2],
                                settings.name
                            )));
                        }
                    }
                }
                for _ in &located {
                    let d = settings.size.sample(rng);
                    volume_total += PI / 6.0 * (d * d * d);
                    diameters.push(d);
                }
            }
            InjectorKind::Patch {
                patch: name,
                duration,
                flow_rate,
                ..
            } => {
                patch = patch_triangles(name).ok_or_else(|| {
                    FoamError::at(
                        &settings.pos,
                        format!(
                            "injector '{}': the mesh has no patch '{name}'",
                            settings.name
                        ),
                    )
                })?;
                if patch.tris.is_empty() {
                    return Err(FoamError::at(
                        &settings.pos,
                        format!("injector '{}': patch '{name}' has no faces", settings.name),
                    ));
                }
                volume_total = integrate(flow_rate, 0.0, *duration);
            }
        }
        Ok(InjectorState {
            settings,
            located,
            diameters,
            patch,
            volume_total,
            mass_injected: 0.0,
            parcels_added: 0,
            n_injections: 0,
            time_step0: start_time,
            time0: start_time,
            delayed_volume: 0.0,
        })
    }

    /// End of injection relative to SOI (s).
    fn time_end(&self) -> f64 {
        match &self.settings.kind {
            InjectorKind::Manual { .. } => ROOTVSMALL,
            InjectorKind::Patch { duration, .. } => self.settings.soi + duration,
        }
    }

    /// Parcels to inject in the relative window `[t0, t1]` (draws one number for patch injection).
    fn parcels_to_inject(&self, t0: f64, t1: f64, rng: &mut Rand48) -> usize {
        match &self.settings.kind {
            InjectorKind::Manual { .. } => {
                if t0 <= 0.0 && t1 > 0.0 {
                    self.located.len()
                } else {
                    0
                }
            }
            InjectorKind::Patch {
                parcels_per_second,
                duration,
                ..
            } => {
                if t0 >= 0.0 && t0 < *duration {
                    let n = (t1 - t0) * parcels_per_second;
                    let r = rng.position(0.0, 1.0);
                    let mut whole = n.floor() as usize;
                    if whole > 0 && n - whole as f64 > r {
                        whole += 1;
                    }
                    whole
                } else {
                    0
                }
            }
        }
    }

    /// Volume to inject in the relative window `[t0, t1]` (m^3).
    fn volume_to_inject(&self, t0: f64, t1: f64) -> f64 {
        match &self.settings.kind {
            InjectorKind::Manual { .. } => {
                if t0 <= 0.0 && t1 > 0.0 {
                    self.volume_total
                } else {
                    0.0
                }
            }
            InjectorKind::Patch {
                duration,
                flow_rate,
                ..
            } => {
                if t0 >= 0.0 && t0 < *duration {
                    integrate(flow_rate, t0, t1.min(*duration))
                } else {
                    0.0
                }
            }
        }
    }

    /// A random point on the patch, moved into the domain (v1912's patchInjectionBase), drawing
    /// four numbers: the area fraction (the triangle), two for the point in the triangle, and the
    /// fraction 0.1-0.5 of the point's distance to the owner cell centre along the inward normal.
    fn patch_point(&self, rng: &mut Rand48) -> [f64; 3] {
        let pt = &self.patch;
        let a = rng.sample01() * pt.area;
        // The last triangle whose cumulative start is strictly below the drawn area (the first
        // one when none is), i.e. the number of cumulative ends below it.
        let k = pt
            .cum_area
            .partition_point(|c| *c < a)
            .min(pt.tris.len() - 1);
        let [p0, p1, p2] = pt.tris[k];
        // A uniform point in the unit square folded into the triangle across its diagonal. v1912
        // passes both draws as arguments of one call, and GCC evaluates them last-first, so the
        // weight of the third corner is drawn before that of the second.
        let mut t = rng.sample01();
        let mut s = rng.sample01();
        if s + t > 1.0 {
            s = 1.0 - s;
            t = 1.0 - t;
        }
        let w = [1.0 - s - t, s, t];
        let mut pf = [0.0; 3];
        for (c, v) in pf.iter_mut().enumerate() {
            *v = w[0] * p0[c] + w[1] * p1[c] + w[2] * p2[c];
        }
        let frac = rng.position(0.1, 0.5);
        let n = pt.normal[k];
        let cc = pt.cell_centre[k];
        let dist = dot3(sub3(pf, cc), n).abs();
        [
            pf[0] - frac * (dist * n[0]),
            pf[1] - frac * (dist * n[1]),
            pf[2] - frac * (dist * n[2]),
        ]
    }

    /// The parcels to add in the step ending at `t` (v1912's InjectionModel::inject), pushed to
    /// `out`. `locate` places patch-injected points (points it cannot place are skipped).
    pub fn inject(
        &mut self,
        t: f64,
        rho0: f64,
        rng: &mut Rand48,
        locate: &dyn Fn([f64; 3]) -> Option<Located>,
        out: &mut Vec<NewParcel>,
    ) {
        self.n_injections += 1;
        let soi = self.settings.soi;
        let time0 = self.time0;
        self.time0 = t;
        if t < soi {
            self.time_step0 = t;
            return;
        }
        let t0 = self.time_step0 - soi;
        let t1 = t - soi;
        let n = self.parcels_to_inject(t0, t1, rng);
        let f = self.volume_to_inject(t0, t1) / (self.volume_total + VSMALL);
        if f > 0.0 && n > 0 {
            self.time_step0 = t;
        } else if f > 0.0 {
            return; // hold the window open until a parcel is due
        } else {
            self.time_step0 = t;
            return;
        }
        let dt = t - time0;
        let dt_inj = dt.min(t - soi).min(self.time_end() - time0).max(0.0);
        let pad = (soi - time0).max(0.0);
        // v1912 sums the step's parcels first, then adds the sum to the total.
        let mut mass_added = 0.0;
        for k in 0..n {
            let time_inj = time0 + pad + dt_inj * k as f64 / n as f64;
            let (at, d) = match &self.settings.kind {
                InjectorKind::Manual { .. } => (self.located[k], self.diameters[k]),
                InjectorKind::Patch { .. } => {
                    let x = self.patch_point(rng);
                    let d = self.settings.size.sample(rng);
                    match locate(x) {
                        Some(l) => (l, d),
                        None => continue,
                    }
                }
            };
            let v = PI / 6.0 * (d * d * d);
            let n_particle = match self.settings.basis {
                ParcelBasis::Fixed(np) => np,
                ParcelBasis::Mass => {
                    (f * self.settings.mass_total / rho0 + self.delayed_volume) / (n as f64 * v)
                }
                ParcelBasis::Number => self.settings.mass_total / (rho0 * self.volume_total),
            };
            if n_particle < self.settings.min_particles_per_parcel {
                self.delayed_volume += n_particle * v;
                continue;
            }
            mass_added += n_particle * (rho0 * v);
            self.parcels_added += 1;
            out.push(NewParcel {
                at,
                u: self.settings.u0,
                d,
                rho: rho0,
                n_particle,
                time_inj,
                type_id: self.settings.injector_id,
            });
        }
        self.mass_injected += mass_added;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const UP: [f64; 3] = [0.0, 0.0, 1.0];

    #[test]
    fn quad_splits_from_its_widest_corner() {
        // Interior angles 90, 45, 135, 90 degrees: corner 2 is the widest.
        let q = [
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        assert_eq!(split_face(&q, UP), vec![[2, 3, 0], [0, 1, 2]]);
        // A reflex corner (index 2) is wider than any convex one.
        let dart = [
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [0.5, 0.5, 0.0],
            [0.0, 2.0, 0.0],
        ];
        assert_eq!(split_face(&dart, UP), vec![[2, 3, 0], [0, 1, 2]]);
        // Exact right angles everywhere: the first corner wins the tie.
        let sq = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        assert_eq!(split_face(&sq, UP), vec![[0, 1, 2], [2, 3, 0]]);
    }

    #[test]
    fn triangles_are_kept_and_larger_faces_fanned() {
        let t = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert_eq!(split_face(&t, UP), vec![[0, 1, 2]]);
        let p: Vec<[f64; 3]> = (0..5)
            .map(|k| {
                let a = k as f64 * 2.0 * PI / 5.0;
                [a.cos(), a.sin(), 0.0]
            })
            .collect();
        assert_eq!(split_face(&p, UP), vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
        assert!(split_face(&t[..2], UP).is_empty());
    }
}
