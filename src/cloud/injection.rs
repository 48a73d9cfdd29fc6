//! Injection: when parcels enter, where, with which diameter, velocity and `nParticle`, following
//! v1912's `InjectionModel` driver (`reference/mppicfoam-v1912.md` section 6). Locating a point in the
//! mesh is the caller's (the tracker's) job, passed in as a closure, so this module knows no geometry.

use std::f64::consts::PI;
use std::path::Path;

use crate::foam::{FoamError, FoamResult};

use super::random::Rand48;
use super::settings::{Injector, InjectorKind, ParcelBasis};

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

/// An injector with its state across steps.
#[derive(Clone, Debug)]
pub struct InjectorState {
    /// Settings.
    pub settings: Injector,
    /// Manual injection: the located points (file order; out-of-bounds points removed when allowed).
    located: Vec<Located>,
    /// Manual injection: diameters sampled once, in file order (m).
    diameters: Vec<f64>,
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

impl InjectorState {
    /// Prepares an injector: for manual injection, locates every point (`locate` returns `None` outside
    /// the mesh) and samples every diameter in file order from `rng`, as v1912's constructor does.
    pub fn new(
        settings: Injector,
        start_time: f64,
        rng: &mut Rand48,
        locate: &dyn Fn([f64; 3]) -> Option<Located>,
    ) -> FoamResult<InjectorState> {
        let mut located = Vec::new();
        let mut diameters = Vec::new();
        let mut volume_total = 0.0;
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
                    volume_total += PI * d * d * d / 6.0;
                    diameters.push(d);
                }
            }
            InjectorKind::Patch { .. } => {
                return Err(FoamError::at(
                    &settings.pos,
                    format!(
                        "injector '{}': patchInjection is read but not available yet; available: manualInjection",
                        settings.name
                    ),
                ));
            }
        }
        Ok(InjectorState {
            settings,
            located,
            diameters,
            volume_total,
            mass_injected: 0.0,
            parcels_added: 0,
            n_injections: 0,
            time_step0: start_time,
        })
    }

    /// The parcels to add in the step ending at `t` (previous time `t_prev`), pushed to `out`.
    /// Manual injection releases all its parcels in the first step whose interval contains SOI.
    pub fn inject(&mut self, t_prev: f64, t: f64, rho0: f64, out: &mut Vec<NewParcel>) {
        self.n_injections += 1;
        let soi = self.settings.soi;
        if t < soi {
            self.time_step0 = t;
            return;
        }
        let t0 = self.time_step0 - soi;
        let t1 = t - soi;
        self.time_step0 = t;
        if !(t0 <= 0.0 && t1 > 0.0) || self.located.is_empty() {
            return;
        }
        let time_inj = soi.max(t_prev);
        let n = self.located.len();
        for k in 0..n {
            let d = self.diameters[k];
            let v = PI * d * d * d / 6.0;
            let n_particle = match self.settings.basis {
                ParcelBasis::Fixed(np) => np,
                ParcelBasis::Mass => self.settings.mass_total / rho0 / (n as f64 * v),
                ParcelBasis::Number => self.settings.mass_total / (rho0 * self.volume_total),
            };
            if n_particle < self.settings.min_particles_per_parcel {
                continue;
            }
            self.mass_injected += n_particle * rho0 * v;
            self.parcels_added += 1;
            out.push(NewParcel {
                at: self.located[k],
                u: self.settings.u0,
                d,
                rho: rho0,
                n_particle,
                time_inj,
                type_id: self.settings.injector_id,
            });
        }
    }
}
