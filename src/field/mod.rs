//! Cell and face fields with their patch conditions, read from and written to OpenFOAM field files
//! as OpenFOAM v1912 reads and writes them.

// Face and cell loops index several parallel arrays (owner, neighbour, weights, coefficients) by
// the same face or cell number; explicit indices keep them in step and readable.
#![allow(clippy::needless_range_loop)]

pub mod cyclic;
pub mod function1;
pub mod fvmesh;
pub mod patch;
pub mod value;
pub mod write;

use std::path::{Path, PathBuf};

use crate::foam::write::WriteOptions;
use write::{FieldText, PatchEntry, write_field};

pub use function1::Function1;
pub use fvmesh::{FvMesh, FvPatch};
pub use patch::{Bc, PatchField};
pub use value::{FieldValue, Square, SymmTensor};

use crate::foam::{
    self, Dict, Dims, Entry, FoamError, FoamFile, FoamResult, Item, Key, List, Value,
};

/// A cell (volume) field: one value per cell and a condition with face values per patch.
#[derive(Clone, Debug)]
pub struct VolField<T> {
    /// Object name (`U`, `p`, `U.air`).
    pub name: String,
    /// Dimensions as written in the file.
    pub dims: Dims,
    /// Cell values.
    pub internal: Vec<T>,
    /// One entry per mesh patch, in mesh order.
    pub patches: Vec<PatchField<T>>,
}

/// A face field of scalars (fluxes): internal faces and one value array per patch (empty on `empty`
/// patches). Patch conditions are `calculated` (`empty`, `cyclic`, `symmetry`, `symmetryPlane` on
/// those patches).
#[derive(Clone, Debug)]
pub struct SurfaceField {
    /// Object name (`phi`).
    pub name: String,
    /// Dimensions.
    pub dims: Dims,
    /// True for fluxes (written with `oriented oriented;`).
    pub oriented: bool,
    /// Internal face values.
    pub internal: Vec<f64>,
    /// Patch face values, per mesh patch.
    pub patches: Vec<Vec<f64>>,
}

impl SurfaceField {
    /// A field of zeros shaped on `mesh`.
    pub fn zeros(mesh: &FvMesh, name: &str, dims: Dims, oriented: bool) -> SurfaceField {
        SurfaceField {
            name: name.to_string(),
            dims,
            oriented,
            internal: vec![0.0; mesh.n_internal],
            patches: mesh.patches.iter().map(|p| vec![0.0; p.size]).collect(),
        }
    }

    /// Reads a `surfaceScalarField` file (patch values of every patch; conditions not kept).
    pub fn read(path: &Path, mesh: &FvMesh) -> FoamResult<SurfaceField> {
        let f = foam::read_file(path)?;
        let name = object_name(&f, path);
        let dims = read_dims(&f.body)?;
        let internal = read_values::<f64>(&f.body, "internalField", mesh.n_internal)?;
        let bf = f.body.dict("boundaryField")?;
        let mut patches = Vec::with_capacity(mesh.patches.len());
        for p in &mesh.patches {
            if p.size == 0 {
                patches.push(Vec::new());
                continue;
            }
            let d = bf
                .get(&p.name)
                .and_then(Entry::as_dict)
                .ok_or_else(|| missing_patch(&bf.pos, &p.name, &name))?;
            patches.push(read_values::<f64>(d, "value", p.size)?);
        }
        Ok(SurfaceField {
            name,
            dims,
            oriented: f.body.contains("oriented"),
            internal,
            patches,
        })
    }

    /// Writes the field file `path` for time directory `location` in OpenFOAM's layout.
    pub fn write(
        &self,
        mesh: &FvMesh,
        path: &Path,
        location: &str,
        opts: &WriteOptions,
    ) -> FoamResult<PathBuf> {
        self.write_typed(mesh, path, location, opts, &[])
    }

    /// [`VolField::write`] with the patches `typed` gives (per mesh patch; missing or `None`:
    /// the condition's own) written as that type and entries, then `value`.
    pub fn write_typed(
        &self,
        mesh: &FvMesh,
        path: &Path,
        location: &str,
        opts: &WriteOptions,
        typed: &[Option<TypedPatch>],
    ) -> FoamResult<PathBuf> {
        let patches = mesh
            .patches
            .iter()
            .zip(&self.patches)
            .map(|(p, v)| {
                let ty = surface_patch_type(p);
                (
                    p.name.as_str(),
                    ty,
                    vec![PatchEntry::Field("value", v.as_slice())],
                )
            })
            .collect();
        let text = FieldText {
            class: "surfaceScalarField",
            object: &self.name,
            location,
            dims: &self.dims,
            oriented: self.oriented,
            internal: &self.internal,
            patches,
        };
        let generic = || {
            let mut f = self.to_file(mesh, location);
            retype(&mut f, mesh, typed);
            f
        };
        write_field(path, &text, &generic, opts)
    }

    /// The field as an OpenFOAM file for time directory `location`.
    pub fn to_file(&self, mesh: &FvMesh, location: &str) -> FoamFile {
        let mut f = FoamFile::new("surfaceScalarField", &self.name, Some(location));
        let b = &mut f.body;
        put(b, "dimensions", vec![Item::Dims(self.dims.clone())]);
        if self.oriented {
            put(b, "oriented", vec![Item::Word("oriented".into())]);
        }
        put(b, "internalField", field_items(&self.internal));
        let mut bf = Dict::default();
        for (p, v) in mesh.patches.iter().zip(&self.patches) {
            let mut pd = Dict::default();
            put(
                &mut pd,
                "type",
                vec![Item::Word(surface_patch_type(p).into())],
            );
            put(&mut pd, "value", field_items(v));
            put_dict(&mut bf, &p.name, pd);
        }
        put_dict(b, "boundaryField", bf);
        f
    }
}

