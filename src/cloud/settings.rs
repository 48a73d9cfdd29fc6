//! `constant/<cloud>Properties` read once into typed settings, with MPPICFoam v1912's keywords.
//!
//! Models that v1912 knows but coarsefoam does not implement yet are refused with an error that says
//! so and lists what is available, rather than being ignored.

use crate::case::Case;
use crate::foam::{self, Dict, FoamError, FoamResult, Pos, Value};

use super::carrier::coupling::SourceTerms;
pub use super::carrier::interpolation::Interpolation;
use super::carrier::interpolation::InterpolationSchemes;
pub use super::forces::ForceModel as Force;
use super::injection::distribution::SizeDistribution;

/// Velocity integration (`integrationSchemes { U ...; }`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integration {
    /// Implicit Euler on the linear drag term.
    Euler,
    /// Exact exponential for constant coefficients.
    Analytical,
}

/// What a patch does to a parcel that hits it (`localInteraction`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Interaction {
    /// Reflect the normal velocity with restitution `e`, reduce the tangential by `mu`.
    Rebound {
        /// Coefficient of restitution.
        e: f64,
        /// Tangential friction factor.
        mu: f64,
    },
    /// Stop and deactivate the parcel.
    Stick,
    /// Remove the parcel (counted as escaped).
    Escape,
    /// No model: the generic patch handling (walls keep, others remove).
    None,
}

/// `patchInteractionModel`.
#[derive(Clone, Debug, PartialEq)]
pub enum PatchInteraction {
    /// `localInteraction`: per patch (names or regular expressions), in the order given.
    Local(Vec<(String, Interaction)>),
    /// `standardWallInteraction`: one interaction for every wall patch.
    StandardWall(Interaction),
    /// `none`.
    None,
}

impl PatchInteraction {
    /// The index of the first `localInteraction` entry whose name (an anchored regular expression, as
    /// in OpenFOAM) matches `name`.
    pub fn entry_for(&self, name: &str) -> Option<usize> {
        match self {
            PatchInteraction::Local(v) => v
                .iter()
                .position(|(p, _)| crate::foam::value::pattern_matches(p, name)),
            _ => None,
        }
    }

    /// The interaction for a patch name: the first matching entry of a local list, the wall
    /// interaction for walls, else `None`.
    pub fn for_patch(&self, name: &str, is_wall: bool) -> Interaction {
        match self {
            PatchInteraction::Local(v) => {
                self.entry_for(name).map_or(Interaction::None, |k| v[k].1)
            }
            PatchInteraction::StandardWall(i) if is_wall => *i,
            PatchInteraction::None | PatchInteraction::StandardWall(_) => Interaction::None,
        }
    }
}

/// How parcels get their `nParticle` (`parcelBasisType`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParcelBasis {
    /// `fixed`: every parcel carries `nParticle` particles.
    Fixed(f64),
    /// `mass`: from `massTotal`.
    Mass,
    /// `number`: from `massTotal` and the total volume.
    Number,
}

/// Where and how an injector injects.
#[derive(Clone, Debug, PartialEq)]
pub enum InjectorKind {
    /// `manualInjection`: parcels at the points of `positionsFile`, once, at SOI.
    Manual {
        /// The points (m), in file order.
        positions: Vec<[f64; 3]>,
        /// The file they came from.
        file: std::path::PathBuf,
        /// Skip points outside the mesh instead of failing.
        ignore_out_of_bounds: bool,
    },
    /// `patchInjection`: random points on a patch at `parcelsPerSecond` for `duration`.
    Patch {
        /// The patch name.
        patch: String,
        /// Parcels per second.
        parcels_per_second: f64,
        /// Injection duration (s).
        duration: f64,
        /// Flow-rate profile: `(t, value)` points; one point means constant.
        flow_rate: Vec<(f64, f64)>,
    },
}

