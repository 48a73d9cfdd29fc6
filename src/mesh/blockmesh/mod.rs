//! blockMesh: a polyMesh from a `blockMeshDict`, point for point, face for face as OpenFOAM v1912's
//! `blockMesh` writes it.
//!
//! | keyword | meaning |
//! |---|---|
//! | `convertToMeters` / `scale` | factor applied to every point (default 1; <= 0 means 1) |
//! | `vertices` | list of `(x y z)` |
//! | `blocks` | `hex (v0 .. v7) [zone] (nx ny nz) simpleGrading (gx gy gz)` or `edgeGrading (g0 .. g11)`; each `g` a ratio or a list of `(lengthFraction cellFraction ratio)` sections |
//! | `edges` | `arc v1 v2 (x y z)`, `polyLine v1 v2 (points)`, `spline v1 v2 (points)`, `BSpline v1 v2 (points)`, `line v1 v2` |
//! | `boundary` | list of `name { type T; faces (...); }` (types `patch`, `wall`, `empty`, `symmetry`, `symmetryPlane`, `wedge`; `cyclic` with `neighbourPatch`, `transform unknown` or `noOrdering`; `cyclicAMI`); faces as vertex quads or `(block face)` pairs |
//! | `patches` | old syntax: list of `type name (faces)` |
//! | `defaultPatch` | `{ name defaultFaces; type empty; }` for the faces of no patch |
//!
//! Cyclic pairs get v1912's face ordering (the second patch's faces matched to the first's, see
//! [`cyclic`]). Refused with a clear error: projection (`faces`, `geometry`, `project` edges and
//! vertices), non-empty `mergePatchPairs`, blocks other than `hex`, degenerate (collapsed) blocks,
//! named vertices/blocks, the `origin` form of `arc`, cyclics with a rotational or translational
//! transform, and patch types whose boundary entry is not reproduced (`overset`, `mapped*`, ...).
//!
//! ```text
//! vertices ((0 0 0) (1 0 0) (1 1 0) (0 1 0) (0 0 1) (1 0 1) (1 1 1) (0 1 1));
//! blocks (hex (0 1 2 3 4 5 6 7) (10 10 1) simpleGrading (1 1 1));
//! boundary (walls { type wall; faces ((0 4 7 3) (1 2 6 5)); });
//! ```

pub mod block;
pub mod cyclic;
pub mod edges;
pub mod face;
pub mod grading;
pub mod merge;
pub mod shapemesh;

use std::path::Path;

use crate::foam::{self, Dict, Entry, FoamError, FoamResult, Item, Key, List, Pos, Value};
use crate::mesh::{CompactLists, Patch, PolyMesh};

use block::{BlockSpec, HEX_FACES};
use edges::{CurvedEdge, EdgeShape, Knots, V3};
use face::face_centre_normal;
use grading::{Grading, GradingSection};

/// A boundary patch as read from the dictionary.
#[derive(Clone, Debug)]
struct PatchSpec {
    name: String,
    kind: String,
    faces: Vec<Vec<usize>>,
    in_groups: Vec<String>,
    physical_type: Option<String>,
    /// Cyclic or cyclicAMI: neighbour patch, transform and match tolerance.
    cyclic: Option<(String, String, f64)>,
    /// cyclicAMI with `transform rotational`: rotation axis and centre, as written.
    rotation: Option<(Item, Item)>,
}

/// Patch types whose constructor adds the type name to `inGroups`.
fn is_constraint_type(kind: &str) -> bool {
    matches!(
        kind,
        "empty"
            | "symmetry"
            | "symmetryPlane"
            | "wedge"
            | "cyclic"
            | "cyclicAMI"
            | "cyclicSlip"
            | "overset"
    )
}

/// Patch types whose `boundary` entry this module reproduces. (`overset` is left out on purpose: what
/// blockMesh writes for it depends on whether the case's controlDict loads the overset library.)
const SUPPORTED_PATCH_TYPES: &[&str] = &[
    "patch",
    "wall",
    "empty",
    "symmetry",
    "symmetryPlane",
    "wedge",
];

fn err(pos: &Pos, msg: impl Into<String>) -> FoamError {
    FoamError::at(pos, msg)
}