/// The condition a face field is written with on patch `p`: the constraint type on constraint
/// patches (OpenFOAM refuses to read `calculated` there: "inconsistent patch and patchField
/// types"), `calculated` elsewhere.
fn surface_patch_type(p: &FvPatch) -> &'static str {
    if p.is_empty_patch() {
        "empty"
    } else if p.coupled() {
        "cyclic"
    } else if p.kind == "symmetry" {
        "symmetry"
    } else if p.kind == "symmetryPlane" {
        "symmetryPlane"
    } else {
        "calculated"
    }
}

fn put(d: &mut Dict, key: &str, items: Vec<Item>) {
    d.entries.push(Entry {
        key: Key::Word(key.to_string()),
        value: Value::Stream(items),
        pos: Default::default(),
    });
}

fn put_dict(d: &mut Dict, key: &str, sub: Dict) {
    d.entries.push(Entry {
        key: Key::Word(key.to_string()),
        value: Value::Dict(sub),
        pos: Default::default(),
    });
}

/// `uniform v` when every value is the same, else `nonuniform List<T> N(...)` (OpenFOAM's
/// `Field::writeEntry`); an empty field is `nonuniform 0()`.
pub fn field_items<T: FieldValue>(v: &[T]) -> Vec<Item> {
    if let Some(first) = v.first()
        && v.iter().all(|x| x == first)
    {
        return vec![Item::Word("uniform".into()), first.to_item()];
    }
    if v.is_empty() {
        return vec![
            Item::Word("nonuniform".into()),
            Item::List(List::Scalars(Vec::new())),
        ];
    }
    vec![
        Item::Word("nonuniform".into()),
        Item::Word(format!("List<{}>", T::TYPE)),
        Item::List(T::to_list(v)),
    ]
}

/// The field's name: the file's name (`U.air`), as OpenFOAM registers a field by its IOobject name
/// whatever the header's `object` says (the injectionChannel tutorial's `0/U.air` says `object U;`).
/// The header is the fallback for a path without a file name.
fn object_name(f: &FoamFile, path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().trim_end_matches(".gz").to_string())
        .filter(|n| !n.is_empty())
        .or_else(|| {
            f.header
                .as_ref()
                .and_then(|h| h.word("object").ok().map(str::to_string))
        })
        .unwrap_or_default()
}

fn read_dims(d: &Dict) -> FoamResult<Dims> {
    let e = d.require("dimensions")?;
    match e.stream()? {
        [Item::Dims(dims)] => Ok(dims.clone()),
        _ => Err(FoamError::at(
            &e.pos,
            "keyword 'dimensions' must be a dimension set such as [0 1 -1 0 0 0 0]",
        )),
    }
}

fn missing_patch(pos: &foam::Pos, patch: &str, field: &str) -> FoamError {
    FoamError::at(
        pos,
        format!(
            "field '{field}': no entry for mesh patch '{patch}' in boundaryField (give the patch \
             name, one of its groups, or a regular expression that matches it)"
        ),
    )
}

/// Reads `uniform v` or `nonuniform List<T> n(...)` of `n` values from keyword `key`.
pub fn read_values<T: FieldValue>(d: &Dict, key: &str, n: usize) -> FoamResult<Vec<T>> {
    let e = d.require(key)?;
    let s = e.stream()?;
    let bad = |what: &str| {
        FoamError::at(
            &e.pos,
            format!(
                "keyword '{key}': {what}; expected 'uniform <{t}>' or 'nonuniform List<{t}> {n}(...)'",
                t = T::TYPE
            ),
        )
    };
    match s {
        [Item::Word(u), v] if u == "uniform" => {
            let x = T::from_item(v).ok_or_else(|| bad(&format!("not a {}", T::TYPE)))?;
            Ok(vec![x; n])
        }
        [Item::Word(u), rest @ ..] if u == "nonuniform" => {
            let list = match rest {
                [Item::Word(_), Item::List(l)] | [Item::List(l)] => l,
                _ => return Err(bad("malformed nonuniform list")),
            };
            if list.is_empty() && n == 0 {
                return Ok(Vec::new());
            }
            let v = T::from_list(list)
                .ok_or_else(|| bad(&format!("list elements are not {}s", T::TYPE)))?;
            if v.len() != n {
                return Err(bad(&format!("{} values for {n} faces or cells", v.len())));
            }
            Ok(v)
        }
        // OpenFOAM also reads a bare value as uniform (old format).
        [v] if T::from_item(v).is_some() => Ok(vec![T::from_item(v).unwrap_or(T::zero()); n]),
        _ => Err(bad("unrecognised value")),
    }
}

