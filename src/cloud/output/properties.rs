//! `uniform/lagrangian/<cloud>/<cloud>OutputProperties`: the injectors' and patch interaction's
//! counters, in v1912's layout (the file MPPICFoam restarts its injectors from).

use std::path::Path;

use crate::foam::{self, Dict, FoamError, FoamFile, FoamResult, Item};

use crate::cloud::injection::InjectorState;
use crate::cloud::motion::Fates;
use crate::cloud::mppic::packing::PassesState;
use crate::cloud::parcels::Parcels;
use crate::cloud::random::Rand48;
use crate::cloud::settings::PatchInteraction;
use crate::compat::Quirks;

fn num(x: f64) -> String {
    let mut s = String::new();
    foam::write::fmt_scalar(x, 0, &mut s);
    s
}

/// The file's body for the injectors, the patch fates (per mesh patch, summed over the patches each
/// `localInteraction` entry names) and the interaction model.
pub fn output_properties(
    cloud: &str,
    time_name: &str,
    injectors: &[InjectorState],
    fates: &Fates,
    patch_names: &[String],
    interaction: &PatchInteraction,
) -> FoamResult<FoamFile> {
    let mut text = String::from("injectionModel\n{\n");
    for inj in injectors {
        text.push_str(&format!(
            "    {} {{ volumeTotal {}; massInjected {}; nInjections {}; parcelsAddedTotal {}; timeStep0 {}; }}\n",
            inj.settings.name,
            num(inj.volume_total),
            num(inj.mass_injected),
            inj.n_injections,
            inj.parcels_added,
            num(inj.time_step0)
        ));
    }
    text.push_str("}\n");
    let escaped = fates.system_escape;
    let escaped_mass = fates.system_escape_mass;
    text.push_str(&format!(
        "patchInteractionModel\n{{\n    escapedParcels {escaped};\n    escapedMass {};\n",
        num(escaped_mass)
    ));
    if let PatchInteraction::Local(entries) = interaction {
        // One value per listed entry (each a one-injector list, as v1912 writes without
        // outputByInjectorId), summed over the mesh patches the entry's first match selects.
        let owner_of: Vec<Option<usize>> = patch_names
            .iter()
            .map(|name| interaction.entry_for(name))
            .collect();
        let per_entry = |v: &dyn Fn(usize) -> f64| -> String {
            let sums: Vec<String> = (0..entries.len())
                .map(|k| {
                    let s: f64 = (0..patch_names.len())
                        .filter(|&p| owner_of[p] == Some(k))
                        .map(v)
                        .sum();
                    format!("1({})", num(s))
                })
                .collect();
            format!("{}({})", entries.len(), sums.join(" "))
        };
        text.push_str(&format!(
            "    localInteraction\n    {{\n        nEscape {};\n        massEscape {};\n        nStick {};\n        massStick {};\n    }}\n",
            per_entry(&|p| fates.n_escape[p] as f64),
            per_entry(&|p| fates.mass_escape[p]),
            per_entry(&|p| fates.n_stick[p] as f64),
            per_entry(&|p| fates.mass_stick[p]),
        ));
    }
    text.push_str("}\n");
    let mut f = FoamFile::new(
        "dictionary",
        &format!("{cloud}OutputProperties"),
        Some(&format!("{time_name}/uniform/lagrangian/{cloud}")),
    );
    f.body = foam::parse_str(&text, None)?.body;
    Ok(f)
}

/// Name of the file, under `uniform/lagrangian/<cloud>/`, that holds what coarsefoam needs beyond
/// v1912's files to continue a run exactly: the cloud's random stream and the injectors' delayed
/// volumes. MPPICFoam ignores it.
pub const STATE_FILE: &str = "coarsefoamCloudState";

/// The values of a per-entry list such as `nEscape 2(1(3) 1(0))`, each summed over its injectors.
fn per_entry(d: &Dict, key: &str) -> FoamResult<Option<Vec<f64>>> {
    let Some(e) = d.get(key) else {
        return Ok(None);
    };
    let bad = || {
        FoamError::at(
            &e.pos,
            format!("'{key}': expected a list of per-injector lists, e.g. 2(1(0) 1(0))"),
        )
    };
    let items = e.stream()?;
    let outer = items.iter().find_map(Item::as_list).ok_or_else(bad)?;
    outer
        .items()
        .iter()
        .map(|it| {
            let inner = it.as_list().ok_or_else(bad)?;
            inner
                .items()
                .iter()
                .map(|v| v.as_f64().ok_or_else(bad))
                .sum::<FoamResult<f64>>()
        })
        .collect::<FoamResult<Vec<f64>>>()
        .map(Some)
}

