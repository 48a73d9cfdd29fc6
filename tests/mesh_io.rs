//! polyMesh reading and writing: round trips (ASCII, binary, gzip), Debian's checkMesh on what we write,
//! our ASCII layout against blockMesh's, and clear errors on broken meshes.

mod common;

use std::path::{Path, PathBuf};

use coarsefoam::foam::write::{Format, WriteOptions};
use coarsefoam::mesh::{PolyMesh, read_polymesh, write_polymesh};
use common::{copy_tree, foam_run_ok, scratch, tutorials};

/// The cavity tutorial meshed by Debian's blockMesh in a scratch directory.
fn cavity(name: &str) -> PathBuf {
    let dir = scratch(name);
    copy_tree(
        &tutorials().join("incompressible/icoFoam/cavity/cavity"),
        &dir,
    );
    foam_run_ok(&dir, "blockMesh");
    dir
}

fn read(dir: &Path) -> PolyMesh {
    read_polymesh(dir).unwrap_or_else(|e| panic!("{e}"))
}

fn assert_same(a: &PolyMesh, b: &PolyMesh) {
    assert_eq!(a.points, b.points);
    assert_eq!(a.faces, b.faces);
    assert_eq!(a.owner, b.owner);
    assert_eq!(a.neighbour, b.neighbour);
    assert_eq!(a.patches.len(), b.patches.len());
    for (p, q) in a.patches.iter().zip(&b.patches) {
        assert_eq!(
            (&p.name, &p.kind, p.start, p.size, &p.in_groups),
            (&q.name, &q.kind, q.start, q.size, &q.in_groups)
        );
        assert_eq!(
            p.extra.keys().collect::<Vec<_>>(),
            q.extra.keys().collect::<Vec<_>>()
        );
    }
}

/// Writes `mesh` into a copy of `case` (its system and 0 directories) and runs Debian's checkMesh on it.
fn write_and_check(case: &Path, name: &str, mesh: &PolyMesh, opts: &WriteOptions) -> PathBuf {
    let out = scratch(name);
    copy_tree(&case.join("system"), &out.join("system"));
    copy_tree(&case.join("0"), &out.join("0"));
    let dir = out.join("constant/polyMesh");
    write_polymesh(&dir, mesh, opts).unwrap_or_else(|e| panic!("{e}"));
    let back = read(&dir);
    assert_same(mesh, &back);
    let o = foam_run_ok(&out, "checkMesh");
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("\nMesh OK."),
        "checkMesh on our mesh:\n{text}"
    );
    out
}

#[test]
fn round_trip_ascii_binary_gzip() {
    let case = cavity("io_cavity");
    let mesh = read(&case.join("constant/polyMesh"));
    assert_eq!(mesh.n_cells(), 400);
    assert_eq!(mesh.n_faces(), 1640);
    assert_eq!(mesh.n_internal_faces(), 760);
    assert_eq!(mesh.patches[2].name, "frontAndBack");
    assert_eq!(mesh.patches[2].kind, "empty");
    assert_eq!(mesh.patches[0].in_groups, vec!["wall".to_string()]);
    let ascii = WriteOptions {
        format: Format::Ascii,
        precision: 17,
        compress: false,
    };
    write_and_check(&case, "io_out_ascii", &mesh, &ascii);
    let binary = WriteOptions {
        format: Format::Binary,
        ..ascii
    };
    let out = write_and_check(&case, "io_out_binary", &mesh, &binary);
    let faces = std::fs::read(out.join("constant/polyMesh/faces")).expect("faces");
    assert!(
        String::from_utf8_lossy(&faces).contains("faceCompactList"),
        "binary faces must be a faceCompactList"
    );
    let gz = WriteOptions {
        compress: true,
        ..binary
    };
    let out = write_and_check(&case, "io_out_binary_gz", &mesh, &gz);
    assert!(out.join("constant/polyMesh/owner.gz").is_file());
}

