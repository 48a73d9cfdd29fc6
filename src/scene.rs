//! The scene: what a case needs, decided once before the time loop and printed, so that only what is
//! needed runs (no fluid solve for a bead in still air without drag, no smoothing where all particles
//! are smaller than the cells, no packing model in a dilute cloud).

use std::fmt;
use std::path::Path;

pub use crate::case::Carrier;
use crate::cloud::settings::CloudSettings;
use crate::coarse::Method;
use crate::foam::{self, FoamError, FoamResult, Item};

/// What to do with the carrier phase.
#[derive(Clone, Debug, PartialEq)]
pub enum CarrierMode {
    /// The fluid stays as it is: nothing drives it and the cloud does not act on it.
    Frozen(String),
    /// The fluid must be solved.
    Solve(String),
}

/// The decisions for a case.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The carrier phase.
    pub carrier: CarrierMode,
    /// Whether the cloud is active, and why not.
    pub cloud: Result<String, String>,
    /// Coarse graining of the particle fields: needed or not, and why.
    pub coarse_graining: Result<String, String>,
    /// The packing model: needed or not.
    pub packing: Result<String, String>,
    /// The largest particle diameter of the run (m): the injectors' largest and the start
    /// parcels'; 0 without particles. Coarse graining's bandwidth scales with it.
    pub d_max: f64,
}

/// True if a `U` field file says the fluid starts at rest and no boundary moves it.
fn fluid_at_rest(case: &Path, start: &str, name: &str) -> FoamResult<Result<(), String>> {
    let path = case.join(start).join(name);
    let f = foam::read_file(&path)?;
    let zero = |s: &[Item]| match s {
        [Item::Word(u), v] if u == "uniform" => {
            foam::value::item_vector(v).is_some_and(|x| x == [0.0, 0.0, 0.0])
        }
        _ => false,
    };
    if !zero(f.body.stream("internalField")?) {
        return Ok(Err(format!("{name} is not uniformly zero at the start")));
    }
    if let Some(bf) = f.body.opt_dict("boundaryField")? {
        for e in &bf.entries {
            let Some(p) = e.as_dict() else { continue };
            let ty = p.word("type")?;
            let still = match ty {
                "noSlip" | "slip" | "zeroGradient" | "symmetry" | "symmetryPlane" | "empty"
                | "wedge" | "cyclic" => true,
                "fixedValue" => p.stream("value").is_ok_and(zero),
                _ => false,
            };
            if !still {
                return Ok(Err(format!(
                    "patch '{}' of {name} has type {ty}, which can drive the flow",
                    e.key.as_str()
                )));
            }
        }
    }
    Ok(Ok(()))
}

/// Why the pressure or a source can move a fluid that starts at rest: a pressure difference between
/// fixed-value boundaries, a non-uniform start pressure, or `fvOptions` sources. `None` if none applies
/// (a case without a pressure file has nothing to say).
fn fluid_driven(case: &Path, start: &str) -> FoamResult<Option<String>> {
    for dir in ["constant", "system"] {
        let f = case.join(dir).join("fvOptions");
        if f.exists() || f.with_extension("gz").exists() {
            return Ok(Some(format!("{dir}/fvOptions adds sources to the fluid")));
        }
    }
    let path = case.join(start).join("p");
    if !path.exists() && !case.join(start).join("p.gz").exists() {
        return Ok(None);
    }
    let f = foam::read_file(&path)?;
    let uniform = |s: &[Item]| match s {
        [Item::Word(u), v] if u == "uniform" => v.as_f64(),
        _ => None,
    };
    let Some(p0) = uniform(f.body.stream("internalField")?) else {
        return Ok(Some("p is not uniform at the start".into()));
    };
    if let Some(bf) = f.body.opt_dict("boundaryField")? {
        for e in &bf.entries {
            let Some(d) = e.as_dict() else { continue };
            let ty = d.word("type")?;
            let passive = matches!(
                ty,
                "zeroGradient"
                    | "fixedFluxPressure"
                    | "calculated"
                    | "symmetry"
                    | "symmetryPlane"
                    | "empty"
                    | "wedge"
                    | "cyclic"
                    | "extrapolatedCalculated"
            );
            if passive {
                continue;
            }
            let same = d.stream("value").ok().and_then(uniform) == Some(p0);
            if !(ty == "fixedValue" && same) {
                return Ok(Some(format!(
                    "patch '{}' of p ({ty}) holds a pressure other than the start value {p0}",
                    e.key.as_str()
                )));
            }
        }
    }
    Ok(None)
}