/// Restores, from the start time's `<cloud>OutputProperties`, what v1912 restores at a restart: each
/// injector's `massInjected`, `nInjections`, `parcelsAddedTotal` and `timeStep0`, and the patch
/// fates (`escapedParcels`, `escapedMass`, the `localInteraction` lists; an entry's counts go to the
/// first mesh patch it selects). Returns false when the file is absent (a fresh start).
pub fn read_output_properties(
    time_dir: &Path,
    cloud: &str,
    injectors: &mut [InjectorState],
    fates: &mut Fates,
    patch_names: &[String],
    interaction: &PatchInteraction,
) -> FoamResult<bool> {
    let path = time_dir.join(format!(
        "uniform/lagrangian/{cloud}/{cloud}OutputProperties"
    ));
    if !path.exists() && !path.with_extension("gz").exists() {
        return Ok(false);
    }
    let f = foam::read_file(&path)?;
    if let Some(im) = f.body.opt_dict("injectionModel")? {
        for inj in injectors.iter_mut() {
            let Some(d) = im.opt_dict(&inj.settings.name)? else {
                continue;
            };
            inj.mass_injected = d.scalar_or("massInjected", 0.0)?;
            inj.n_injections = d.label_or("nInjections", 0)?.max(0) as u64;
            inj.parcels_added = d.scalar_or("parcelsAddedTotal", 0.0)?.max(0.0) as u64;
            inj.time_step0 = d.scalar_or("timeStep0", inj.time_step0)?;
        }
    }
    let Some(pm) = f.body.opt_dict("patchInteractionModel")? else {
        return Ok(true);
    };
    fates.clear();
    if let (PatchInteraction::Local(entries), Some(li)) =
        (interaction, pm.opt_dict("localInteraction")?)
    {
        let first_patch: Vec<Option<usize>> = (0..entries.len())
            .map(|k| {
                (0..patch_names.len()).find(|&p| interaction.entry_for(&patch_names[p]) == Some(k))
            })
            .collect();
        let put = |key: &str, set: &mut dyn FnMut(usize, f64)| -> FoamResult<()> {
            if let Some(v) = per_entry(li, key)? {
                for (k, x) in v.into_iter().enumerate() {
                    if let Some(Some(p)) = first_patch.get(k) {
                        set(*p, x);
                    }
                }
            }
            Ok(())
        };
        put("nEscape", &mut |p, x| fates.n_escape[p] = x as u64)?;
        put("massEscape", &mut |p, x| fates.mass_escape[p] = x)?;
        put("nStick", &mut |p, x| fates.n_stick[p] = x as u64)?;
        put("massStick", &mut |p, x| fates.mass_stick[p] = x)?;
    }
    fates.system_escape = pm.label_or("escapedParcels", 0)?.max(0) as u64;
    fates.system_escape_mass = pm.scalar_or("escapedMass", 0.0)?;
    Ok(true)
}

/// The body of [`STATE_FILE`]: the random stream's raw state, each injector's delayed volume and,
/// with MPPIC passes, what they carry between steps ([`PassesState`]).
pub fn state_file(
    cloud: &str,
    time_name: &str,
    rng: &Rand48,
    injectors: &[InjectorState],
    passes: Option<&PassesState>,
) -> FoamResult<FoamFile> {
    let mut text = format!("randomState {};\ninjectors\n{{\n", rng.state());
    for inj in injectors {
        text.push_str(&format!(
            "    {} {{ delayedVolume {}; }}\n",
            inj.settings.name,
            num(inj.delayed_volume)
        ));
    }
    text.push_str("}\n");
    if let Some(ps) = passes {
        if let Some((cached, x)) = ps.gauss {
            text.push_str(&format!(
                "gaussSampler {{ cached {}; value {}; }}\n",
                if cached { "true" } else { "false" },
                num(x)
            ));
        }
        if let Some(a) = &ps.alpha_old {
            let values: Vec<String> = a.iter().map(|&x| num(x)).collect();
            text.push_str(&format!(
                "implicitAlphaOld {}({});\n",
                a.len(),
                values.join(" ")
            ));
        }
    }
    let mut f = FoamFile::new(
        "dictionary",
        STATE_FILE,
        Some(&format!("{time_name}/uniform/lagrangian/{cloud}")),
    );
    f.body = foam::parse_str(&text, None)?.body;
    Ok(f)
}

/// What [`STATE_FILE`] restores besides the injectors' delayed volumes.
pub struct CloudRestart {
    /// The random stream to continue with.
    pub rng: Rand48,
    /// The MPPIC passes' state (parts absent from the file are `None`).
    pub passes: PassesState,
}

