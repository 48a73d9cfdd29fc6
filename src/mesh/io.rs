//! Reading and writing `constant/polyMesh` (`points`, `faces`, `owner`, `neighbour`, `boundary`), ASCII or
//! binary, plain or gzipped, with the checks that make later code safe to index without bounds worries.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use crate::foam::write::{Format, WriteOptions, write_file};
use crate::foam::{Dict, Entry, FoamError, FoamFile, FoamResult, Item, Key, List, Pos, Value};

use super::polymesh::{CompactLists, Patch, PolyMesh};

/// The five files of a polyMesh, in reading order.
pub const POLYMESH_FILES: [&str; 5] = ["points", "faces", "owner", "neighbour", "boundary"];

/// Reads the polyMesh in `dir` (usually `case/constant/polyMesh`) and validates its topology.
pub fn read_polymesh(dir: &Path) -> FoamResult<PolyMesh> {
    let points = read_one(dir, "points")?;
    let faces = read_one(dir, "faces")?;
    let owner = read_one(dir, "owner")?;
    let neighbour = read_one(dir, "neighbour")?;
    let boundary = read_one(dir, "boundary")?;
    polymesh_from_files(&points, &faces, &owner, &neighbour, &boundary)
}

/// Reads `dir/name` (or `dir/name.gz`), with a clear error when neither exists.
fn read_one(dir: &Path, name: &str) -> FoamResult<FoamFile> {
    let path = dir.join(name);
    let gz = dir.join(format!("{name}.gz"));
    if !path.is_file() && !gz.is_file() {
        return Err(FoamError::file(
            &path,
            format!(
                "polyMesh file '{name}' is missing (looked for {name} and {name}.gz in {}); a polyMesh \
                 needs points, faces, owner, neighbour and boundary",
                dir.display()
            ),
        ));
    }
    let mut f = crate::foam::read_file(&path)?;
    if f.path.is_none() {
        f.path = Some(if path.is_file() { path } else { gz });
    }
    Ok(f)
}

/// The path a parsed file came from, for error messages.
fn file_path(f: &FoamFile, fallback: &str) -> PathBuf {
    f.path.clone().unwrap_or_else(|| PathBuf::from(fallback))
}

/// The `i`-th top-level list of a file.
fn top_list<'a>(f: &'a FoamFile, i: usize, what: &str, name: &str) -> FoamResult<&'a List> {
    let lists: Vec<&List> = f.items.iter().filter_map(Item::as_list).collect();
    lists.get(i).copied().ok_or_else(|| {
        FoamError::file(
            &file_path(f, name),
            format!("expected {what} as a top-level list `N ( ... )`, found none"),
        )
    })
}

/// Converts integer labels to `usize`, rejecting negative ones.
fn to_usize(v: &[i64], f: &FoamFile, name: &str, what: &str) -> FoamResult<Vec<usize>> {
    let mut out = Vec::with_capacity(v.len());
    for (i, &x) in v.iter().enumerate() {
        if x < 0 {
            return Err(FoamError::file(
                &file_path(f, name),
                format!("{what} {i} is negative ({x}); labels must be >= 0"),
            ));
        }
        out.push(x as usize);
    }
    Ok(out)
}

fn labels_of(f: &FoamFile, name: &str) -> FoamResult<Vec<usize>> {
    let l = top_list(f, 0, "a labelList", name)?;
    let v = l.to_labels().ok_or_else(|| {
        FoamError::file(
            &file_path(f, name),
            "expected a labelList (a list of integers)",
        )
    })?;
    to_usize(&v, f, name, "entry")
}

/// The neighbour list. Old meshes (OpenFOAM 1.x) pad it to one entry per face with -1 for boundary
/// faces; like OpenFOAM, such a list is cut at its first -1 (the rest must be -1 too).
fn neighbour_of(f: &FoamFile, n_owner: usize) -> FoamResult<Vec<usize>> {
    let l = top_list(f, 0, "a labelList", "neighbour")?;
    let mut v = l.to_labels().ok_or_else(|| {
        FoamError::file(
            &file_path(f, "neighbour"),
            "expected a labelList (a list of integers)",
        )
    })?;
    if v.len() == n_owner
        && let Some(first) = v.iter().position(|&x| x == -1)
        && v[first..].iter().all(|&x| x == -1)
    {
        v.truncate(first);
    }
    to_usize(&v, f, "neighbour", "entry")
}