impl Scene {
    /// Decides what the case needs. `min_cell_size` is the cube root of the smallest cell volume
    /// (m), `start_d_max` the largest diameter of the parcels in the start time's files (m; 0 if
    /// none).
    pub fn decide(
        case: &Path,
        start_dir: &str,
        carrier: &Carrier,
        cloud: Option<&CloudSettings>,
        min_cell_size: f64,
        start_d_max: f64,
    ) -> FoamResult<Scene> {
        let u_name = carrier.field("U");
        let coupled = cloud.is_some_and(|c| c.active && c.coupled);
        // A force other than gravity reads the carrier; in the DPMFoam form the carrier moves with
        // the cloud's volume fraction even one-way, so it is solved.
        let reads_carrier = carrier.phase.is_some()
            && cloud.is_some_and(|c| {
                c.active
                    && c.forces
                        .iter()
                        .any(|f| *f != crate::cloud::settings::Force::Gravity)
            });
        let carrier_mode = if coupled {
            CarrierMode::Solve("the cloud is two-way coupled".into())
        } else if reads_carrier {
            CarrierMode::Solve(
                "the particle forces read the carrier, which the cloud's volume fraction moves \
                 (one-way: no momentum source)"
                    .into(),
            )
        } else {
            match fluid_at_rest(case, start_dir, &u_name)? {
                Ok(()) => match fluid_driven(case, start_dir)? {
                    None => CarrierMode::Frozen(format!(
                        "{u_name} starts at rest, no boundary or source drives it and the cloud is one-way"
                    )),
                    Some(why) => CarrierMode::Solve(why),
                },
                Err(why) => CarrierMode::Solve(why),
            }
        };
        let cloud_state = match cloud {
            None => Err("no cloud properties".to_string()),
            Some(c) if !c.active => Err(format!("{} is not active", c.name)),
            Some(c) => Ok(format!(
                "{}: {} injector(s), forces: {}",
                c.name,
                c.injectors.len(),
                if c.forces.is_empty() {
                    "none".to_string()
                } else {
                    c.forces
                        .iter()
                        .map(|f| format!("{f:?}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                }
            )),
        };
        let d_max = cloud
            .map(|c| {
                c.injectors
                    .iter()
                    .map(|i| i.size.max_value())
                    .fold(start_d_max, f64::max)
            })
            .unwrap_or(0.0);
        let ratio = if min_cell_size > 0.0 {
            d_max / min_cell_size
        } else {
            f64::INFINITY
        };
        let method = cloud.map_or(Method::Auto, |c| c.coarse.method);
        let coarse_graining = if cloud_state.is_err() || d_max == 0.0 {
            Err("no particles".to_string())
        } else if method == Method::None {
            Err(format!(
                "coarseGraining.method none (d_max/dx_min = {ratio:.3})"
            ))
        } else if method == Method::Diffusion {
            Ok(format!(
                "coarseGraining.method diffusion; particles up to {ratio:.3} cells across"
            ))
        } else if !coupled {
            Err(format!(
                "one-way cloud: particle volume fractions do not act on the fluid (d_max/dx_min = {ratio:.3})"
            ))
        } else if ratio < 1.0 {
            Err(format!(
                "all particles are smaller than the cells (d_max/dx_min = {ratio:.3})"
            ))
        } else {
            Ok(format!("particles up to {ratio:.3} cells across"))
        };
        // The MPPIC correction passes run whenever the case selects them (v1912 applies them in
        // dilute clouds too).
        let packing = match cloud.filter(|c| c.active).map(|c| &c.mppic) {
            Some(m) if !m.is_none() => Ok(m.describe()),
            _ => Err("packingModel, dampingModel and isotropyModel none".to_string()),
        };
        if matches!(carrier_mode, CarrierMode::Frozen(_)) && cloud_state.is_err() {
            return Err(FoamError::msg(format!(
                "{}: nothing to compute: the fluid is at rest and there is no active cloud",
                case.display()
            )));
        }
        Ok(Scene {
            carrier: carrier_mode,
            cloud: cloud_state,
            coarse_graining,
            packing,
            d_max,
        })
    }
}

impl fmt::Display for Scene {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "Scene:")?;
        match &self.carrier {
            CarrierMode::Frozen(why) => writeln!(f, "    carrier phase: frozen ({why}) - skipped")?,
            CarrierMode::Solve(why) => writeln!(f, "    carrier phase: solved ({why})")?,
        }
        match &self.cloud {
            Ok(s) => writeln!(f, "    cloud: {s}")?,
            Err(s) => writeln!(f, "    cloud: none ({s}) - skipped")?,
        }
        match &self.coarse_graining {
            Ok(s) => writeln!(f, "    coarse graining: needed ({s})")?,
            Err(s) => writeln!(f, "    coarse graining: not needed ({s}) - skipped")?,
        }
        match &self.packing {
            Ok(s) => writeln!(f, "    packing: {s}"),
            Err(s) => writeln!(f, "    packing: not needed ({s}) - skipped"),
        }
    }
}
