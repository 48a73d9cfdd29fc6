//! The scene: what a case needs, decided once before the time loop and printed, so that only what is
//! needed runs (no fluid solve for a bead in still air without drag, no smoothing where all particles
//! are smaller than the cells, no packing model in a dilute cloud).

use std::fmt;
use std::path::Path;

pub use crate::case::Carrier;
use crate::case::Case;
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

/// How the parcels move through a step.
#[derive(Clone, Debug, PartialEq)]
pub enum Forcing {
    /// Through `cloud::evolve` with the carrier's values at the parcels: the carrier is solved, or
    /// a force other than gravity reads the (frozen) carrier. The reason.
    Carrier(String),
    /// Gravity alone acts: the parcels move without the carrier's values.
    GravityOnly,
}

/// Whether the cloud acts back on the carrier.
#[derive(Clone, Debug, PartialEq)]
pub enum Coupling {
    /// Two-way: the cloud's momentum sources enter the carrier's momentum equation.
    TwoWay,
    /// One-way (no momentum source), with the reason.
    OneWay(String),
}

/// Which cloud model the case runs.
#[derive(Clone, Debug, PartialEq)]
pub enum CloudModel {
    /// MPPIC (v1912's MPPICCloud), with the reason: the application, or an averaging method.
    Mppic(String),
    /// The kinematic cloud without MPPIC's cloud averages.
    Kinematic,
}

/// Coarse graining of the particle fields.
#[derive(Clone, Debug, PartialEq)]
pub enum Smoothing {
    /// Needed, with the reason.
    Needed(String),
    /// Not needed, with the reason.
    NotNeeded(String),
}

impl Smoothing {
    /// True if the scene asks for coarse graining.
    pub fn needed(&self) -> bool {
        matches!(self, Smoothing::Needed(_))
    }
}

/// The decisions for a case, each made once with its reason; the run reads them.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The carrier phase.
    pub carrier: CarrierMode,
    /// Whether the cloud is active, and why not.
    pub cloud: Result<String, String>,
    /// How the parcels move.
    pub forcing: Forcing,
    /// Whether the cloud acts on the carrier.
    pub coupling: Coupling,
    /// MPPIC or kinematic.
    pub model: CloudModel,
    /// Coarse graining of the particle fields: needed or not, and why.
    pub coarse_graining: Smoothing,
    /// The packing model: needed or not.
    pub packing: Result<String, String>,
    /// The largest particle diameter of the run (m): the injectors' largest and the start
    /// parcels'; 0 without particles. Coarse graining's bandwidth scales with it.
    pub d_max: f64,
}

impl Scene {
    /// True if the carrier is solved (with the cloud, or alone).
    pub fn carrier_solved(&self) -> bool {
        matches!(self.carrier, CarrierMode::Solve(_))
    }

    /// True if the parcels move through the forces with the carrier's values.
    pub fn forced(&self) -> bool {
        matches!(self.forcing, Forcing::Carrier(_))
    }

    /// True if the cloud's momentum sources act on the carrier.
    pub fn coupled(&self) -> bool {
        self.coupling == Coupling::TwoWay
    }

    /// True for an MPPIC cloud.
    pub fn is_mppic(&self) -> bool {
        matches!(self.model, CloudModel::Mppic(_))
    }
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
    /// Decides what the case needs (its application, carrier and start fields are the case's).
    /// `min_cell_size` is the cube root of the smallest cell volume (m), `start_d_max` the largest
    /// diameter of the parcels in the start time's files (m; 0 if none).
    pub fn decide(
        the_case: &Case,
        cloud: Option<&CloudSettings>,
        min_cell_size: f64,
        start_d_max: f64,
    ) -> FoamResult<Scene> {
        let case = the_case.root.as_path();
        let start_dir = the_case.start_name.as_str();
        let application = the_case.control.application.as_deref();
        let carrier = &the_case.transport;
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
            Smoothing::NotNeeded("no particles".to_string())
        } else if method == Method::None {
            Smoothing::NotNeeded(format!(
                "coarseGraining.method none (d_max/dx_min = {ratio:.3})"
            ))
        } else if method == Method::Diffusion {
            Smoothing::Needed(format!(
                "coarseGraining.method diffusion; particles up to {ratio:.3} cells across"
            ))
        } else if !coupled {
            Smoothing::NotNeeded(format!(
                "one-way cloud: particle volume fractions do not act on the fluid (d_max/dx_min = {ratio:.3})"
            ))
        } else if ratio < 1.0 {
            Smoothing::NotNeeded(format!(
                "all particles are smaller than the cells (d_max/dx_min = {ratio:.3})"
            ))
        } else {
            Smoothing::Needed(format!("particles up to {ratio:.3} cells across"))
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
        let forcing = forcing(&carrier_mode, cloud);
        let coupling = if coupled {
            Coupling::TwoWay
        } else if cloud.is_some_and(|c| c.coupled) {
            Coupling::OneWay("the cloud is not active".into())
        } else {
            Coupling::OneWay("solution.coupled false".into())
        };
        let model = if application == Some("MPPICFoam") {
            CloudModel::Mppic("application MPPICFoam".into())
        } else if let Some(a) = cloud.and_then(|c| c.averaging_method.as_deref()) {
            CloudModel::Mppic(format!("solution.averagingMethod {a}"))
        } else {
            CloudModel::Kinematic
        };
        Ok(Scene {
            carrier: carrier_mode,
            cloud: cloud_state,
            forcing,
            coupling,
            model,
            coarse_graining,
            packing,
            d_max,
        })
    }
}

/// How the parcels move: through the forces with the carrier's values when the carrier is solved
/// or a force other than gravity reads it, else under gravity alone.
fn forcing(carrier: &CarrierMode, cloud: Option<&CloudSettings>) -> Forcing {
    if let CarrierMode::Solve(_) = carrier {
        return Forcing::Carrier("the carrier is solved".into());
    }
    let read = cloud
        .map(|c| {
            c.forces
                .iter()
                .filter(|f| **f != crate::cloud::settings::Force::Gravity)
                .map(|f| format!("{f:?}"))
                .collect::<Vec<_>>()
        })
        .unwrap_or_default();
    if read.is_empty() {
        Forcing::GravityOnly
    } else {
        Forcing::Carrier(format!("{} read the frozen carrier", read.join(", ")))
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
            Smoothing::Needed(s) => writeln!(f, "    coarse graining: needed ({s})")?,
            Smoothing::NotNeeded(s) => {
                writeln!(f, "    coarse graining: not needed ({s}) - skipped")?
            }
        }
        match &self.packing {
            Ok(s) => writeln!(f, "    packing: {s}"),
            Err(s) => writeln!(f, "    packing: not needed ({s}) - skipped"),
        }
    }
}