/// What a restart continues from coarsefoam's own state: [`read_state_file`], or nothing with
/// [`Quirks::restart_reseeds`] (v1912 starts the random stream at its seed again).
pub fn restart_state(
    time_dir: &Path,
    cloud: &str,
    injectors: &mut [InjectorState],
    quirks: &Quirks,
) -> FoamResult<Option<CloudRestart>> {
    if quirks.restart_reseeds {
        return Ok(None);
    }
    read_state_file(time_dir, cloud, injectors)
}

/// Reads [`STATE_FILE`] from a start time (`None` if absent) and sets the injectors' delayed
/// volumes.
pub fn read_state_file(
    time_dir: &Path,
    cloud: &str,
    injectors: &mut [InjectorState],
) -> FoamResult<Option<CloudRestart>> {
    let path = time_dir.join(format!("uniform/lagrangian/{cloud}/{STATE_FILE}"));
    if !path.exists() {
        return Ok(None);
    }
    let f = foam::read_file(&path)?;
    let state = f.body.label("randomState")?;
    if let Some(d) = f.body.opt_dict("injectors")? {
        for inj in injectors.iter_mut() {
            if let Some(e) = d.opt_dict(&inj.settings.name)? {
                inj.delayed_volume = e.scalar_or("delayedVolume", 0.0)?;
            }
        }
    }
    let mut passes = PassesState::default();
    if let Some(g) = f.body.opt_dict("gaussSampler")? {
        passes.gauss = Some((g.switch_or("cached", true)?, g.scalar_or("value", 0.0)?));
    }
    if let Some(e) = f.body.get("implicitAlphaOld") {
        let list = e.stream()?.iter().find_map(Item::as_list).ok_or_else(|| {
            FoamError::at(&e.pos, "'implicitAlphaOld': expected a list of scalars")
        })?;
        let values = list.to_scalars().ok_or_else(|| {
            FoamError::at(&e.pos, "'implicitAlphaOld': expected a list of scalars")
        })?;
        passes.alpha_old = Some(values);
    }
    Ok(Some(CloudRestart {
        rng: Rand48::from_state(state as u64),
        passes,
    }))
}

/// Scratch space of [`cloud_info`], reused across steps.
#[derive(Default)]
pub struct InfoScratch {
    theta: Vec<f64>,
    count: Vec<u32>,
    /// Per patch, its first matching `localInteraction` entry: matched once per run, since
    /// matching compiles the entry's regular expression.
    entry_of: Option<Vec<Option<usize>>>,
}

/// `cloud_info`'s inputs that do not change during a run.
pub struct InfoContext<'a> {
    /// The cloud's name.
    pub cloud: &'a str,
    /// Mesh patch names.
    pub patch_names: &'a [String],
    /// Wall patches.
    pub is_wall: &'a [bool],
    /// The patch interaction model.
    pub interaction: &'a PatchInteraction,
    /// Cell volumes (m^3).
    pub cell_volumes: &'a [f64],
    /// Significant digits of the numbers (`writePrecision`, which v1912's log uses too).
    pub precision: usize,
}