fn points_of(f: &FoamFile) -> FoamResult<Vec<Vector3<f64>>> {
    let l = top_list(f, 0, "a vectorField", "points")?;
    let data = l.to_tuples(3).ok_or_else(|| {
        FoamError::file(
            &file_path(f, "points"),
            "expected a vectorField: a list of (x y z) points",
        )
    })?;
    Ok(data
        .chunks_exact(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]))
        .collect())
}

fn faces_of(f: &FoamFile) -> FoamResult<CompactLists> {
    let path = file_path(f, "faces");
    let (offsets, data) = if f.class() == Some("faceCompactList") {
        // Two top-level label lists: the start of each face (plus the end), then all point labels.
        let off = top_list(f, 0, "the offsets of a faceCompactList", "faces")?
            .to_labels()
            .ok_or_else(|| FoamError::file(&path, "faceCompactList offsets must be integers"))?;
        let dat = top_list(f, 1, "the point labels of a faceCompactList", "faces")?
            .to_labels()
            .ok_or_else(|| FoamError::file(&path, "faceCompactList labels must be integers"))?;
        let off = to_usize(&off, f, "faces", "faceCompactList offset")?;
        if off.first().copied().unwrap_or(0) != 0 {
            return Err(FoamError::file(
                &path,
                "faceCompactList offsets must start at 0",
            ));
        }
        if off.windows(2).any(|w| w[1] < w[0]) {
            return Err(FoamError::file(
                &path,
                "faceCompactList offsets must not decrease",
            ));
        }
        if off.last().copied().unwrap_or(0) != dat.len() {
            return Err(FoamError::file(
                &path,
                format!(
                    "faceCompactList: last offset {} differs from the number of point labels {}",
                    off.last().copied().unwrap_or(0),
                    dat.len()
                ),
            ));
        }
        let off = if off.is_empty() { vec![0] } else { off };
        (off, dat)
    } else {
        let l = top_list(f, 0, "a faceList", "faces")?;
        l.to_ragged().ok_or_else(|| {
            FoamError::file(
                &path,
                "expected a faceList: a list of faces, each `n(p0 p1 ...)` of point labels",
            )
        })?
    };
    let data = to_usize(&data, f, "faces", "point label")?;
    Ok(CompactLists { offsets, data })
}

fn patches_of(f: &FoamFile) -> FoamResult<Vec<Patch>> {
    let path = file_path(f, "boundary");
    let l = top_list(
        f,
        0,
        "a list of patches `N ( name { ... } ... )`",
        "boundary",
    )?;
    let items = match l {
        List::Items(v) => v.clone(),
        other if other.is_empty() => Vec::new(),
        _ => {
            return Err(FoamError::file(
                &path,
                "expected a list of patches `name { type ..; nFaces ..; startFace ..; }`",
            ));
        }
    };
    if items.len() % 2 != 0 {
        return Err(FoamError::file(
            &path,
            "the patch list must alternate names and dictionaries `name { ... }`",
        ));
    }
    let mut patches = Vec::with_capacity(items.len() / 2);
    for pair in items.chunks_exact(2) {
        let (Some(name), Some(d)) = (pair[0].as_word(), pair[1].as_dict()) else {
            return Err(FoamError::file(
                &path,
                format!(
                    "a patch must be `name {{ ... }}`, found a {} then a {}",
                    pair[0].kind(),
                    pair[1].kind()
                ),
            ));
        };
        let kind = d.word("type")?.to_string();
        let size = d.label("nFaces")?;
        let start = d.label("startFace")?;
        if size < 0 || start < 0 {
            return Err(FoamError::at(
                &d.pos,
                format!("patch '{name}': nFaces ({size}) and startFace ({start}) must be >= 0"),
            ));
        }
        let mut in_groups = Vec::new();
        if let Some(e) = d.get_exact("inGroups") {
            let s = e.stream()?;
            let words = match s {
                [Item::List(l)] => l.items(),
                _ => Vec::new(),
            };
            for w in words {
                match w.as_word() {
                    Some(w) => in_groups.push(w.to_string()),
                    None => {
                        return Err(FoamError::at(
                            &e.pos,
                            format!("patch '{name}': inGroups must be a list of words"),
                        ));
                    }
                }
            }
        }
        let mut extra = Dict::new(d.pos.clone());
        for e in &d.entries {
            if !matches!(e.key.as_str(), "type" | "nFaces" | "startFace" | "inGroups") {
                extra.entries.push(e.clone());
            }
        }
        patches.push(Patch {
            name: name.to_string(),
            kind,
            start: start as usize,
            size: size as usize,
            in_groups,
            extra,
        });
    }
    Ok(patches)
}