/// Reads the condition of one patch; `time` (s) is the time of the field's directory, at which
/// the time-dependent conditions are evaluated as OpenFOAM does when it constructs them.
fn parse_bc<T: FieldValue>(
    d: &Dict,
    mesh: &FvMesh,
    patch: &FvPatch,
    internal: &[T],
    field: &str,
    time: f64,
) -> FoamResult<PatchField<T>> {
    let te = d.require("type")?;
    let ty = d.word("type")?;
    let n = patch.size;
    let value_or = |d: &Dict| -> FoamResult<Option<Vec<T>>> {
        if d.contains("value") {
            read_values(d, "value", n).map(Some)
        } else {
            Ok(None)
        }
    };
    if patch.is_empty_patch() != (ty == "empty") {
        return Err(FoamError::at(
            &te.pos,
            format!(
                "field '{field}', patch '{}': condition '{ty}' on a mesh patch of type '{}'; an \
                 'empty' mesh patch takes exactly the 'empty' condition",
                patch.name, patch.kind
            ),
        ));
    }
    if patch.coupled() != (ty == "cyclic") {
        return Err(FoamError::at(
            &te.pos,
            format!(
                "field '{field}', patch '{}': condition '{ty}' on a mesh patch of type '{}'; a \
                 'cyclic' mesh patch takes exactly the 'cyclic' condition, and only there",
                patch.name, patch.kind
            ),
        ));
    }
    let zeros = || vec![T::zero(); n];
    let (bc, value) = match ty {
        "fixedValue" => (Bc::FixedValue, read_values(d, "value", n)?),
        "noSlip" => (Bc::NoSlip, zeros()),
        "zeroGradient" => (Bc::ZeroGradient, zeros()),
        "fixedGradient" => {
            let g = read_values(d, "gradient", n)?;
            (Bc::FixedGradient(g), zeros())
        }
        "fixedFluxPressure" => {
            let g = if d.contains("gradient") {
                read_values(d, "gradient", n)?
            } else {
                zeros()
            };
            (Bc::FixedFluxPressure(g), zeros())
        }
        "calculated" => (Bc::Calculated, read_values(d, "value", n)?),
        "extrapolatedCalculated" => (
            Bc::ExtrapolatedCalculated,
            value_or(d)?.unwrap_or_else(zeros),
        ),
        "slip" => (Bc::Slip, zeros()),
        "symmetry" => (Bc::Symmetry, zeros()),
        "symmetryPlane" => (Bc::SymmetryPlane, zeros()),
        "empty" => (Bc::Empty, Vec::new()),
        "cyclic" => (Bc::Cyclic, zeros()),
        "inletOutlet" => (
            Bc::InletOutlet {
                inlet: read_values(d, "inletValue", n)?,
                frac: vec![0.0; n],
                phi: d.word_or("phi", "phi")?.to_string(),
            },
            value_or(d)?.unwrap_or_else(zeros),
        ),
        "outletInlet" => (
            Bc::OutletInlet {
                outlet: read_values(d, "outletValue", n)?,
                frac: vec![0.0; n],
                phi: d.word_or("phi", "phi")?.to_string(),
            },
            value_or(d)?.unwrap_or_else(zeros),
        ),
        "uniformFixedValue" => (
            Bc::UniformFixedValue(Function1::<T>::read(d, "uniformValue")?),
            zeros(),
        ),
        "flowRateInletVelocity" if T::N == 3 => {
            for k in ["massFlowRate", "extrapolateProfile"] {
                if let Some(e) = d.get(k)
                    && (k == "massFlowRate" || d.switch(k)?)
                {
                    return Err(FoamError::at(
                        &e.pos,
                        format!(
                            "flowRateInletVelocity: '{k}' is not supported (give \
                             volumetricFlowRate, a uniform profile)"
                        ),
                    ));
                }
            }
            let f = Function1::<f64>::read(d, "volumetricFlowRate")?;
            (
                Bc::FlowRateInletVelocity(f),
                value_or(d)?.unwrap_or_else(zeros),
            )
        }
        "totalPressure" | "uniformTotalPressure" if T::N == 1 => {
            // rho does not enter the kinematic form.
            for (k, default) in [("psi", "none"), ("gamma", "1")] {
                if let Some(e) = d.get(k) {
                    let w = crate::foam::value::Entry::stream(e)?;
                    let got = match w {
                        [Item::Word(x)] => x.clone(),
                        [x] => x.as_f64().map(|v| v.to_string()).unwrap_or_default(),
                        _ => String::new(),
                    };
                    if got != default {
                        return Err(FoamError::at(
                            &e.pos,
                            format!(
                                "{ty}: '{k} {got}' is not supported; coarsefoam has the \
                                 incompressible form only (kinematic p, psi none, gamma 1)"
                            ),
                        ));
                    }
                }
            }
            let (p0, uniform) = if ty == "uniformTotalPressure" {
                let f = Function1::<T>::read(d, "p0")?;
                let v = f
                    .value(time)
                    .map_err(|e| FoamError::at(&te.pos, format!("field '{field}', p0: {e}")))?;
                (vec![v; n], Some(f))
            } else {
                (read_values(d, "p0", n)?, None)
            };
            let value = value_or(d)?.unwrap_or_else(|| p0.clone());
            (
                Bc::TotalPressure {
                    p0,
                    uniform,
                    u: d.word_or("U", "U")?.to_string(),
                    phi: d.word_or("phi", "phi")?.to_string(),
                },
                value,
            )
        }
        "interstitialInletVelocity" if T::N == 3 => {
            let inlet = read_values(d, "inletVelocity", n)?;
            let value = value_or(d)?.unwrap_or_else(|| inlet.clone());
            (
                Bc::InterstitialInletVelocity {
                    inlet,
                    alpha: d.word_or("alpha", "alpha")?.to_string(),
                    phi: d.word_or("phi", "phi")?.to_string(),
                },
                value,
            )
        }
        "pressureInletOutletVelocity" if T::N == 3 => {
            if let Some(e) = d.get("tangentialVelocity") {
                return Err(FoamError::at(
                    &e.pos,
                    "pressureInletOutletVelocity: 'tangentialVelocity' is not supported",
                ));
            }
            (
                Bc::PressureInletOutletVelocity {
                    frac: vec![nalgebra::Matrix3::zeros(); n],
                    phi: d.word_or("phi", "phi")?.to_string(),
                },
                value_or(d)?.unwrap_or_else(zeros),
            )
        }
        other if patch::SUPPORTED.contains(&other) => {
            // The type-specific conditions (velocity or pressure only).
            let kind = if T::N == 1 { "vector" } else { "scalar" };
            return Err(FoamError::at(
                &te.pos,
                format!(
                    "field '{field}', patch '{}': condition '{other}' applies to {kind} fields \
                     only, and this is a {} field",
                    patch.name,
                    T::TYPE
                ),
            ));
        }
        other => {
            return Err(FoamError::at(
                &te.pos,
                format!(
                    "field '{field}', patch '{}': unknown patch condition '{other}'; supported: {}",
                    patch.name,
                    patch::SUPPORTED.join(" ")
                ),
            ));
        }
    };
    let mut pf = PatchField { bc, value };
    // uniformFixedValue always takes its function's value; flowRateInletVelocity keeps a `value`
    // the file gives until the first update (v1912's constructors).
    if matches!(pf.bc, Bc::UniformFixedValue(_))
        || (matches!(pf.bc, Bc::FlowRateInletVelocity(_)) && !d.contains("value"))
    {
        pf.update_time(patch, mesh.patch_mag_sf(patch), time)
            .map_err(|e| FoamError::at(&te.pos, format!("field '{field}': {e}")))?;
    }
    // OpenFOAM evaluates gradient-type and constraint conditions when it reads them; the others
    // keep the value the file gives.
    let keeps_value = matches!(
        pf.bc,
        Bc::ExtrapolatedCalculated
            | Bc::InletOutlet { .. }
            | Bc::OutletInlet { .. }
            | Bc::PressureInletOutletVelocity { .. }
    );
    if !keeps_value || !d.contains("value") {
        pf.evaluate(patch, internal);
    }
    Ok(pf)
}