/// One injector of `injectionModels`.
#[derive(Clone, Debug)]
pub struct Injector {
    /// The injector's name (the dictionary key).
    pub name: String,
    /// Where and how.
    pub kind: InjectorKind,
    /// Start of injection (s).
    pub soi: f64,
    /// `massTotal` (kg).
    pub mass_total: f64,
    /// `parcelBasisType`.
    pub basis: ParcelBasis,
    /// `U0` (m/s).
    pub u0: [f64; 3],
    /// Diameters.
    pub size: SizeDistribution,
    /// `minParticlesPerParcel` (default 1).
    pub min_particles_per_parcel: f64,
    /// `injectorID` (default -1): the `typeId` given to its parcels.
    pub injector_id: i64,
    /// Where the dictionary was.
    pub pos: Pos,
}

/// The typed content of `<cloud>Properties`.
#[derive(Clone, Debug)]
pub struct CloudSettings {
    /// The cloud's name (`kinematicCloud`).
    pub name: String,
    /// `solution.active`.
    pub active: bool,
    /// `solution.coupled`: the parcels act on the carrier.
    pub coupled: bool,
    /// `solution.transient`.
    pub transient: bool,
    /// `solution.cellValueSourceCorrection`.
    pub cell_value_source_correction: bool,
    /// `solution.maxCo` (default 0.3): the largest fraction of a cell a parcel crosses per sub-step.
    pub max_co: f64,
    /// `solution.interpolationSchemes`, per carrier field name.
    pub interpolation: InterpolationSchemes,
    /// `solution.integrationSchemes.U`.
    pub integration: Integration,
    /// `solution.averagingMethod`, if given (required for MPPIC clouds).
    pub averaging_method: Option<String>,
    /// `constantProperties.rho0` (kg/m^3).
    pub rho0: f64,
    /// `constantProperties.alphaMax`, if given.
    pub alpha_max: Option<f64>,
    /// `constantProperties.rhoMin` (default 1e-15).
    pub rho_min: f64,
    /// `constantProperties.parcelTypeId` (default -1).
    pub parcel_type_id: i64,
    /// Particle forces.
    pub forces: Vec<Force>,
    /// `subModels.particleForces` as parsed (empty if absent): where an error about a force's
    /// entry points to, without reading the file again.
    pub forces_dict: Dict,
    /// Injectors, in dictionary order.
    pub injectors: Vec<Injector>,
    /// `patchInteractionModel`.
    pub interaction: PatchInteraction,
    /// The MPPIC packing, damping and isotropy models.
    pub mppic: super::mppic::models::MppicSettings,
    /// CoarseMP-PIC's smoothing of the particle volume fraction (`coarseGraining`, optional).
    pub coarse: crate::coarse::CoarseGrainingSettings,
    /// `solution.sourceTerms`, parsed with the rest; only an active two-way coupled cloud needs
    /// it, so its error (a missing or bad entry) is kept for the run to raise when it does.
    pub source_terms: FoamResult<SourceTerms>,
}

fn err(pos: &Pos, msg: impl Into<String>) -> FoamError {
    FoamError::at(pos, msg)
}

fn pos_of(d: &Dict, key: &str) -> Pos {
    d.get(key).map_or_else(|| d.pos.clone(), |e| e.pos.clone())
}

/// Reads a word-valued model selection and refuses values outside `available`, naming `known`
/// (v1912 models not implemented yet) separately.
fn model<'a>(d: &'a Dict, key: &str, available: &[&str], known: &[&str]) -> FoamResult<&'a str> {
    let w = d.word(key)?;
    if available.contains(&w) {
        return Ok(w);
    }
    let pos = pos_of(d, key);
    if known.contains(&w) {
        return Err(err(
            &pos,
            format!(
                "{key} '{w}' is a v1912 model that coarsefoam does not implement yet; available: {}",
                available.join(" ")
            ),
        ));
    }
    Err(err(
        &pos,
        format!("unknown {key} '{w}'; accepted: {}", available.join(" ")),
    ))
}

fn interaction_of(d: &Dict) -> FoamResult<Interaction> {
    let ty = d.word("type")?;
    Ok(match ty {
        "rebound" => Interaction::Rebound {
            e: d.scalar_or("e", 1.0)?,
            mu: d.scalar_or("mu", 0.0)?,
        },
        "stick" => Interaction::Stick,
        "escape" => Interaction::Escape,
        "none" => Interaction::None,
        other => {
            return Err(err(
                &pos_of(d, "type"),
                format!("unknown interaction type '{other}'; accepted: rebound stick escape none"),
            ));
        }
    })
}