/// Builds a [`PolyMesh`] from the five parsed files and validates it.
pub fn polymesh_from_files(
    points: &FoamFile,
    faces: &FoamFile,
    owner: &FoamFile,
    neighbour: &FoamFile,
    boundary: &FoamFile,
) -> FoamResult<PolyMesh> {
    let owner_labels = labels_of(owner, "owner")?;
    let mesh = PolyMesh {
        points: points_of(points)?,
        faces: faces_of(faces)?,
        neighbour: neighbour_of(neighbour, owner_labels.len())?,
        owner: owner_labels,
        patches: patches_of(boundary)?,
    };
    let paths = [
        file_path(faces, "faces"),
        file_path(owner, "owner"),
        file_path(neighbour, "neighbour"),
        file_path(boundary, "boundary"),
    ];
    validate_with(&mesh, &paths)?;
    Ok(mesh)
}

/// Checks the topology of a mesh: counts, label ranges, patch ranges, internal-face ordering basics.
pub fn validate(mesh: &PolyMesh) -> FoamResult<()> {
    let paths = ["faces", "owner", "neighbour", "boundary"].map(PathBuf::from);
    validate_with(mesh, &paths)
}

fn validate_with(mesh: &PolyMesh, paths: &[PathBuf; 4]) -> FoamResult<()> {
    let [faces_p, owner_p, nei_p, bnd_p] = paths;
    let np = mesh.points.len();
    let nf = mesh.faces.len();
    if mesh.faces.offsets.first().copied() != Some(0)
        || mesh.faces.offsets.last().copied() != Some(mesh.faces.data.len())
        || mesh.faces.offsets.windows(2).any(|w| w[1] < w[0])
    {
        return Err(FoamError::file(faces_p, "inconsistent face offsets"));
    }
    for (i, f) in mesh.faces.iter().enumerate() {
        if f.len() < 3 {
            return Err(FoamError::file(
                faces_p,
                format!("face {i} has {} points; a face needs at least 3", f.len()),
            ));
        }
        if let Some(&p) = f.iter().find(|&&p| p >= np) {
            return Err(FoamError::file(
                faces_p,
                format!("face {i} uses point {p}, out of range: there are {np} points"),
            ));
        }
    }
    if mesh.owner.len() != nf {
        return Err(FoamError::file(
            owner_p,
            format!(
                "owner has {} entries but there are {nf} faces; owner needs one cell per face",
                mesh.owner.len()
            ),
        ));
    }
    let ni = mesh.neighbour.len();
    if ni > nf {
        return Err(FoamError::file(
            nei_p,
            format!("neighbour has {ni} entries, more than the {nf} faces (owner entries)"),
        ));
    }
    let nc = mesh.n_cells();
    if nc == 0 && nf > 0 {
        return Err(FoamError::file(owner_p, "no cell is referenced"));
    }
    // Every cell between 0 and nCells-1 must own or neighbour a face, or its geometry is undefined.
    let mut used = vec![false; nc];
    for &c in mesh.owner.iter().chain(&mesh.neighbour) {
        used[c] = true;
    }
    if let Some(c) = used.iter().position(|u| !u) {
        return Err(FoamError::file(
            owner_p,
            format!("cell {c} has no face (cells are numbered 0..{nc} from owner and neighbour)"),
        ));
    }
    for (i, (&o, &n)) in mesh.owner.iter().zip(&mesh.neighbour).enumerate() {
        if o == n {
            return Err(FoamError::file(
                nei_p,
                format!("internal face {i} has the same owner and neighbour cell {o}"),
            ));
        }
    }
    let mut next = ni;
    for p in &mesh.patches {
        if p.start != next {
            return Err(FoamError::file(
                bnd_p,
                format!(
                    "patch '{}' starts at face {} but the previous patch (or the internal faces) \
                     end at {next}; patches must be contiguous and follow the {ni} internal faces",
                    p.name, p.start
                ),
            ));
        }
        next = p.start + p.size;
    }
    if next != nf {
        return Err(FoamError::file(
            bnd_p,
            format!(
                "patches cover faces {ni}..{next} but the boundary faces are {ni}..{nf}; every \
                 boundary face must belong to exactly one patch"
            ),
        ));
    }
    Ok(())
}