/// Patch types that OpenFOAM v1912 puts in the patch group of their type name (`polyPatch`'s
/// constraint types), so that `#includeEtc "caseDicts/setConstraintTypes"` entries apply to them.
const CONSTRAINT_TYPES: &[&str] = &[
    "cyclic",
    "cyclicAMI",
    "cyclicACMI",
    "cyclicSlip",
    "empty",
    "nonuniformTransformCyclic",
    "processor",
    "processorCyclic",
    "symmetryPlane",
    "symmetry",
    "wedge",
    "overset",
];

/// True if the mesh patch is in the patch group `group`: listed in its `inGroups`, or its type is
/// a constraint type of that name.
fn in_group(p: &FvPatch, group: &str) -> bool {
    p.groups.iter().any(|g| g == group) || (p.kind == group && CONSTRAINT_TYPES.contains(&group))
}

/// Finds the `boundaryField` entry for each mesh patch as OpenFOAM v1912 does: literal patch names
/// first, then patch groups (later entries first; a constraint patch is in the group of its type),
/// then regular expressions; an `empty` mesh patch without an entry gets `empty`. An entry that
/// matches no patch is ignored, as OpenFOAM ignores it (`setConstraintTypes` lists every constraint
/// type); a patch left without an entry is the error.
fn match_patches<'a>(bf: &'a Dict, mesh: &FvMesh) -> FoamResult<Vec<Option<&'a Dict>>> {
    let mut out: Vec<Option<&Dict>> = vec![None; mesh.patches.len()];
    for e in &bf.entries {
        let (Key::Word(k), Some(d)) = (&e.key, e.as_dict()) else {
            continue;
        };
        if let Some(i) = mesh.patch_index(k) {
            out[i] = Some(d);
        }
    }
    for e in bf.entries.iter().rev() {
        let (Key::Word(k), Some(d)) = (&e.key, e.as_dict()) else {
            continue;
        };
        for (i, p) in mesh.patches.iter().enumerate() {
            if out[i].is_none() && in_group(p, k) {
                out[i] = Some(d);
            }
        }
    }
    for (i, p) in mesh.patches.iter().enumerate() {
        if out[i].is_none() && !p.is_empty_patch() {
            out[i] = bf.get(&p.name).and_then(Entry::as_dict);
        }
    }
    Ok(out)
}

impl<T: FieldValue> VolField<T> {
    /// A field of `value` everywhere with the given conditions' types.
    pub fn uniform(mesh: &FvMesh, name: &str, dims: Dims, value: T, bcs: Vec<Bc<T>>) -> Self {
        let patches = mesh
            .patches
            .iter()
            .zip(bcs)
            .map(|(p, bc)| PatchField {
                bc,
                value: vec![value; p.size],
            })
            .collect();
        VolField {
            name: name.to_string(),
            dims,
            internal: vec![value; mesh.n_cells],
            patches,
        }
    }

    /// Reads a field file.
    pub fn read(path: &Path, mesh: &FvMesh) -> FoamResult<Self> {
        Ok(Self::read_aliased(path, mesh, &[])?.0)
    }

    /// Reads a field file in which the condition types `aliases` names (pairs of a type and the
    /// supported type it is read as, e.g. `kqRWallFunction` read as `zeroGradient`) are accepted;
    /// returns, per mesh patch, the aliased type's name and its dictionary where one was read, so
    /// that the code owning the field (a turbulence model) can act as that condition does.
    pub fn read_aliased(
        path: &Path,
        mesh: &FvMesh,
        aliases: &[(&str, &str)],
    ) -> FoamResult<(Self, Vec<Option<Aliased>>)> {
        let f = foam::read_file(path)?;
        let name = object_name(&f, path);
        let dims = read_dims(&f.body)?;
        let internal = read_values::<T>(&f.body, "internalField", mesh.n_cells)?;
        let bf = f.body.dict("boundaryField")?;
        let matched = match_patches(bf, mesh)?;
        // Field files live in time directories named by their time.
        let time = path
            .parent()
            .and_then(Path::file_name)
            .and_then(|n| n.to_str()?.parse::<f64>().ok())
            .unwrap_or(0.0);
        let mut patches = Vec::with_capacity(mesh.patches.len());
        let mut aliased = vec![None; mesh.patches.len()];
        for (pi, (p, d)) in mesh.patches.iter().zip(matched).enumerate() {
            let alias = d.and_then(|d| {
                let ty = d.word("type").ok()?;
                aliases
                    .iter()
                    .find(|(a, _)| *a == ty)
                    .map(|(a, b)| (d, *a, *b))
            });
            let pf = match (d, alias) {
                (Some(_), Some((d, a, base))) => {
                    let mut dd = d.clone();
                    if let Some(e) = dd.get_exact_mut("type") {
                        e.value = Value::Stream(vec![Item::Word(base.to_string())]);
                    }
                    // A condition read as inletOutlet starts with a zero inlet value, as v1912's
                    // constructors of the derived inlet conditions set their refValue; the code
                    // owning the field sets it.
                    if base == "inletOutlet" && !dd.contains("inletValue") {
                        let pos = dd.pos.clone();
                        dd.set_entry(Entry {
                            key: Key::Word("inletValue".into()),
                            value: Value::Stream(vec![
                                Item::Word("uniform".into()),
                                Item::Label(0),
                            ]),
                            pos,
                        });
                    }
                    aliased[pi] = Some(Aliased {
                        type_name: a.to_string(),
                        dict: d.clone(),
                    });
                    parse_bc(&dd, mesh, p, &internal, &name, time)?
                }
                (Some(d), None) => parse_bc(d, mesh, p, &internal, &name, time)?,
                (None, _) if p.is_empty_patch() => PatchField {
                    bc: Bc::Empty,
                    value: Vec::new(),
                },
                (None, _) => return Err(missing_patch(&bf.pos, &p.name, &name)),
            };
            patches.push(pf);
        }
        Ok((
            VolField {
                name,
                dims,
                internal,
                patches,
            },
            aliased,
        ))
    }