/// v1912 particle forces that the forces module does not read.
const FORCES_V1912_UNREAD: &[&str] = &["SaffmanMeiLiftForce", "TomiyamaLift", "paramagnetic"];

impl CloudSettings {
    /// Reads `constant/<name>Properties` of `case`.
    pub fn read(case: &Case, name: &str) -> FoamResult<CloudSettings> {
        let f = foam::read_file(&case.constant(&format!("{name}Properties")))?;
        Self::from_dict(&f.body, case, name)
    }

    /// Interprets the dictionary; `case` resolves `positionsFile` and gives fvSolution (the
    /// implicit packing model's solver).
    pub fn from_dict(d: &Dict, case: &Case, name: &str) -> FoamResult<CloudSettings> {
        let sol = d.dict("solution")?;
        let active = sol.switch("active")?;
        let coupled = if active {
            sol.switch("coupled")?
        } else {
            sol.switch_or("coupled", false)?
        };
        let cvsc = if active {
            sol.switch("cellValueSourceCorrection")?
        } else {
            sol.switch_or("cellValueSourceCorrection", false)?
        };
        let max_co = sol.scalar_or("maxCo", 0.3)?;
        if !(max_co > 0.0 && max_co <= 1.0) {
            return Err(err(
                &pos_of(sol, "maxCo"),
                format!("solution.maxCo must be in (0, 1], found {max_co}"),
            ));
        }
        // One parser for the schemes: the interpolation module's, whose `get` also names the
        // dictionary when a carrier field has no entry.
        let interpolation = match sol.opt_dict("interpolationSchemes")? {
            Some(is) => InterpolationSchemes::read(is)?,
            None if active => return Err(sol.missing("interpolationSchemes")),
            None => InterpolationSchemes::default(),
        };
        let integration = match sol.opt_dict("integrationSchemes")? {
            Some(is) => match model(is, "U", &["Euler", "analytical"], &[])? {
                "analytical" => Integration::Analytical,
                _ => Integration::Euler,
            },
            None if active => return Err(sol.missing("integrationSchemes")),
            None => Integration::Euler,
        };
        let averaging_method = match sol.get("averagingMethod") {
            Some(_) => {
                Some(model(sol, "averagingMethod", &["basic", "dual", "moment"], &[])?.to_string())
            }
            None => None,
        };

        let cp = d.dict("constantProperties")?;
        let rho0 = cp.scalar("rho0")?;
        if !(rho0 > 0.0 && rho0.is_finite()) {
            return Err(err(
                &pos_of(cp, "rho0"),
                format!("rho0 must be a positive density, found {rho0}"),
            ));
        }
        let alpha_max = match cp.get("alphaMax") {
            Some(_) => {
                let a = cp.scalar("alphaMax")?;
                if !(a > 0.0 && a <= 1.0) {
                    return Err(err(
                        &pos_of(cp, "alphaMax"),
                        format!("alphaMax must be in (0, 1], found {a}"),
                    ));
                }
                Some(a)
            }
            None => None,
        };

        let sub = d.dict("subModels")?;
        let mut forces = Vec::new();
        let forces_dict = sub
            .opt_dict("particleForces")?
            .cloned()
            .unwrap_or_else(|| Dict::new(sub.pos.clone()));
        if let Some(pf) = sub.opt_dict("particleForces")? {
            // Every v1912 force is read and checked (coefficients, `alphac`) by the forces module;
            // the v1912 forces coarsefoam does not have are refused at their entry.
            for e in &pf.entries {
                let k = e.key.as_str();
                if FORCES_V1912_UNREAD.contains(&k) {
                    return Err(err(
                        &e.pos,
                        format!(
                            "particle force '{k}' is a v1912 model that coarsefoam does not implement; accepted: {}",
                            super::forces::FORCE_NAMES.join(", ")
                        ),
                    ));
                }
            }
            forces = super::forces::read_particle_forces(pf)?;
        }

        let mut injectors = Vec::new();
        if let Some(im) = sub.opt_dict("injectionModels")? {
            for e in &im.entries {
                let Value::Dict(id) = &e.value else {
                    return Err(err(
                        &e.pos,
                        format!("injection model '{}' must be a dictionary", e.key.as_str()),
                    ));
                };
                injectors.push(Self::injector(e.key.as_str(), id, case)?);
            }
        }

        let interaction = match model(
            sub,
            "patchInteractionModel",
            &["localInteraction", "standardWallInteraction", "none"],
            &["rebound", "multiInteraction", "MultiInteraction"],
        )? {
            "localInteraction" => {
                let c = sub.dict("localInteractionCoeffs")?;
                let e = c.require("patches")?;
                let items = e
                    .stream()?
                    .first()
                    .and_then(|i| i.as_list())
                    .map(|l| l.items())
                    .ok_or_else(|| err(&e.pos, "'patches' must be a list of name { type ...; }"))?;
                let mut v = Vec::new();
                let mut it = items.iter();
                while let Some(n) = it.next() {
                    let (Some(name), Some(foam::Item::Dict(pd))) = (n.as_word(), it.next()) else {
                        return Err(err(
                            &e.pos,
                            "'patches' must be a list of name { type ...; }",
                        ));
                    };
                    v.push((name.to_string(), interaction_of(pd)?));
                }
                PatchInteraction::Local(v)
            }
            "standardWallInteraction" => {
                let c = sub.dict("standardWallInteractionCoeffs")?;
                PatchInteraction::StandardWall(interaction_of(c)?)
            }
            _ => PatchInteraction::None,
        };

        for (key, available, known) in [
            (
                "dispersionModel",
                &["none"][..],
                &["stochasticDispersionRAS", "gradientDispersionRAS"][..],
            ),
            ("heatTransferModel", &["none"], &["RanzMarshall"]),
            ("surfaceFilmModel", &["none"], &["standardSurfaceFilmModel"]),
            ("stochasticCollisionModel", &["none"], &[]),
            ("collisionModel", &["none"], &["pairCollision"]),
        ] {
            if sub.contains(key) {
                model(sub, key, available, known)?;
            }
        }

        // An MPPIC cloud (it names the MPPIC sub-models) builds its averages in every step's tracking
        // data, so v1912 stops without `averagingMethod`; say so before the run rather than at it.
        if active && averaging_method.is_none() && sub.contains("packingModel") {
            return Err(err(
                &sol.pos,
                "solution.averagingMethod is required for an MPPIC cloud (subModels has packingModel); \
                 accepted: basic, dual, moment",
            ));
        }

        let mppic = super::mppic::models::MppicSettings::read(sub, name, case)?;
        let coarse = crate::coarse::CoarseGrainingSettings::read(d)?;
        let source_terms = SourceTerms::read(sol);
        Ok(CloudSettings {
            coarse,
            source_terms,
            name: name.to_string(),
            active,
            coupled,
            transient: sol.switch_or("transient", false)?,
            cell_value_source_correction: cvsc,
            max_co,
            interpolation,
            integration,
            averaging_method,
            rho0,
            alpha_max,
            rho_min: cp.scalar_or("rhoMin", 1e-15)?,
            parcel_type_id: cp.label_or("parcelTypeId", -1)?,
            forces,
            forces_dict,
            injectors,
            interaction,
            mppic,
        })
    }