/// The single list value of entry `name`.
fn list_entry<'a>(dict: &'a Dict, name: &str) -> FoamResult<Option<(&'a List, &'a Pos)>> {
    let Some(e) = dict.get(name) else {
        return Ok(None);
    };
    let s = e.stream()?;
    // blockMesh reads the first list of the entry and ignores what follows (a missing `;` before
    // the next keyword is accepted that way).
    match s {
        [Item::List(l), ..] => Ok(Some((l, &e.pos))),
        // `N ( ... )` may reach us as a count followed by the list.
        [Item::Label(_), Item::List(l), ..] => Ok(Some((l, &e.pos))),
        _ => Err(err(&e.pos, format!("'{name}' must be a list ( ... )"))),
    }
}

fn item_label(it: &Item) -> Option<usize> {
    it.as_i64().and_then(|x| usize::try_from(x).ok())
}

fn item_point(it: &Item) -> Option<V3> {
    foam::value::item_vector(it).map(|p| V3::new(p[0], p[1], p[2]))
}

fn item_points(it: &Item) -> Option<Vec<V3>> {
    let l = it.as_list()?;
    let t = l.to_tuples(3)?;
    Some(t.chunks(3).map(|c| V3::new(c[0], c[1], c[2])).collect())
}

fn read_vertices(dict: &Dict) -> FoamResult<Vec<V3>> {
    let Some((l, pos)) = list_entry(dict, "vertices")? else {
        return Err(dict.missing("vertices"));
    };
    if let Some(t) = l.to_tuples(3) {
        return Ok(t.chunks(3).map(|c| V3::new(c[0], c[1], c[2])).collect());
    }
    l.items()
        .iter()
        .enumerate()
        .map(|(i, it)| {
            item_point(it).ok_or_else(|| {
                let what = match it {
                    Item::Word(w) => {
                        format!("'{w}' (named and projected vertices are not supported)")
                    }
                    other => format!("a {}", other.kind()),
                };
                err(
                    pos,
                    format!("vertex {i} must be a point (x y z), found {what}"),
                )
            })
        })
        .collect()
}

fn vertex_label(it: Option<&Item>, n: usize, pos: &Pos, what: &str) -> FoamResult<usize> {
    let it = it.ok_or_else(|| err(pos, format!("{what}: missing vertex label")))?;
    let v = item_label(it).ok_or_else(|| {
        err(
            pos,
            format!(
                "{what}: vertex label must be a non-negative integer, found a {}",
                it.kind()
            ),
        )
    })?;
    if v >= n {
        return Err(err(
            pos,
            format!(
                "{what}: vertex label {v} out of range 0..{}",
                n.saturating_sub(1)
            ),
        ));
    }
    Ok(v)
}