    /// Re-evaluates every patch from the cell values (OpenFOAM's `correctBoundaryConditions`).
    pub fn correct_boundary_conditions(&mut self, mesh: &FvMesh) {
        for (pf, p) in self.patches.iter_mut().zip(&mesh.patches) {
            pf.evaluate(p, &self.internal);
        }
    }

    /// Sets the time-dependent patch values for time `t` (s) (uniformFixedValue,
    /// flowRateInletVelocity).
    pub fn update_time(&mut self, mesh: &FvMesh, t: f64) -> FoamResult<()> {
        for (pf, p) in self.patches.iter_mut().zip(&mesh.patches) {
            pf.update_time(p, mesh.patch_mag_sf(p), t)
                .map_err(|e| FoamError::msg(format!("field '{}': {e}", self.name)))?;
        }
        Ok(())
    }

    /// Updates the flux-dependent patch conditions from the face flux `phi`.
    pub fn update_fluxes(&mut self, mesh: &FvMesh, phi: &SurfaceField) {
        for ((pf, p), f) in self.patches.iter_mut().zip(&mesh.patches).zip(&phi.patches) {
            pf.update_flux(p, f, &self.internal);
        }
    }

    /// True if no patch fixes the value, so a matrix for this field needs a reference level.
    pub fn needs_reference(&self) -> bool {
        !self.patches.iter().any(|p| p.bc.fixes_value())
    }

    /// Writes the field file `path` for time directory `location` in OpenFOAM's layout.
    pub fn write(
        &self,
        mesh: &FvMesh,
        path: &Path,
        location: &str,
        opts: &WriteOptions,
    ) -> FoamResult<PathBuf> {
        self.write_typed(mesh, path, location, opts, &[])
    }

    /// [`VolField::write`] with the patches `typed` gives (per mesh patch; missing or `None`:
    /// the condition's own) written as that type and entries, then `value`.
    pub fn write_typed(
        &self,
        mesh: &FvMesh,
        path: &Path,
        location: &str,
        opts: &WriteOptions,
        typed: &[Option<TypedPatch>],
    ) -> FoamResult<PathBuf> {
        let class = format!("vol{}Field", capitalise(T::TYPE));
        // The Function1 entries' text, owned here for the entries to borrow.
        let texts: Vec<String> = self
            .patches
            .iter()
            .map(|pf| match &pf.bc {
                Bc::UniformFixedValue(f) => f.text(opts.precision),
                Bc::FlowRateInletVelocity(f) => f.text(opts.precision),
                Bc::TotalPressure {
                    uniform: Some(f), ..
                } => f.text(opts.precision),
                _ => String::new(),
            })
            .collect();
        let patches = mesh
            .patches
            .iter()
            .zip(&self.patches)
            .zip(&texts)
            .enumerate()
            .map(|(pi, ((p, pf), text))| {
                if let Some(Some(t)) = typed.get(pi) {
                    let mut v: Vec<PatchEntry<T>> = t
                        .before
                        .iter()
                        .map(|(k, w)| PatchEntry::Before(k, w.as_str()))
                        .collect();
                    v.extend(t.words.iter().map(|(k, w)| PatchEntry::Word(k, w.as_str())));
                    v.push(PatchEntry::Field("value", pf.value.as_slice()));
                    return (p.name.as_str(), t.type_name, v);
                }
                let entries = match &pf.bc {
                    Bc::FixedValue | Bc::Calculated | Bc::ExtrapolatedCalculated => {
                        vec![PatchEntry::Field("value", pf.value.as_slice())]
                    }
                    Bc::FixedGradient(g) | Bc::FixedFluxPressure(g) => vec![
                        PatchEntry::Field("gradient", g.as_slice()),
                        PatchEntry::Field("value", pf.value.as_slice()),
                    ],
                    Bc::InletOutlet { inlet, phi, .. } => {
                        let mut v = Vec::new();
                        if phi != "phi" {
                            v.push(PatchEntry::Word("phi", phi.as_str()));
                        }
                        v.push(PatchEntry::Field("inletValue", inlet.as_slice()));
                        v.push(PatchEntry::Field("value", pf.value.as_slice()));
                        v
                    }
                    Bc::PressureInletOutletVelocity { phi, .. } => {
                        let mut v = Vec::new();
                        if phi != "phi" {
                            v.push(PatchEntry::Word("phi", phi.as_str()));
                        }
                        v.push(PatchEntry::Field("value", pf.value.as_slice()));
                        v
                    }
                    Bc::OutletInlet { outlet, phi, .. } => {
                        let mut v = Vec::new();
                        if phi != "phi" {
                            v.push(PatchEntry::Word("phi", phi.as_str()));
                        }
                        v.push(PatchEntry::Field("outletValue", outlet.as_slice()));
                        v.push(PatchEntry::Field("value", pf.value.as_slice()));
                        v
                    }
                    Bc::UniformFixedValue(f) => {
                        function1_entries("uniformValue", text, f.bounds_word(), &pf.value)
                    }
                    Bc::FlowRateInletVelocity(f) => {
                        function1_entries("volumetricFlowRate", text, f.bounds_word(), &pf.value)
                    }
                    // v1912 writes alpha (when not "alpha"), inletVelocity and value; not phi.
                    Bc::InterstitialInletVelocity { inlet, alpha, .. } => {
                        let mut v = Vec::new();
                        if alpha != "alpha" {
                            v.push(PatchEntry::Word("alpha", alpha.as_str()));
                        }
                        v.push(PatchEntry::Field("inletVelocity", inlet.as_slice()));
                        v.push(PatchEntry::Field("value", pf.value.as_slice()));
                        v
                    }
                    Bc::TotalPressure {
                        p0,
                        u,
                        phi,
                        uniform,
                    } => {
                        let mut v = Vec::new();
                        if u != "U" {
                            v.push(PatchEntry::Word("U", u.as_str()));
                        }
                        if phi != "phi" {
                            v.push(PatchEntry::Word("phi", phi.as_str()));
                        }
                        v.push(PatchEntry::Word("rho", "rho"));
                        v.push(PatchEntry::Word("psi", "none"));
                        v.push(PatchEntry::Word("gamma", "1"));
                        match uniform {
                            Some(_) => v.push(PatchEntry::Word("p0", text)),
                            None => v.push(PatchEntry::Field("p0", p0.as_slice())),
                        }
                        v.push(PatchEntry::Field("value", pf.value.as_slice()));
                        v
                    }
                    _ => Vec::new(),
                };
                (p.name.as_str(), pf.bc.type_name(), entries)
            })
            .collect();
        let text = FieldText {
            class: &class,
            object: &self.name,
            location,
            dims: &self.dims,
            oriented: false,
            internal: &self.internal,
            patches,
        };
        let generic = || {
            let mut f = self.to_file(mesh, location);
            retype(&mut f, mesh, typed);
            f
        };
        write_field(path, &text, &generic, opts)
    }