    fn injector(name: &str, d: &Dict, case: &Case) -> FoamResult<Injector> {
        let ty = model(
            d,
            "type",
            &["manualInjection", "patchInjection"],
            &[
                "coneInjection",
                "coneNozzleInjection",
                "fieldActivatedInjection",
                "inflationInjection",
                "kinematicLookupTableInjection",
                "cellZoneInjection",
            ],
        )?;
        let basis = match model(d, "parcelBasisType", &["fixed", "mass", "number"], &[])? {
            "fixed" => {
                let n = d.scalar("nParticle")?;
                if n.is_nan() || n <= 0.0 {
                    return Err(err(
                        &pos_of(d, "nParticle"),
                        format!("nParticle must be positive, found {n}"),
                    ));
                }
                ParcelBasis::Fixed(n)
            }
            "mass" => ParcelBasis::Mass,
            _ => ParcelBasis::Number,
        };
        let size = match d.opt_dict("sizeDistribution")? {
            Some(s) => SizeDistribution::from_dict(s)?,
            None => {
                return Err(err(
                    &d.pos,
                    format!("injection model '{name}' needs a sizeDistribution dictionary"),
                ));
            }
        };
        let kind = match ty {
            "manualInjection" => {
                let fname = d.word("positionsFile")?;
                let file = case.constant(fname);
                let pf = foam::read_file(&file)?;
                let list = pf.items.iter().find_map(|i| i.as_list()).ok_or_else(|| {
                    FoamError::file(&file, "positionsFile must hold a list of points (x y z)")
                })?;
                let data = list.to_tuples(3).ok_or_else(|| {
                    FoamError::file(&file, "positionsFile must hold a list of points (x y z)")
                })?;
                InjectorKind::Manual {
                    positions: data.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
                    file,
                    ignore_out_of_bounds: d.switch_or("ignoreOutOfBounds", false)?,
                }
            }
            _ => {
                let profile = d.require("flowRateProfile")?;
                let flow_rate = match profile.stream()? {
                    [foam::Item::Word(w), v] if w == "constant" => {
                        vec![(
                            0.0,
                            v.as_f64().ok_or_else(|| {
                                err(&profile.pos, "flowRateProfile constant needs a number")
                            })?,
                        )]
                    }
                    [foam::Item::Word(w), foam::Item::List(l)] if w == "table" => {
                        let t = l.to_tuples(2).ok_or_else(|| {
                            err(&profile.pos, "flowRateProfile table needs ((t value) ...)")
                        })?;
                        t.chunks_exact(2).map(|c| (c[0], c[1])).collect()
                    }
                    [v] if v.as_f64().is_some() => vec![(0.0, v.as_f64().unwrap_or(0.0))],
                    _ => {
                        return Err(err(
                            &profile.pos,
                            "flowRateProfile: accepted: constant <value>, table ((t value) ...)",
                        ));
                    }
                };
                InjectorKind::Patch {
                    patch: d
                        .word("patch")
                        .or_else(|_| d.word("patchName"))?
                        .to_string(),
                    parcels_per_second: d.scalar("parcelsPerSecond")?,
                    duration: d.scalar("duration")?,
                    flow_rate,
                }
            }
        };
        Ok(Injector {
            name: name.to_string(),
            kind,
            soi: d.scalar("SOI")?,
            mass_total: d.scalar("massTotal")?,
            basis,
            u0: d.vector("U0")?,
            size,
            min_particles_per_parcel: d.scalar_or("minParticlesPerParcel", 1.0)?,
            injector_id: d.label_or("injectorID", -1)?,
            pos: d.pos.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn reads_the_thrown_bead_case() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/thrown-bead");
        let case = Case::read(&dir).unwrap();
        let s = CloudSettings::read(&case, "kinematicCloud").unwrap();
        assert!(s.active && !s.coupled);
        assert_eq!(s.forces, vec![Force::Gravity]);
        assert_eq!(s.rho0, 2600.0);
        assert_eq!(s.injectors.len(), 1);
        let InjectorKind::Manual { positions, .. } = &s.injectors[0].kind else {
            panic!()
        };
        assert_eq!(positions, &vec![[0.05, 0.15, 0.5]]);
        assert_eq!(s.injectors[0].u0, [0.5, 0.0, 0.0]);
        assert_eq!(
            s.interaction.for_patch("floor", true),
            Interaction::Rebound { e: 0.9, mu: 0.0 }
        );
        assert_eq!(s.interaction.for_patch("nowhere", true), Interaction::None);
    }

    /// A minimal cloud with `forces` as the body of `particleForces` (from line 4 of the text).
    fn with_forces(forces: &str) -> FoamResult<CloudSettings> {
        let text = format!(
            "solution {{ active true; coupled true; transient yes; cellValueSourceCorrection off; \
             maxCo 0.3; interpolationSchemes {{ U cell; }} integrationSchemes {{ U Euler; }} }}\n\
             constantProperties {{ rho0 2600; }}\n\
             subModels {{ patchInteractionModel none; particleForces {{\n{forces}\n}} }}\n"
        );
        let f = foam::parse_str(&text, Some(Path::new("cloudProperties")))?;
        CloudSettings::from_dict(
            &f.body,
            &Case::without_control(Path::new("no-case"))?,
            "kinematicCloud",
        )
    }

    fn from_text(text: &str) -> FoamResult<CloudSettings> {
        let f = foam::parse_str(text, Some(Path::new("cloudProperties")))?;
        CloudSettings::from_dict(
            &f.body,
            &Case::without_control(Path::new("no-case"))?,
            "kinematicCloud",
        )
    }

    const SOLUTION: &str = "solution\n{ active true; coupled true; transient yes; \
        cellValueSourceCorrection off; maxCo 0.3; interpolationSchemes { U cell; } \
        integrationSchemes { U Euler; } AVERAGING }\n";

    #[test]
    fn an_mppic_cloud_without_averaging_method_is_an_error_at_solution() {
        let sub = "constantProperties { rho0 2600; }\nsubModels { patchInteractionModel none; \
                   packingModel none; }\n";
        let text = SOLUTION.replace("AVERAGING", "") + sub;
        let e = from_text(&text).unwrap_err().to_string();
        assert!(e.starts_with("cloudProperties:2:1:"), "{e}");
        assert!(e.contains("averagingMethod is required"), "{e}");
        let ok = SOLUTION.replace("AVERAGING", "averagingMethod dual;") + sub;
        assert_eq!(
            from_text(&ok).unwrap().averaging_method.as_deref(),
            Some("dual")
        );
        let bad = SOLUTION.replace("AVERAGING", "averagingMethod mean;") + sub;
        let e = from_text(&bad).unwrap_err().to_string();
        assert!(e.contains("averagingMethod") && e.contains("mean"), "{e}");
    }

    #[test]
    fn alpha_max_above_one_is_an_error_at_its_line() {
        let text = SOLUTION.replace("AVERAGING", "")
            + "constantProperties\n{\n    rho0 2600;\n    alphaMax 1.2;\n}\n\
               subModels { patchInteractionModel none; }\n";
        let e = from_text(&text).unwrap_err().to_string();
        assert!(e.starts_with("cloudProperties:6:"), "{e}");
        assert!(e.contains("alphaMax must be in (0, 1], found 1.2"), "{e}");
    }

    #[test]
    fn interpolation_schemes_are_read_by_the_interpolation_module() {
        let s = with_forces("gravity;").unwrap();
        assert_eq!(s.interpolation.get("U").unwrap(), Interpolation::Cell);
        let e = s.interpolation.get("rho").unwrap_err().to_string();
        assert!(e.contains("no entry for 'rho'"), "{e}");
    }

    #[test]
    fn gravity_is_read_through_the_forces_module() {
        let s = with_forces("gravity;").unwrap();
        assert_eq!(s.forces, vec![Force::Gravity]);
    }

    #[test]
    fn every_v1912_force_is_accepted() {
        let s = with_forces(
            "gravity;\nsphereDrag;\nWenYuDrag { alphac alpha.air; }\npressureGradient { U U.air; }",
        )
        .unwrap();
        assert_eq!(s.forces.len(), 4);
        assert_eq!(s.forces[0], Force::Gravity);
    }

    #[test]
    fn a_drag_model_without_alphac_is_an_error() {
        let e = with_forces("WenYuDrag { }").unwrap_err().to_string();
        assert!(e.contains("alphac"), "{e}");
    }

    #[test]
    fn unread_v1912_forces_and_unknown_names_are_refused() {
        let e = with_forces("TomiyamaLift;").unwrap_err().to_string();
        assert!(e.contains("v1912 model") && e.contains("sphereDrag"), "{e}");
        let e = with_forces("magic;").unwrap_err().to_string();
        assert!(e.contains("unknown particle force `magic`"), "{e}");
    }
}