// ---------------------------------------------------------------- writing

fn word_entry(key: &str, items: Vec<Item>) -> Entry {
    Entry {
        key: Key::Word(key.to_string()),
        value: Value::Stream(items),
        pos: Pos::default(),
    }
}

/// The `location` header entry OpenFOAM writes: the last two path components (`constant/polyMesh`).
fn location_of(dir: &Path) -> String {
    let comps: Vec<String> = dir
        .components()
        .filter_map(|c| match c {
            std::path::Component::Normal(s) => Some(s.to_string_lossy().into_owned()),
            _ => None,
        })
        .collect();
    let n = comps.len();
    if n >= 2 {
        format!("{}/{}", comps[n - 2], comps[n - 1])
    } else {
        "constant/polyMesh".to_string()
    }
}

fn header(class: &str, object: &str, note: Option<&str>, location: &str, fmt: Format) -> Dict {
    let mut h = Dict::default();
    h.entries
        .push(word_entry("version", vec![Item::Word("2.0".into())]));
    let format = match fmt {
        Format::Ascii => "ascii",
        Format::Binary => "binary",
    };
    h.entries
        .push(word_entry("format", vec![Item::Word(format.into())]));
    h.entries
        .push(word_entry("class", vec![Item::Word(class.into())]));
    if let Some(n) = note {
        h.entries
            .push(word_entry("note", vec![Item::Str(n.to_string())]));
    }
    h.entries
        .push(word_entry("location", vec![Item::Str(location.into())]));
    h.entries
        .push(word_entry("object", vec![Item::Word(object.into())]));
    h
}

fn file_of(header: Dict, items: Vec<Item>) -> FoamFile {
    FoamFile {
        header: Some(header),
        body: Dict::default(),
        items,
        path: None,
    }
}

fn labels_list(v: &[usize]) -> Item {
    Item::List(List::Labels(v.iter().map(|&x| x as i64).collect()))
}

/// The five files of `mesh` as OpenFOAM trees, named as in [`POLYMESH_FILES`].
pub fn polymesh_to_files(
    mesh: &PolyMesh,
    location: &str,
    format: Format,
) -> Vec<(String, FoamFile)> {
    // OpenFOAM separates the note's fields by two spaces.
    let note = format!(
        "nPoints:{}  nCells:{}  nFaces:{}  nInternalFaces:{}",
        mesh.n_points(),
        mesh.n_cells(),
        mesh.n_faces(),
        mesh.n_internal_faces()
    );
    let mut out = Vec::with_capacity(5);

    let data: Vec<f64> = mesh.points.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    out.push((
        "points".to_string(),
        file_of(
            header("vectorField", "points", None, location, format),
            vec![Item::List(List::Tuples { width: 3, data })],
        ),
    ));

    let faces = match format {
        Format::Ascii => file_of(
            header("faceList", "faces", None, location, format),
            vec![Item::List(List::Ragged {
                offsets: mesh.faces.offsets.clone(),
                data: mesh.faces.data.iter().map(|&x| x as i64).collect(),
            })],
        ),
        // Binary faces are a faceCompactList, as OpenFOAM writes them: offsets, then the labels.
        Format::Binary => file_of(
            header("faceCompactList", "faces", None, location, format),
            vec![
                labels_list(&mesh.faces.offsets),
                labels_list(&mesh.faces.data),
            ],
        ),
    };
    out.push(("faces".to_string(), faces));

    out.push((
        "owner".to_string(),
        file_of(
            header("labelList", "owner", Some(&note), location, format),
            vec![labels_list(&mesh.owner)],
        ),
    ));
    out.push((
        "neighbour".to_string(),
        file_of(
            header("labelList", "neighbour", Some(&note), location, format),
            vec![labels_list(&mesh.neighbour)],
        ),
    ));

    let mut items = Vec::with_capacity(2 * mesh.patches.len());
    for p in &mesh.patches {
        let mut d = Dict::default();
        d.entries
            .push(word_entry("type", vec![Item::Word(p.kind.clone())]));
        if !p.in_groups.is_empty() {
            let groups = p.in_groups.iter().cloned().map(Item::Word).collect();
            d.entries.push(word_entry(
                "inGroups",
                vec![Item::List(List::Items(groups))],
            ));
        }
        d.entries
            .push(word_entry("nFaces", vec![Item::Label(p.size as i64)]));
        d.entries
            .push(word_entry("startFace", vec![Item::Label(p.start as i64)]));
        d.entries.extend(p.extra.entries.iter().cloned());
        items.push(Item::Word(p.name.clone()));
        items.push(Item::Dict(d));
    }
    out.push((
        "boundary".to_string(),
        file_of(
            // The boundary file is always text in OpenFOAM, whatever the format says.
            header(
                "polyBoundaryMesh",
                "boundary",
                None,
                location,
                Format::Ascii,
            ),
            vec![Item::List(List::Items(items))],
        ),
    ));
    out
}