/// Our ASCII files equal blockMesh's after the banner, blank lines aside: same header entries in the same
/// order, same list layout, same patch dictionaries. One known difference is normalised: our writer
/// (`foam::write`) writes `inGroups (wall);` where OpenFOAM writes `inGroups 1(wall);` (OpenFOAM reads
/// both).
#[test]
fn ascii_layout_matches_blockmesh() {
    let case = cavity("io_layout");
    let dir = case.join("constant/polyMesh");
    let mesh = read(&dir);
    let out = scratch("io_layout_out").join("constant/polyMesh");
    write_polymesh(&out, &mesh, &WriteOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let groups = regex::Regex::new(r"inGroups(\s+)\d+\(").expect("regex");
    let body = |p: &Path| -> Vec<String> {
        let t = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let i = t.find("FoamFile").expect("header");
        t[i..]
            .lines()
            .filter(|l| !l.trim().is_empty())
            .map(|l| groups.replace(l, "inGroups$1(").into_owned())
            .collect()
    };
    for name in ["points", "faces", "owner", "neighbour", "boundary"] {
        let theirs = body(&dir.join(name));
        let ours = body(&out.join(name));
        if let Some(k) = (0..theirs.len().max(ours.len())).find(|&k| theirs.get(k) != ours.get(k)) {
            panic!(
                "{name} differs from blockMesh's at non-blank line {} after the banner:\n  blockMesh: {:?}\n  ours:      {:?}",
                k + 1,
                theirs.get(k),
                ours.get(k)
            );
        }
    }
}

/// A copy of the cavity mesh whose file `name` is edited by `f`; returns the polyMesh directory.
fn broken(tag: &str, name: &str, f: impl Fn(String) -> String) -> PathBuf {
    let case = cavity(tag);
    let dir = case.join("constant/polyMesh");
    let p = dir.join(name);
    let t = std::fs::read_to_string(&p).expect("read");
    let t2 = f(t.clone());
    assert_ne!(t, t2, "the edit must change {name}");
    std::fs::write(&p, t2).expect("write");
    dir
}

fn error_of(dir: &Path) -> String {
    match read_polymesh(dir) {
        Ok(_) => panic!("a broken mesh in {} was accepted", dir.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn missing_owner_is_named() {
    let case = cavity("io_missing");
    let dir = case.join("constant/polyMesh");
    std::fs::remove_file(dir.join("owner")).expect("rm owner");
    let e = error_of(&dir);
    assert!(e.contains("owner") && e.contains("missing"), "{e}");
    assert!(e.contains(&dir.join("owner").display().to_string()), "{e}");
}

#[test]
fn owner_count_mismatch_is_named() {
    let dir = broken("io_count", "owner", |t| {
        t.replacen("1640\n(\n0\n", "1639\n(\n", 1)
    });
    let e = error_of(&dir);
    assert!(e.contains("owner"), "{e}");
    assert!(e.contains("1639") && e.contains("1640"), "{e}");
}

#[test]
fn neighbour_longer_than_owner_is_named() {
    let dir = broken("io_nei", "neighbour", |t| {
        let body: String = (0..1700).map(|i| format!("{}\n", i % 400)).collect();
        let i = t.find("760\n(").expect("count");
        let j = t[i..].find(')').expect("end") + i;
        format!("{}1700\n(\n{body}{}", &t[..i], &t[j..])
    });
    let e = error_of(&dir);
    assert!(e.contains("neighbour") && e.contains("1700"), "{e}");
}

#[test]
fn out_of_range_point_label_is_named() {
    let dir = broken("io_range", "faces", |t| {
        t.replacen("4(1 22 463 442)", "4(1 22 463 99999)", 1)
    });
    let e = error_of(&dir);
    assert!(e.contains("faces"), "{e}");
    assert!(e.contains("99999") && e.contains("out of range"), "{e}");
}

#[test]
fn negative_label_is_named() {
    let dir = broken("io_negative", "owner", |t| {
        t.replacen("\n(\n0\n", "\n(\n-3\n", 1)
    });
    let e = error_of(&dir);
    assert!(e.contains("owner") && e.contains("-3"), "{e}");
}

#[test]
fn non_contiguous_patches_are_named() {
    let dir = broken("io_patches", "boundary", |t| {
        t.replacen("startFace       780;", "startFace       781;", 1)
    });
    let e = error_of(&dir);
    assert!(e.contains("boundary") && e.contains("fixedWalls"), "{e}");
    assert!(e.contains("contiguous"), "{e}");
}

#[test]
fn uncovered_boundary_faces_are_named() {
    let dir = broken("io_cover", "boundary", |t| {
        t.replacen("nFaces          800;", "nFaces          799;", 1)
    });
    let e = error_of(&dir);
    assert!(e.contains("boundary") && e.contains("1639"), "{e}");
}