    /// The field as an OpenFOAM file for time directory `location`.
    pub fn to_file(&self, mesh: &FvMesh, location: &str) -> FoamFile {
        let class = format!("vol{}Field", capitalise(T::TYPE));
        let mut f = FoamFile::new(&class, &self.name, Some(location));
        let b = &mut f.body;
        put(b, "dimensions", vec![Item::Dims(self.dims.clone())]);
        put(b, "internalField", field_items(&self.internal));
        let mut bf = Dict::default();
        for (p, pf) in mesh.patches.iter().zip(&self.patches) {
            let mut pd = Dict::default();
            put(&mut pd, "type", vec![Item::Word(pf.bc.type_name().into())]);
            match &pf.bc {
                Bc::FixedValue | Bc::Calculated | Bc::ExtrapolatedCalculated => {
                    put(&mut pd, "value", field_items(&pf.value))
                }
                Bc::FixedGradient(g) | Bc::FixedFluxPressure(g) => {
                    put(&mut pd, "gradient", field_items(g));
                    put(&mut pd, "value", field_items(&pf.value));
                }
                Bc::InletOutlet { inlet, phi, .. } => {
                    if phi != "phi" {
                        put(&mut pd, "phi", vec![Item::Word(phi.clone())]);
                    }
                    put(&mut pd, "inletValue", field_items(inlet));
                    put(&mut pd, "value", field_items(&pf.value));
                }
                Bc::PressureInletOutletVelocity { phi, .. } => {
                    if phi != "phi" {
                        put(&mut pd, "phi", vec![Item::Word(phi.clone())]);
                    }
                    put(&mut pd, "value", field_items(&pf.value));
                }
                Bc::OutletInlet { outlet, phi, .. } => {
                    if phi != "phi" {
                        put(&mut pd, "phi", vec![Item::Word(phi.clone())]);
                    }
                    put(&mut pd, "outletValue", field_items(outlet));
                    put(&mut pd, "value", field_items(&pf.value));
                }
                Bc::UniformFixedValue(f) => {
                    put(&mut pd, "uniformValue", f.to_items());
                    if let Some(b) = f.bounds_word() {
                        put(&mut pd, "outOfBounds", vec![Item::Word(b.into())]);
                    }
                    put(&mut pd, "value", field_items(&pf.value));
                }
                Bc::FlowRateInletVelocity(f) => {
                    put(&mut pd, "volumetricFlowRate", f.to_items());
                    if let Some(b) = f.bounds_word() {
                        put(&mut pd, "outOfBounds", vec![Item::Word(b.into())]);
                    }
                    put(&mut pd, "value", field_items(&pf.value));
                }
                Bc::InterstitialInletVelocity { inlet, alpha, .. } => {
                    if alpha != "alpha" {
                        put(&mut pd, "alpha", vec![Item::Word(alpha.clone())]);
                    }
                    put(&mut pd, "inletVelocity", field_items(inlet));
                    put(&mut pd, "value", field_items(&pf.value));
                }
                Bc::TotalPressure {
                    p0,
                    u,
                    phi,
                    uniform,
                } => {
                    if u != "U" {
                        put(&mut pd, "U", vec![Item::Word(u.clone())]);
                    }
                    if phi != "phi" {
                        put(&mut pd, "phi", vec![Item::Word(phi.clone())]);
                    }
                    for (k, w) in [("rho", "rho"), ("psi", "none")] {
                        put(&mut pd, k, vec![Item::Word(w.into())]);
                    }
                    put(&mut pd, "gamma", vec![Item::Label(1)]);
                    match uniform {
                        Some(f) => put(&mut pd, "p0", f.to_items()),
                        None => put(&mut pd, "p0", field_items(p0)),
                    }
                    put(&mut pd, "value", field_items(&pf.value));
                }
                _ => {}
            }
            put_dict(&mut bf, &p.name, pd);
        }
        put_dict(b, "boundaryField", bf);
        f
    }
}