fn read_edges(dict: &Dict, vertices: &[V3]) -> FoamResult<Vec<CurvedEdge>> {
    let Some((l, pos)) = list_entry(dict, "edges")? else {
        return Ok(Vec::new());
    };
    let items = l.items();
    let mut out = Vec::new();
    let mut i = 0;
    let nv = vertices.len();
    while i < items.len() {
        let n = out.len();
        let kind = items[i].as_word().ok_or_else(|| {
            err(
                pos,
                format!(
                    "edge {n}: expected an edge type word, found a {}",
                    items[i].kind()
                ),
            )
        })?;
        let what = format!("edge {n} ({kind})");
        match kind {
            "arc" | "polyLine" | "spline" | "BSpline" | "line" => {}
            "project" | "projectCurve" => {
                return Err(err(
                    pos,
                    format!("{what}: projected edges (geometry) are not supported"),
                ));
            }
            _ => {
                return Err(err(
                    pos,
                    format!(
                        "{what}: unknown edge type '{kind}'; accepted: arc polyLine spline BSpline line"
                    ),
                ));
            }
        }
        let a = vertex_label(items.get(i + 1), nv, pos, &what)?;
        let b = vertex_label(items.get(i + 2), nv, pos, &what)?;
        i += 3;
        let (pa, pb) = (vertices[a], vertices[b]);
        let edge = match kind {
            "line" => CurvedEdge {
                start: a,
                end: b,
                p_start: pa,
                p_end: pb,
                shape: EdgeShape::Line,
            },
            "arc" => {
                if matches!(items.get(i), Some(Item::Word(w)) if w == "origin") {
                    return Err(err(
                        pos,
                        format!(
                            "{what}: the 'origin' form of arc is not supported (v1912 reads a mid point)"
                        ),
                    ));
                }
                let mid = items.get(i).and_then(item_point).ok_or_else(|| {
                    err(pos, format!("{what}: expected the arc's mid point (x y z)"))
                })?;
                i += 1;
                CurvedEdge::arc(a, b, pa, mid, pb).ok_or_else(|| {
                    err(
                        pos,
                        format!("{what}: the three points of the arc are collinear"),
                    )
                })?
            }
            _ => {
                let mut pts = items.get(i).and_then(item_points).ok_or_else(|| {
                    err(
                        pos,
                        format!("{what}: expected a list of points ((x y z) ...)"),
                    )
                })?;
                i += 1;
                pts.insert(0, pa);
                pts.push(pb);
                let k = Knots::new(pts);
                let shape = match kind {
                    "polyLine" => EdgeShape::PolyLine(k),
                    "spline" => EdgeShape::CatmullRom(k),
                    _ => EdgeShape::BSpline(k),
                };
                CurvedEdge {
                    start: a,
                    end: b,
                    p_start: pa,
                    p_end: pb,
                    shape,
                }
            }
        };
        out.push(edge);
    }
    Ok(out)
}

fn read_grading(it: &Item, pos: &Pos, what: &str) -> FoamResult<Grading> {
    if let Some(x) = it.as_f64() {
        return Ok(Grading::simple(x));
    }
    let bad = || {
        err(
            pos,
            format!(
                "{what}: a grading must be a ratio or a list of ratios and (lengthFraction cellFraction ratio) sections"
            ),
        )
    };
    let l = it.as_list().ok_or_else(bad)?;
    let mut sections = Vec::new();
    for s in l.items() {
        if let Some(x) = s.as_f64() {
            sections.push(GradingSection {
                block_fraction: 1.0,
                div_fraction: 1.0,
                expansion: x,
            });
        } else {
            let v = s.as_list().and_then(List::to_scalars).ok_or_else(bad)?;
            if v.len() != 3 {
                return Err(bad());
            }
            sections.push(GradingSection {
                block_fraction: v[0],
                div_fraction: v[1],
                expansion: v[2],
            });
        }
    }
    if sections.is_empty() {
        return Err(bad());
    }
    Ok(Grading::sections(sections))
}

