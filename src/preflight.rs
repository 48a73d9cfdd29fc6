//! Checks of a case before its first step, so that a run never goes on silently with input
//! MPPICFoam would refuse or that cannot do what it says: an inverted mesh, a `localInteraction`
//! list that leaves a patch out, an injector whose parcels are all discarded, an end time that
//! leaves no step, a moving mesh. Refusals are errors naming the file (and cell or keyword); what OpenFOAM accepts
//! is a warning for the log.

use std::path::Path;

use crate::case::Control;
use crate::cloud::settings::{CloudSettings, ParcelBasis, PatchInteraction};
use crate::foam::{FoamError, FoamResult};
use crate::mesh::check::{is_coupled, refuse_inverted};
use crate::mesh::{Geometry, PolyMesh};

/// Refuses a case whose `constant/dynamicMeshDict` asks for a moving or changing mesh: coarsefoam runs
/// static meshes only, and a moving case run on its start mesh would be wrong without a word. No file,
/// no `dynamicFvMesh` entry, or `staticFvMesh` is a static mesh (as v1912 reads it).
pub fn check_static_mesh(case: &Path) -> FoamResult<()> {
    let path = case.join("constant/dynamicMeshDict");
    if !path.exists() && !path.with_extension("gz").exists() {
        return Ok(());
    }
    let file = crate::foam::read_file(&path)?;
    let Some(entry) = file.body.get("dynamicFvMesh") else {
        return Ok(());
    };
    let kind = file.body.word("dynamicFvMesh")?;
    if kind == "staticFvMesh" {
        return Ok(());
    }
    Err(FoamError::at(
        &entry.pos,
        format!(
            "dynamicFvMesh {kind}: coarsefoam runs static meshes only (`dynamicFvMesh staticFvMesh;` \
             or no dynamicMeshDict); v1912's moving and changing meshes \
             (dynamicMotionSolverFvMesh, dynamicRefineFvMesh, ...) are not supported"
        ),
    ))
}

/// Refuses a mesh with a cell of zero or negative volume or an inverted face pyramid (as checkMesh
/// fails it), naming the cell; `mesh_dir` is `constant/polyMesh`.
pub fn check_mesh(mesh_dir: &Path, mesh: &PolyMesh, geom: &Geometry) -> FoamResult<()> {
    refuse_inverted(mesh, geom).map_err(|e| FoamError::file(mesh_dir, e))
}

/// v1912's check of a `localInteraction` list (patchInteractionDataList): every mesh patch that is
/// neither coupled nor `empty` must match an entry, else "All patches must be specified when
/// employing local patch interaction". `props` is the cloud's properties file, for the message.
pub fn check_cloud(props: &Path, settings: &CloudSettings, mesh: &PolyMesh) -> FoamResult<()> {
    if let PatchInteraction::Local(_) = &settings.interaction {
        let missing: Vec<&str> = mesh
            .patches
            .iter()
            .filter(|p| !is_coupled(&p.kind) && p.kind != "empty")
            .filter(|p| settings.interaction.entry_for(&p.name).is_none())
            .map(|p| p.name.as_str())
            .collect();
        if !missing.is_empty() {
            return Err(FoamError::file(
                props,
                format!(
                    "subModels.localInteractionCoeffs.patches: no entry for mesh patch(es) {}: every \
                     patch that is not coupled or empty needs one (name or regular expression) with \
                     its type (rebound, stick, escape), as MPPICFoam requires (\"All patches must be \
                     specified when employing local patch interaction\")",
                    missing.join(", ")
                ),
            ));
        }
    }
    Ok(())
}

/// Warnings for input OpenFOAM accepts but that cannot do what it seems to ask: an injector with
/// `parcelBasisType fixed` and `nParticle` below `minParticlesPerParcel` (v1912 discards every such
/// parcel at injection, silently; so does coarsefoam, but it says so), and an end time at or before
/// the start time (v1912's `Time::run` ends at once: "End", exit 0, nothing written).
pub fn warnings(
    props: &Path,
    settings: Option<&CloudSettings>,
    control: &Control,
    start: f64,
) -> Vec<String> {
    let mut out = Vec::new();
    for inj in settings.map_or(&[][..], |s| &s.injectors[..]) {
        if let ParcelBasis::Fixed(n) = inj.basis
            && n < inj.min_particles_per_parcel
        {
            out.push(format!(
                "{}:{}:{}: injection model '{}': nParticle {n} is below minParticlesPerParcel {} \
                 with parcelBasisType fixed: every parcel is discarded at injection (as MPPICFoam \
                 discards them), so this injector adds nothing",
                props.display(),
                inj.pos.line,
                inj.pos.col,
                inj.name,
                inj.min_particles_per_parcel
            ));
        }
    }
    if control.end_time <= start + 0.5 * control.delta_t {
        out.push(format!(
            "endTime {} is not after the start time {start} (by half a step of deltaT {}): no time \
             step is taken and nothing is written (OpenFOAM's Time::run ends at once too)",
            control.end_time, control.delta_t
        ));
    }
    out
}