impl<T: FieldValue> VolField<T> {
    /// Updates the `interstitialInletVelocity` patches from the carrier volume fraction's patch
    /// values (OpenFOAM does it in `updateCoeffs`, when the step's first matrix of U is built, after
    /// the cloud has moved and alpha has been set).
    pub fn update_interstitial(&mut self, alpha: &VolField<f64>) {
        for (pf, ap) in self.patches.iter_mut().zip(&alpha.patches) {
            pf.update_interstitial(&ap.value);
        }
    }
}

impl VolField<f64> {
    /// Updates the `totalPressure` patches from the flux `phi` and the velocity's patch values.
    pub fn update_total_pressure(
        &mut self,
        phi: &SurfaceField,
        u: &VolField<nalgebra::Vector3<f64>>,
    ) {
        for ((pf, f), up) in self.patches.iter_mut().zip(&phi.patches).zip(&u.patches) {
            pf.update_total_pressure(f, &up.value);
        }
    }
}

/// A patch condition read under another type's name ([`VolField::read_aliased`]).
#[derive(Clone, Debug)]
pub struct Aliased {
    /// The type name in the file.
    pub type_name: String,
    /// The patch's dictionary as read.
    pub dict: Dict,
}

/// How [`VolField::write_typed`] writes one patch: entries before `type` (v1912 writes some
/// there), the type, word entries, then `value`.
#[derive(Clone, Debug)]
pub struct TypedPatch {
    /// The type name written.
    pub type_name: &'static str,
    /// Keyword and text written before `type`.
    pub before: Vec<(&'static str, String)>,
    /// Keyword and text written after `type`, before `value`.
    pub words: Vec<(&'static str, String)>,
}

/// The generic (binary) file's patches rewritten as `typed` says.
fn retype(f: &mut FoamFile, mesh: &FvMesh, typed: &[Option<TypedPatch>]) {
    let Some(bf) = f
        .body
        .get_exact_mut("boundaryField")
        .and_then(|e| match &mut e.value {
            Value::Dict(d) => Some(d),
            Value::Stream(_) => None,
        })
    else {
        return;
    };
    for (p, t) in mesh.patches.iter().zip(typed) {
        let Some(t) = t else { continue };
        let Some(Value::Dict(pd)) = bf.get_exact_mut(&p.name).map(|e| &mut e.value) else {
            continue;
        };
        let value = pd.get_exact("value").cloned();
        let mut nd = Dict::new(pd.pos.clone());
        for (k, w) in &t.before {
            put(&mut nd, k, vec![Item::Word(w.clone())]);
        }
        put(&mut nd, "type", vec![Item::Word(t.type_name.into())]);
        for (k, w) in &t.words {
            put(&mut nd, k, vec![Item::Word(w.clone())]);
        }
        if let Some(v) = value {
            nd.set_entry(v);
        }
        *pd = nd;
    }
}

/// A Function1 keyword, its `outOfBounds` if not the default, and `value`.
fn function1_entries<'a, T>(
    key: &'static str,
    text: &'a str,
    bounds: Option<&'static str>,
    value: &'a [T],
) -> Vec<PatchEntry<'a, T>> {
    let mut v = vec![PatchEntry::Word(key, text)];
    if let Some(b) = bounds {
        v.push(PatchEntry::Word("outOfBounds", b));
    }
    v.push(PatchEntry::Field("value", value));
    v
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Geometry;
    use crate::mesh::boxmesh::box_mesh;
    use nalgebra::Vector3;

    fn mesh() -> FvMesh {
        let mut m = box_mesh([2, 1, 1], [2.0, 1.0, 1.0]);
        m.patches[0].in_groups = vec!["wall".into()];
        FvMesh::new(&m, &Geometry::new(&m))
    }