fn read_blocks(dict: &Dict, nv: usize) -> FoamResult<Vec<BlockSpec>> {
    let Some((l, pos)) = list_entry(dict, "blocks")? else {
        return Err(dict.missing("blocks"));
    };
    let items = l.items();
    let mut out = Vec::new();
    let mut i = 0;
    while i < items.len() {
        let b = out.len();
        let model = items[i].as_word().ok_or_else(|| {
            err(
                pos,
                format!(
                    "block {b}: expected a cell shape (hex), found a {}",
                    items[i].kind()
                ),
            )
        })?;
        if model != "hex" {
            return Err(err(
                pos,
                format!("block {b}: shape '{model}' is not supported; only hex blocks are"),
            ));
        }
        let what = format!("block {b}");
        let labels = items
            .get(i + 1)
            .and_then(Item::as_list)
            .and_then(List::to_labels)
            .ok_or_else(|| {
                err(
                    pos,
                    format!("{what}: expected the vertex labels (v0 .. v7)"),
                )
            })?;
        // blockMesh uses the first 8 labels of a longer list (range-checking them all).
        if labels.len() < 8 {
            return Err(err(
                pos,
                format!(
                    "{what}: a hex needs 8 vertex labels, found {}",
                    labels.len()
                ),
            ));
        }
        let mut verts = [0usize; 8];
        for (k, &v) in labels.iter().enumerate() {
            if v < 0 || v as usize >= nv {
                return Err(err(
                    pos,
                    format!(
                        "{what}: vertex label {v} out of range 0..{}",
                        nv.saturating_sub(1)
                    ),
                ));
            }
            if k < 8 {
                verts[k] = v as usize;
            }
        }
        i += 2;
        let mut zone = None;
        if let Some(Item::Word(w)) = items.get(i) {
            zone = Some(w.clone());
            i += 1;
        }
        let counts = items
            .get(i)
            .and_then(Item::as_list)
            .and_then(List::to_labels)
            .filter(|c| c.len() == 3 && c.iter().all(|&x| x > 0))
            .ok_or_else(|| {
                err(
                    pos,
                    format!("{what}: expected the cell counts (nx ny nz), three positive integers"),
                )
            })?;
        i += 1;
        // The grading keyword's spelling is not checked by blockMesh either.
        if let Some(Item::Word(_)) = items.get(i) {
            i += 1;
        }
        let glist = items.get(i).and_then(Item::as_list).ok_or_else(|| {
            err(
                pos,
                format!("{what}: expected simpleGrading (...) or edgeGrading (...)"),
            )
        })?;
        i += 1;
        let g: Vec<Grading> = glist
            .items()
            .iter()
            .map(|it| read_grading(it, pos, &what))
            .collect::<FoamResult<_>>()?;
        let grading = match g.len() {
            0 => vec![Grading::simple(1.0); 12],
            1 => vec![g[0].clone(); 12],
            3 => (0..12).map(|e| g[e / 4].clone()).collect(),
            12 => g,
            n => {
                return Err(err(
                    pos,
                    format!(
                        "{what}: {n} gradings given; accepted: 1, 3 (simpleGrading) or 12 (edgeGrading)"
                    ),
                ));
            }
        };
        out.push(BlockSpec {
            verts,
            n: [counts[0] as usize, counts[1] as usize, counts[2] as usize],
            grading,
            zone,
        });
    }
    Ok(out)
}

fn check_block(b: &BlockSpec, vertices: &[V3], idx: usize, pos: &Pos) -> FoamResult<()> {
    let mut s = b.verts;
    s.sort_unstable();
    if s.windows(2).any(|w| w[0] == w[1]) {
        return Err(err(
            pos,
            format!(
                "block {idx} {:?} repeats a vertex (a collapsed block); degenerate blocks are not supported",
                b.verts
            ),
        ));
    }
    let pts: Vec<V3> = b.verts.iter().map(|&v| vertices[v]).collect();
    let centre = pts.iter().fold(V3::zeros(), |a, p| a + p) / 8.0;
    let mut outward = 0;
    let mut inward = Vec::new();
    for (fi, f) in HEX_FACES.iter().enumerate() {
        let fp: Vec<V3> = f.iter().map(|&k| pts[k]).collect();
        let (fc, fnrm) = face_centre_normal(&fp);
        if fnrm.norm() > crate::constants::SMALL {
            if (fc - centre).dot(&fnrm) > 0.0 {
                outward += 1;
            } else {
                inward.push(fi);
            }
        } else {
            outward += 1;
        }
    }
    if outward == 0 {
        return Err(err(
            pos,
            format!(
                "block {idx} {:?} is inside-out (zero or negative volume)",
                b.verts
            ),
        ));
    }
    if !inward.is_empty() {
        return Err(err(
            pos,
            format!(
                "block {idx} {:?} has inward-pointing faces {inward:?} (zero or negative volume: flat, twisted or wrongly numbered)",
                b.verts
            ),
        ));
    }
    Ok(())
}

fn read_patch_faces(it: Option<&Item>, pos: &Pos, name: &str) -> FoamResult<Vec<Vec<usize>>> {
    let l = it.and_then(Item::as_list).ok_or_else(|| {
        err(
            pos,
            format!("patch '{name}': faces must be a list of faces ((a b c d) ...)"),
        )
    })?;
    let (off, data) = l.to_ragged().ok_or_else(|| {
        err(
            pos,
            format!("patch '{name}': faces must be lists of vertex labels"),
        )
    })?;
    let mut out = Vec::with_capacity(off.len().saturating_sub(1));
    for w in off.windows(2) {
        let f: Option<Vec<usize>> = data[w[0]..w[1]]
            .iter()
            .map(|&x| usize::try_from(x).ok())
            .collect();
        out.push(f.ok_or_else(|| err(pos, format!("patch '{name}': negative vertex label")))?);
    }
    Ok(out)
}

