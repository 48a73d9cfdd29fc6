//! `uniform/lagrangian/<cloud>/<cloud>OutputProperties`: the injectors' and patch interaction's
//! counters, in v1912's layout (the file MPPICFoam restarts its injectors from).

use std::path::Path;

use crate::foam::{self, Dict, FoamError, FoamFile, FoamResult, Item};

use super::injection::InjectorState;
use super::motion::Fates;
use super::random::Rand48;
use super::settings::PatchInteraction;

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

/// The body of [`STATE_FILE`]: the random stream's raw state and each injector's delayed volume.
pub fn state_file(
    cloud: &str,
    time_name: &str,
    rng: &Rand48,
    injectors: &[InjectorState],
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
    let mut f = FoamFile::new(
        "dictionary",
        STATE_FILE,
        Some(&format!("{time_name}/uniform/lagrangian/{cloud}")),
    );
    f.body = foam::parse_str(&text, None)?.body;
    Ok(f)
}

/// Reads [`STATE_FILE`] from a start time: the random stream to continue with (`None` if absent) and
/// the injectors' delayed volumes.
pub fn read_state_file(
    time_dir: &Path,
    cloud: &str,
    injectors: &mut [InjectorState],
) -> FoamResult<Option<Rand48>> {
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
    Ok(Some(Rand48::from_state(state as u64)))
}