    fn parse(text: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("cf-field-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(format!("f{}", text.len()));
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn reads_group_keys_and_macros() {
        let m = mesh();
        let p = parse(
            "dimensions [0 1 -1 0 0 0 0];\ninternalField uniform (1 2 3);\n\
             boundaryField { wall { type fixedValue; value $internalField; } }\n",
        );
        let u = VolField::<Vector3<f64>>::read(&p, &m).unwrap();
        assert_eq!(u.internal, vec![Vector3::new(1.0, 2.0, 3.0); 2]);
        assert_eq!(u.patches[0].bc, Bc::FixedValue);
        assert_eq!(u.patches[0].value.len(), 10);
        assert_eq!(u.patches[0].value[3], Vector3::new(1.0, 2.0, 3.0));
    }

    #[test]
    fn regex_keys_and_evaluation() {
        let m = mesh();
        let p = parse(
            "dimensions [0 2 -2 0 0 0 0];\ninternalField nonuniform List<scalar> 2(1 5);\n\
             boundaryField { \"(wa.*|inlet)\" { type zeroGradient; } }\n",
        );
        let f = VolField::<f64>::read(&p, &m).unwrap();
        let cells = &m.patches[0].face_cells;
        for (v, c) in f.patches[0].value.iter().zip(cells) {
            assert_eq!(*v, [1.0, 5.0][*c as usize]);
        }
        assert!(f.needs_reference());
    }

    #[test]
    fn unknown_condition_lists_the_supported_ones() {
        let m = mesh();
        let p = parse(
            "dimensions [0 2 -2 0 0 0 0];\ninternalField uniform 0;\n\
             boundaryField { walls { type fancyWall; } }\n",
        );
        let e = VolField::<f64>::read(&p, &m).unwrap_err().to_string();
        assert!(e.contains("fancyWall") && e.contains("zeroGradient"), "{e}");
        assert!(e.contains(":3:"), "position in the message: {e}");
    }

    #[test]
    fn time_dependent_conditions_read_at_their_time_and_write_back() {
        let m = mesh();
        let dir = std::env::temp_dir().join(format!("cf-field-t-{}", std::process::id()));
        let t_dir = dir.join("0.3");
        std::fs::create_dir_all(&t_dir).unwrap();
        let path = t_dir.join("U");
        std::fs::write(
            &path,
            "dimensions [0 1 -1 0 0 0 0];\ninternalField uniform (0 0 0);\n\
             boundaryField { walls { type uniformFixedValue; \
             uniformValue table ((0 (0 0 0)) (0.2 (2 0 0)) (0.4 (4 0 0))); } }\n",
        )
        .unwrap();
        let u = VolField::<Vector3<f64>>::read(&path, &m).unwrap();
        // Evaluated at the directory's time, 0.3 s: halfway between the last two rows.
        assert_eq!(u.patches[0].value[0], Vector3::new(3.0, 0.0, 0.0));
        let opts = WriteOptions {
            precision: 0,
            ..Default::default()
        };
        let out = dir.join("0.5");
        std::fs::create_dir_all(&out).unwrap();
        u.write(&m, &out.join("U"), "0.5", &opts).unwrap();
        let back = VolField::<Vector3<f64>>::read(&out.join("U"), &m).unwrap();
        assert_eq!(back.patches[0].bc, u.patches[0].bc);
        // Clamped beyond the table's end.
        assert_eq!(back.patches[0].value[0], Vector3::new(4.0, 0.0, 0.0));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn total_pressure_and_flow_rate_updates() {
        let m = mesh();
        let p = parse(
            "dimensions [0 2 -2 0 0 0 0];\ninternalField uniform 0;\n\
             boundaryField { walls { type totalPressure; p0 uniform 2; } }\n",
        );
        let mut pf = VolField::<f64>::read(&p, &m).unwrap();
        assert_eq!(pf.patches[0].value[0], 2.0, "p0 without a value");
        let mut u = VolField::uniform(
            &m,
            "U",
            Dims::Numeric(vec![0.0; 7]),
            Vector3::new(1.0, 2.0, 0.0),
            vec![Bc::FixedValue],
        );
        let mut phi = SurfaceField::zeros(&m, "phi", Dims::Numeric(vec![0.0; 7]), true);
        phi.patches[0][0] = -1.0;
        pf.update_total_pressure(&phi, &u);
        // Inflow: p0 - |U|^2/2; outflow (phi >= 0): p0.
        assert_eq!(pf.patches[0].value[0], 2.0 - 2.5);
        assert_eq!(pf.patches[0].value[1], 2.0);
        let q = parse(
            "dimensions [0 1 -1 0 0 0 0];\ninternalField uniform (0 0 0);\n\
             boundaryField { walls { type flowRateInletVelocity; volumetricFlowRate 5; } }\n",
        );
        u = VolField::<Vector3<f64>>::read(&q, &m).unwrap();
        let area: f64 = m.patch_mag_sf(&m.patches[0]).iter().sum();
        let flux: f64 = u.patches[0]
            .value
            .iter()
            .zip(&m.sf[m.patches[0].start..])
            .map(|(v, s)| v.dot(s))
            .sum();
        assert!(
            (flux + 5.0).abs() < 1e-12,
            "inflow of 5 m^3/s: {flux} (area {area})"
        );
        let e = parse(
            "dimensions [0 1 -1 0 0 0 0];\ninternalField uniform (0 0 0);\n\
             boundaryField { walls { type flowRateInletVelocity; massFlowRate 5; } }\n",
        );
        let e = VolField::<Vector3<f64>>::read(&e, &m)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("massFlowRate") && e.contains("volumetricFlowRate"),
            "{e}"
        );
        let q = parse(
            "dimensions [0 1 -1 0 0 0 0];\ninternalField uniform 0;\n\
             boundaryField { walls { type flowRateInletVelocity; volumetricFlowRate 5; } }\n",
        );
        let e = VolField::<f64>::read(&q, &m).unwrap_err().to_string();
        assert!(e.contains("applies to vector fields only"), "{e}");
    }

    #[test]
    fn extra_entries_ignored_missing_patches_refused() {
        let m = mesh();
        let p = parse(
            "dimensions [0 2 -2 0 0 0 0];\ninternalField uniform 0;\n\
             boundaryField { walls { type zeroGradient; } outlet { type zeroGradient; } }\n",
        );
        // An entry that matches no patch is ignored, as OpenFOAM ignores it.
        VolField::<f64>::read(&p, &m).unwrap();
        let p =
            parse("dimensions [0 2 -2 0 0 0 0];\ninternalField uniform 0;\nboundaryField { }\n");
        let e = VolField::<f64>::read(&p, &m).unwrap_err().to_string();
        assert!(e.contains("'walls'"), "{e}");
    }

    #[test]
    fn the_file_name_names_the_field_not_the_header() {
        let m = mesh();
        let dir = std::env::temp_dir().join(format!("cf-field-name-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("U.air");
        std::fs::write(
            &p,
            "FoamFile { version 2.0; format ascii; class volVectorField; object U; }
             dimensions [0 1 -1 0 0 0 0];
internalField uniform (0 0 0);
             boundaryField { walls { type noSlip; } }
",
        )
        .unwrap();
        let u = VolField::<Vector3<f64>>::read(&p, &m).unwrap();
        assert_eq!(u.name, "U.air");
    }
}