fn read_words(items: &[Item]) -> Vec<String> {
    let mut out = Vec::new();
    for it in items {
        match it {
            Item::Word(w) | Item::Str(w) => out.push(w.clone()),
            Item::List(l) => out.extend(read_words(&l.items())),
            _ => {}
        }
    }
    out
}

fn read_patches(dict: &Dict) -> FoamResult<(Vec<PatchSpec>, Pos)> {
    let mut out: Vec<PatchSpec> = Vec::new();
    let mut where_ = dict.pos.clone();
    if let Some((l, pos)) = list_entry(dict, "boundary")? {
        where_ = pos.clone();
        let items = l.items();
        let mut i = 0;
        while i < items.len() {
            let name = items[i]
                .as_word()
                .ok_or_else(|| {
                    err(
                        pos,
                        format!(
                            "boundary: expected a patch name, found a {}",
                            items[i].kind()
                        ),
                    )
                })?
                .to_string();
            let pd = items.get(i + 1).and_then(Item::as_dict).ok_or_else(|| {
                err(
                    pos,
                    format!(
                        "boundary: patch '{name}' must be a dictionary {{ type ...; faces (...); }}"
                    ),
                )
            })?;
            i += 2;
            let kind = pd.word("type")?.to_string();
            let fe = pd.require("faces")?;
            let faces = read_patch_faces(fe.stream()?.first(), &fe.pos, &name)?;
            let in_groups = match pd.get("inGroups") {
                Some(e) => read_words(e.stream()?),
                None => Vec::new(),
            };
            let physical_type = match pd.get("physicalType") {
                Some(_) => Some(pd.word("physicalType")?.to_string()),
                None => None,
            };
            let mut rotation = None;
            let cyclic = if kind == "cyclic" || kind == "cyclicAMI" {
                let nbr = pd.word("neighbourPatch")?.to_string();
                let tr = pd.word_or("transform", "unknown")?.to_string();
                let rotational_ami = kind == "cyclicAMI" && tr == "rotational";
                if tr != "unknown" && tr != "noOrdering" && !rotational_ami {
                    let e = pd.require("transform")?;
                    return Err(err(
                        &e.pos,
                        format!(
                            "patch '{name}': {kind} transform '{tr}' is not supported; accepted: \
                             unknown noOrdering (and rotational for cyclicAMI)"
                        ),
                    ));
                }
                if kind == "cyclicAMI" {
                    // Other keywords change what the patch writes: not reproduced.
                    let known = [
                        "type",
                        "faces",
                        "neighbourPatch",
                        "transform",
                        "matchTolerance",
                        "inGroups",
                        "rotationAxis",
                        "rotationCentre",
                    ];
                    if let Some(e) = pd.entries.iter().find(|e| !known.contains(&e.key.as_str())) {
                        return Err(err(
                            &e.pos,
                            format!(
                                "patch '{name}': cyclicAMI keyword '{}' is not supported",
                                e.key.as_str()
                            ),
                        ));
                    }
                }
                if rotational_ami {
                    let ax = pd.single("rotationAxis")?.0.clone();
                    let ce = pd.single("rotationCentre")?.0.clone();
                    rotation = Some((ax, ce));
                }
                Some((nbr, tr, pd.scalar_or("matchTolerance", 1e-4)?))
            } else {
                None
            };
            out.push(PatchSpec {
                name,
                kind,
                faces,
                in_groups,
                physical_type,
                cyclic,
                rotation,
            });
        }
    } else if let Some((l, pos)) = list_entry(dict, "patches")? {
        where_ = pos.clone();
        let items = l.items();
        let mut i = 0;
        while i < items.len() {
            let kind = items[i].as_word();
            let name = items.get(i + 1).and_then(Item::as_word);
            let (Some(kind), Some(name)) = (kind, name) else {
                return Err(err(pos, "patches: expected `type name (faces)` triples"));
            };
            if kind == "cyclic" {
                return Err(err(
                    pos,
                    format!(
                        "patches: old-style cyclic '{name}' (OpenFOAM refuses it too); use the 'boundary' syntax"
                    ),
                ));
            }
            let faces = read_patch_faces(items.get(i + 2), pos, name)?;
            i += 3;
            out.push(PatchSpec {
                name: name.to_string(),
                kind: kind.to_string(),
                faces,
                in_groups: Vec::new(),
                physical_type: None,
                cyclic: None,
                rotation: None,
            });
        }
    }
    for (k, p) in out.iter().enumerate() {
        if out[..k].iter().any(|q| q.name == p.name) {
            return Err(err(&where_, format!("duplicate patch '{}'", p.name)));
        }
    }
    Ok((out, where_))
}