/// Writes `mesh` into `dir` (created if needed) as the five polyMesh files, in OpenFOAM's layout.
/// A stale copy with the other compression (`faces` vs `faces.gz`) is removed so readers see one mesh.
pub fn write_polymesh(dir: &Path, mesh: &PolyMesh, opts: &WriteOptions) -> FoamResult<()> {
    validate(mesh)?;
    std::fs::create_dir_all(dir)
        .map_err(|e| FoamError::file(dir, format!("cannot create the polyMesh directory: {e}")))?;
    let location = location_of(dir);
    for (name, file) in polymesh_to_files(mesh, &location, opts.format) {
        let path = dir.join(&name);
        let mut o = *opts;
        if name == "boundary" {
            o.format = Format::Ascii;
        }
        write_file(&path, &file, &o)?;
        let stale = if opts.compress {
            path.clone()
        } else {
            dir.join(format!("{name}.gz"))
        };
        if stale.is_file() {
            std::fs::remove_file(&stale).map_err(|e| {
                FoamError::file(&stale, format!("cannot remove the stale file: {e}"))
            })?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foam::parse_str;
    use crate::foam::write::to_bytes;
    use crate::mesh::boxmesh::box_mesh;
    use std::path::Path;

    fn parse(name: &str, text: &str) -> FoamFile {
        parse_str(text, Some(Path::new(name))).unwrap_or_else(|e| panic!("{e}"))
    }

    /// Prefixes a header with `class` unless the text has one.
    fn with_class(class: &str, text: &str) -> String {
        if text.contains("FoamFile") {
            text.to_string()
        } else {
            format!("FoamFile {{ version 2.0; format ascii; class {class}; object x; }}\n{text}")
        }
    }

    /// A unit cube as five text files (faces outward, one patch `walls`).
    fn cube_files(neighbour: &str, faces: &str, boundary: &str) -> FoamResult<PolyMesh> {
        let points = parse(
            "points",
            "8((0 0 0) (1 0 0) (1 1 0) (0 1 0) (0 0 1) (1 0 1) (1 1 1) (0 1 1))",
        );
        let owner = parse("owner", "6(0 0 0 0 0 0)");
        polymesh_from_files(
            &points,
            &parse("faces", &with_class("faceList", faces)),
            &owner,
            &parse("neighbour", neighbour),
            &parse("boundary", boundary),
        )
    }

    const CUBE_FACES: &str = "6(4(0 3 2 1) 4(4 5 6 7) 4(0 1 5 4) 4(2 3 7 6) 4(0 4 7 3) 4(1 2 6 5))";
    const CUBE_BOUNDARY: &str = "1(walls { type wall; inGroups 1(wall); nFaces 6; startFace 0; })";

    #[test]
    fn reads_a_cube() {
        let m = cube_files("0()", CUBE_FACES, CUBE_BOUNDARY).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.n_cells(), 1);
        assert_eq!(m.faces.get(1), &[4, 5, 6, 7]);
        assert_eq!(m.patches[0].in_groups, vec!["wall".to_string()]);
    }

    #[test]
    fn old_style_padded_neighbour_is_cut() {
        let m = cube_files("6(-1 -1 -1 -1 -1 -1)", CUBE_FACES, CUBE_BOUNDARY)
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(m.neighbour.is_empty());
    }

    #[test]
    fn face_compact_list() {
        let faces = "FoamFile { version 2.0; format ascii; class faceCompactList; object faces; }\n\
                     7(0 4 8 12 16 20 24)\n\
                     24(0 3 2 1 4 5 6 7 0 1 5 4 2 3 7 6 0 4 7 3 1 2 6 5)";
        let m = cube_files("0()", faces, CUBE_BOUNDARY).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.faces.get(5), &[1, 2, 6, 5]);
    }

    #[test]
    fn errors_name_the_file() {
        let e = cube_files(
            "0()",
            "6(4(0 3 2 1) 4(4 5 6 7) 4(0 1 5 4) 4(2 3 7 6) 4(0 4 7 3) 4(1 2 6 8))",
            CUBE_BOUNDARY,
        )
        .unwrap_err()
        .to_string();
        assert_eq!(
            e,
            "faces: face 5 uses point 8, out of range: there are 8 points"
        );
        let e = cube_files(
            "0()",
            "6(4(0 3 2 1) 4(4 5 6 7) 4(0 1 5 4) 4(2 3 7 6) 4(0 4 7 3) 2(1 2))",
            CUBE_BOUNDARY,
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("faces: face 5 has 2 points"), "{e}");
        let e = cube_files(
            "0()",
            CUBE_FACES,
            "1(walls { type wall; nFaces 5; startFace 0; })",
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("boundary: patches cover faces 0..5"), "{e}");
        let e = cube_files("0()", CUBE_FACES, "1(walls { nFaces 6; startFace 0; })")
            .unwrap_err()
            .to_string();
        assert!(e.contains("'type'"), "{e}");
    }

    #[test]
    fn extra_patch_keywords_are_kept_and_written() {
        let mut m = box_mesh([2, 1, 1], [2.0, 1.0, 1.0]);
        let b = parse(
            "boundary",
            "1(walls { type cyclic; inGroups 1(cyclic); nFaces 10; startFace 1; \
             matchTolerance 0.0001; transform translational; separationVector (2 0 0); \
             neighbourPatch walls; })",
        );
        m.patches = patches_of(&b).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.patches[0].kind, "cyclic");
        let keys: Vec<&str> = m.patches[0].extra.keys().collect();
        assert_eq!(
            keys,
            [
                "matchTolerance",
                "transform",
                "separationVector",
                "neighbourPatch"
            ]
        );
        let files = polymesh_to_files(&m, "constant/polyMesh", Format::Ascii);
        let (_, bf) = files
            .iter()
            .find(|(n, _)| n == "boundary")
            .expect("boundary");
        let text = String::from_utf8(to_bytes(bf, &WriteOptions::default())).expect("utf8");
        let back = parse("boundary", &text);
        let p = &patches_of(&back).unwrap_or_else(|e| panic!("{e}"))[0];
        assert_eq!((p.start, p.size, p.kind.as_str()), (1, 10, "cyclic"));
        assert_eq!(p.extra.word("neighbourPatch").ok(), Some("walls"));
        assert_eq!(
            p.extra.vector("separationVector").ok(),
            Some([2.0, 0.0, 0.0])
        );
    }

    #[test]
    fn binary_trees_round_trip() {
        let m = box_mesh([3, 2, 1], [1.0, 1.0, 1.0]);
        let files = polymesh_to_files(&m, "constant/polyMesh", Format::Binary);
        let opts = WriteOptions {
            format: Format::Binary,
            ..WriteOptions::default()
        };
        let mut parsed = Vec::new();
        let dir = std::env::temp_dir().join(format!("cf_mesh_io_{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("tmp");
        for (name, f) in &files {
            let bytes = to_bytes(f, &opts);
            let text = String::from_utf8_lossy(&bytes);
            assert!(
                name == "boundary" || text.contains("format      binary"),
                "{name}"
            );
            let p = dir.join(name);
            std::fs::write(&p, &bytes).expect("write");
            parsed.push(crate::foam::read_file(&p).unwrap_or_else(|e| panic!("{e}")));
        }
        let _ = std::fs::remove_dir_all(&dir);
        let back = polymesh_from_files(&parsed[0], &parsed[1], &parsed[2], &parsed[3], &parsed[4])
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back.points, m.points);
        assert_eq!(back.faces, m.faces);
        assert_eq!(back.owner, m.owner);
        assert_eq!(back.neighbour, m.neighbour);
    }
}