/// The cloud block MPPICFoam v1912 prints after each evolve (`KinematicCloud::info` and
/// `MPPICCloud::info`): parcel count, mass, linear momentum and its magnitude, kinetic energy,
/// particles per parcel, each injector's totals, the system and per-patch fates, and the cell volume
/// fraction theta (the parcels' volume in a cell over the cell's volume) with the minimum over
/// occupied cells of `n theta_max / theta`. Sums run over the parcels in the order `order` gives
/// (`None`: storage order); v1912 sums in its list order, which is `origId` order in a serial run.
/// `fates` are the totals to print (counts restored at a restart included).
pub fn cloud_info(
    ctx: &InfoContext,
    parcels: &Parcels,
    order: Option<&[usize]>,
    injectors: &[InjectorState],
    fates: &Fates,
    scratch: &mut InfoScratch,
) -> String {
    use std::fmt::Write as _;
    let p = ctx.precision;
    let g = |x: f64| {
        let mut s = String::new();
        foam::write::fmt_scalar(x, p, &mut s);
        s
    };
    let all: Vec<usize>;
    let order = match order {
        Some(o) => o,
        None => {
            all = (0..parcels.len()).collect();
            &all
        }
    };
    let t = parcels.totals_in(order.iter().copied());
    let mut o = String::new();
    let _ = writeln!(o, "Cloud: {}", ctx.cloud);
    let _ = writeln!(o, "    Current number of parcels       = {}", t.parcels);
    let _ = writeln!(o, "    Current mass in system          = {}", g(t.mass));
    let _ = writeln!(
        o,
        "    Linear momentum                 = ({} {} {})",
        g(t.momentum.x),
        g(t.momentum.y),
        g(t.momentum.z)
    );
    let _ = writeln!(
        o,
        "   |Linear momentum|                = {}",
        g(t.momentum.norm())
    );
    let _ = writeln!(
        o,
        "    Linear kinetic energy           = {}",
        g(t.kinetic_energy)
    );
    let _ = writeln!(
        o,
        "    Average particle per parcel     = {}",
        g(t.particles_per_parcel)
    );
    for inj in injectors {
        let _ = writeln!(o, "    Injector {}:", inj.settings.name);
        let _ = writeln!(
            o,
            "      - parcels added               = {}",
            inj.parcels_added
        );
        let _ = writeln!(
            o,
            "      - mass introduced             = {}",
            g(inj.mass_injected)
        );
    }
    let _ = writeln!(o, "    Parcel fate: system (number, mass)");
    let _ = writeln!(
        o,
        "      - escape                      = {}, {}",
        fates.system_escape,
        g(fates.system_escape_mass)
    );
    let fate_lines = |o: &mut String, n_e: u64, m_e: f64, n_s: u64, m_s: f64| {
        let _ = writeln!(o, "      - escape                      = {n_e}, {}", g(m_e));
        let _ = writeln!(o, "      - stick                       = {n_s}, {}", g(m_s));
    };
    match ctx.interaction {
        PatchInteraction::Local(entries) => {
            // One block per entry (named as written, a pattern included), summed over the patches
            // whose first matching entry it is.
            let entry_of = scratch.entry_of.get_or_insert_with(|| {
                ctx.patch_names
                    .iter()
                    .map(|pn| ctx.interaction.entry_for(pn))
                    .collect()
            });
            for (k, (name, _)) in entries.iter().enumerate() {
                let mut sums = (0, 0.0, 0, 0.0);
                for (pi, e) in entry_of.iter().enumerate() {
                    if *e == Some(k) {
                        sums.0 += fates.n_escape[pi];
                        sums.1 += fates.mass_escape[pi];
                        sums.2 += fates.n_stick[pi];
                        sums.3 += fates.mass_stick[pi];
                    }
                }
                let _ = writeln!(o, "    Parcel fate: patch {name} (number, mass)");
                fate_lines(&mut o, sums.0, sums.1, sums.2, sums.3);
            }
        }
        PatchInteraction::StandardWall(_) => {
            let mut sums = (0, 0.0, 0, 0.0);
            for pi in 0..ctx.patch_names.len() {
                if ctx.is_wall.get(pi).copied().unwrap_or(false) {
                    sums.0 += fates.n_escape[pi];
                    sums.1 += fates.mass_escape[pi];
                    sums.2 += fates.n_stick[pi];
                    sums.3 += fates.mass_stick[pi];
                }
            }
            let _ = writeln!(o, "    Parcel fate: walls (number, mass)");
            fate_lines(&mut o, sums.0, sums.1, sums.2, sums.3);
        }
        PatchInteraction::None => {}
    }
    // theta, summed per cell in storage order, then divided by the cell volume (v1912's order).
    let nc = ctx.cell_volumes.len();
    scratch.theta.clear();
    scratch.theta.resize(nc, 0.0);
    scratch.count.clear();
    scratch.count.resize(nc, 0);
    for &i in order {
        let c = parcels.cell[i];
        if c < nc {
            let d = parcels.d[i];
            scratch.theta[c] += parcels.n_particle[i] * (std::f64::consts::PI / 6.0 * (d * d * d));
            scratch.count[c] += 1;
        }
    }
    for (th, v) in scratch.theta.iter_mut().zip(ctx.cell_volumes) {
        *th /= v;
    }
    let lo = scratch.theta.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = scratch
        .theta
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    let _ = writeln!(o, "    Min cell volume fraction        = {}", g(lo));
    let _ = writeln!(o, "    Max cell volume fraction        = {}", g(hi));
    if hi >= 1e-15 {
        let mut n_min = 1e15;
        for (th, &n) in scratch.theta.iter().zip(&scratch.count) {
            if n > 0 {
                let n_pack = f64::from(n) * hi / th;
                if n_pack < n_min {
                    n_min = n_pack;
                }
            }
        }
        let _ = writeln!(o, "    Min dense number of parcels     = {}", g(n_min));
    }
    o
}