fn refuse_nonempty(dict: &Dict, key: &str, why: &str) -> FoamResult<()> {
    if let Some(e) = dict.get(key) {
        let empty = match &e.value {
            Value::Dict(d) => d.entries.is_empty(),
            Value::Stream(s) => match s.as_slice() {
                [] => true,
                [Item::List(l)] => l.is_empty(),
                [Item::Label(0), Item::List(l)] => l.is_empty(),
                _ => false,
            },
        };
        if !empty {
            return Err(err(&e.pos, format!("'{key}' is not supported: {why}")));
        }
    }
    Ok(())
}

fn make_patch(p: &PatchSpec, start: usize, size: usize, pos: &Pos) -> Patch {
    let (name, kind) = (p.name.as_str(), p.kind.as_str());
    let mut in_groups: Vec<String> = p.in_groups.clone();
    let auto = if kind == "wall" {
        Some("wall")
    } else if is_constraint_type(kind) {
        Some(kind)
    } else {
        None
    };
    if let Some(g) = auto
        && !in_groups.iter().any(|x| x == g)
    {
        in_groups.push(g.to_string());
    }
    let mut extra = Dict::new(pos.clone());
    let mut add = |key: &str, value: Item| {
        extra.entries.push(Entry {
            key: Key::Word(key.into()),
            value: Value::Stream(vec![value]),
            pos: pos.clone(),
        });
    };
    if let Some(t) = &p.physical_type {
        add("physicalType", Item::Word(t.clone()));
    }
    if let Some((nbr, tr, tol)) = &p.cyclic {
        add("matchTolerance", Item::Scalar(*tol));
        add("transform", Item::Word(tr.clone()));
        add("neighbourPatch", Item::Word(nbr.clone()));
    }
    if let Some((axis, centre)) = &p.rotation {
        add("rotationAxis", axis.clone());
        add("rotationCentre", centre.clone());
    }
    Patch {
        name: name.to_string(),
        kind: kind.to_string(),
        start,
        size,
        in_groups,
        extra,
    }
}

