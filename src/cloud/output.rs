//! `uniform/lagrangian/<cloud>/<cloud>OutputProperties`: the injectors' and patch interaction's
//! counters, in v1912's layout (the file MPPICFoam restarts its injectors from).

use crate::foam::{self, FoamFile, FoamResult};

use super::injection::InjectorState;
use super::motion::Fates;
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
    let escaped: u64 = fates.n_escape.iter().sum();
    let escaped_mass: f64 = fates.mass_escape.iter().sum();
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