/// Generates the mesh described by a `blockMeshDict` (its parsed body), as Debian's OpenFOAM v1912
/// `blockMesh` does: same points (m, scaled), point order, faces, owner, neighbour and patches.
pub fn block_mesh(dict: &Dict) -> FoamResult<PolyMesh> {
    refuse_nonempty(
        dict,
        "mergePatchPairs",
        "merging patch pairs (stitching) is not implemented",
    )?;
    refuse_nonempty(
        dict,
        "faces",
        "projected block faces need geometry, which is not implemented",
    )?;
    refuse_nonempty(
        dict,
        "geometry",
        "projection onto geometry is not implemented",
    )?;
    refuse_nonempty(dict, "namedVertices", "named vertices are not implemented")?;
    refuse_nonempty(dict, "namedBlocks", "named blocks are not implemented")?;

    let mut scale = if dict.contains("convertToMeters") {
        dict.scalar("convertToMeters")?
    } else {
        dict.scalar_or("scale", 1.0)?
    };
    if scale <= 0.0 {
        scale = 1.0;
    }
    let (mut default_name, mut default_type) = ("defaultFaces".to_string(), "empty".to_string());
    if let Some(d) = dict.opt_dict("defaultPatch")? {
        default_name = d.word_or("name", "defaultFaces")?.to_string();
        default_type = d.word_or("type", "empty")?.to_string();
    }

    let vertices = read_vertices(dict)?;
    let edges = read_edges(dict, &vertices)?;
    let blocks = read_blocks(dict, vertices.len())?;
    let bpos = dict.require("blocks")?.pos.clone();
    for (i, b) in blocks.iter().enumerate() {
        check_block(b, &vertices, i, &bpos)?;
    }
    let (mut patches, ppos) = read_patches(dict)?;
    for p in &patches {
        if let Some((nbr, _, _)) = &p.cyclic {
            if !patches.iter().any(|q| &q.name == nbr && q.kind == p.kind) {
                return Err(err(
                    &ppos,
                    format!(
                        "cyclic patch '{}': neighbourPatch '{nbr}' is not a cyclic patch of this mesh",
                        p.name
                    ),
                ));
            }
            continue;
        }
        if !SUPPORTED_PATCH_TYPES.contains(&p.kind.as_str()) {
            return Err(err(
                &ppos,
                format!(
                    "patch '{}': type '{}' is not supported; accepted: {}",
                    p.name,
                    p.kind,
                    SUPPORTED_PATCH_TYPES.join(" ")
                ),
            ));
        }
    }

    // Patch faces given as (block face) pairs.
    for p in &mut patches {
        for f in &mut p.faces {
            if f.len() == 2 {
                let (b, s) = (f[0], f[1]);
                if b >= blocks.len() || s >= 6 {
                    return Err(err(
                        &ppos,
                        format!("patch '{}': block face ({b} {s}) out of range", p.name),
                    ));
                }
                *f = HEX_FACES[s].iter().map(|&k| blocks[b].verts[k]).collect();
            } else if let Some(&v) = f.iter().find(|&&v| v >= vertices.len()) {
                return Err(err(
                    &ppos,
                    format!(
                        "patch '{}': vertex label {v} out of range 0..{}",
                        p.name,
                        vertices.len().saturating_sub(1)
                    ),
                ));
            }
        }
    }

    // The topology: one cell per block.
    let bverts: Vec<[usize; 8]> = blocks.iter().map(|b| b.verts).collect();
    let pfaces: Vec<Vec<Vec<usize>>> = patches.iter().map(|p| p.faces.clone()).collect();
    let topo = shapemesh::from_hexes(vertices.len(), &bverts, &pfaces).map_err(|m| {
        let named = patches.iter().enumerate().fold(m, |m, (k, p)| {
            m.replace(
                &format!("of patch {k} "),
                &format!("of patch '{}' ", p.name),
            )
        });
        err(&ppos, named)
    })?;

    let grids: Vec<block::BlockGrid> = blocks
        .iter()
        .map(|b| block::block_grid(b, &vertices, &edges))
        .collect();
    let merged =
        merge::merge_blocks(&topo, &bverts, &vertices, &grids).map_err(|m| err(&bpos, m))?;

    let mut points = vec![V3::zeros(); merged.n_points];
    for (b, g) in grids.iter().enumerate() {
        let off = merged.offsets[b];
        for (i, p) in g.points.iter().enumerate() {
            points[merged.map[off + i]] = scale * p;
        }
    }
    let mut cells: Vec<[usize; 8]> = Vec::with_capacity(grids.iter().map(|g| g.n_cells()).sum());
    for (b, g) in grids.iter().enumerate() {
        let off = merged.offsets[b];
        for c in g.cells() {
            let m = c.map(|l| merged.map[off + l]);
            let mut s = m;
            s.sort_unstable();
            if s.windows(2).any(|w| w[0] == w[1]) {
                return Err(err(
                    &bpos,
                    format!("block {b} has collapsed cells; degenerate blocks are not supported"),
                ));
            }
            cells.push(m);
        }
    }

    // Patch faces of the final mesh, block face by block face of each topology patch.
    let mut names: Vec<PatchSpec> = patches
        .iter()
        .map(|p| PatchSpec {
            faces: Vec::new(),
            ..p.clone()
        })
        .collect();
    let mut ranges = topo.patches.clone();
    if topo.n_default > 0 {
        if !SUPPORTED_PATCH_TYPES.contains(&default_type.as_str()) {
            return Err(err(
                &ppos,
                format!(
                    "defaultPatch type '{default_type}' is not supported; accepted: {}",
                    SUPPORTED_PATCH_TYPES.join(" ")
                ),
            ));
        }
        if let Some(k) = names.iter().position(|n| n.name == default_name) {
            // blockMesh reuses an empty last patch of the default name, and fails otherwise.
            if k + 1 != names.len() || ranges[k].1 != 0 {
                return Err(err(
                    &ppos,
                    format!(
                        "default patch '{default_name}' already has faces or is not the last patch"
                    ),
                ));
            }
            ranges[k] = (topo.faces.len() - topo.n_default, topo.n_default);
        } else {
            names.push(PatchSpec {
                name: default_name.clone(),
                kind: default_type.clone(),
                faces: Vec::new(),
                in_groups: Vec::new(),
                physical_type: None,
                cyclic: None,
                rotation: None,
            });
            ranges.push((topo.faces.len() - topo.n_default, topo.n_default));
        }
    }
    let mut final_patches: Vec<Vec<Vec<usize>>> = Vec::with_capacity(ranges.len());
    for &(start, size) in &ranges {
        let mut faces = Vec::new();
        for f in start..start + size {
            let b = topo.owner[f];
            let side = topo.cell_faces[b].iter().position(|&x| x == f).unwrap_or(0);
            let off = merged.offsets[b];
            for q in grids[b].side_faces(side) {
                faces.push(
                    q.iter()
                        .map(|&l| merged.map[off + l])
                        .collect::<Vec<usize>>(),
                );
            }
        }
        final_patches.push(faces);
    }

    let mut mesh =
        shapemesh::from_hexes(points.len(), &cells, &final_patches).map_err(|m| err(&ppos, m))?;
    if mesh.n_default > 0 {
        return Err(err(
            &ppos,
            format!("{} mesh faces are in no patch", mesh.n_default),
        ));
    }
    // blockMesh orders the faces of each cyclic pair's second patch to match the first.
    for (k, p) in names.iter().enumerate() {
        let Some((nbr, tr, tol)) = &p.cyclic else {
            continue;
        };
        let Some(j) = names.iter().position(|q| &q.name == nbr) else {
            continue;
        };
        if j < k && tr == "unknown" && p.kind == "cyclic" {
            cyclic::order_pair(
                &points,
                &mut mesh.faces,
                &mut mesh.owner,
                mesh.patches[j],
                mesh.patches[k],
                *tol,
            )
            .map_err(|m| {
                err(
                    &ppos,
                    format!("cyclic patches '{}' and '{}': {m}", names[j].name, p.name),
                )
            })?;
        }
    }

    let mut faces = CompactLists::new();
    faces.data.reserve(mesh.faces.len() * 4);
    faces.offsets.reserve(mesh.faces.len());
    for f in &mesh.faces {
        faces.push(f);
    }
    let out_patches = names
        .iter()
        .zip(&mesh.patches)
        .map(|(p, &(start, size))| make_patch(p, start, size, &ppos))
        .collect();
    Ok(PolyMesh {
        points,
        faces,
        owner: mesh.owner,
        neighbour: mesh.neighbour,
        patches: out_patches,
    })
}

/// Reads `system/blockMeshDict` (or `constant/polyMesh/blockMeshDict`, as v1912 also accepts) of a case
/// and generates its mesh with [`block_mesh`].
pub fn block_mesh_case(case_dir: &Path) -> FoamResult<PolyMesh> {
    let sys = case_dir.join("system").join("blockMeshDict");
    let cons = case_dir
        .join("constant")
        .join("polyMesh")
        .join("blockMeshDict");
    let exists = |p: &Path| {
        p.is_file() || p.with_extension("gz").is_file() || {
            let mut s = p.as_os_str().to_owned();
            s.push(".gz");
            Path::new(&s).is_file()
        }
    };
    let path = if exists(&sys) {
        sys
    } else if exists(&cons) {
        cons
    } else {
        return Err(FoamError::file(
            &sys,
            "no blockMeshDict in system/ or constant/polyMesh/",
        ));
    };
    let f = foam::read_file(&path)?;
    block_mesh(&f.body)
}
