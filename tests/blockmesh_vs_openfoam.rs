//! Our blockMesh against Debian's OpenFOAM v1912 `blockMesh` on the `blockMeshDict`s of the
//! openfoam-examples tutorials: same points (to 1e-12 of the mesh size), faces, owner, neighbour and
//! boundary patches. Every dictionary is classified as equal, refused by us (with the reason), failing
//! in OpenFOAM too, or DIFFERENT (a test failure).
//!
//! The default test runs a fixed representative sample (each with its expected outcome, a few seconds);
//! the whole sweep (~350 dictionaries, about 10 minutes on 2 busy cores, dominated by OpenFOAM's own
//! runs) is `cargo test --release --test blockmesh_vs_openfoam -- --ignored --nocapture`
//! (`BLOCKMESH_ONLY=<path part>` restricts it).

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use coarsefoam::foam::{Dict, Item, List, Value};
use coarsefoam::mesh::PolyMesh;
use coarsefoam::mesh::blockmesh::block_mesh;

/// Reads an OpenFOAM file with the crate's parser.
fn read_any(path: &Path) -> Result<(Dict, Vec<Item>), String> {
    coarsefoam::foam::read_file(path)
        .map(|f| (f.body, f.items))
        .map_err(|e| e.to_string())
}

/// Marks a comparison error that is a failure to read OpenFOAM's output.
const UNREADABLE: &str = "cannot read blockMesh's output: ";

#[derive(Debug, Clone)]
enum Outcome {
    Equal,
    RefusedByUs(String),
    FailsInOpenFoam(String),
    Different(String),
    /// Our parser could not read blockMesh's output: nothing was compared (a parser defect).
    Unreadable(String),
}

/// Every blockMeshDict of the tutorials, sorted.
fn all_dicts() -> Vec<PathBuf> {
    fn walk(d: &Path, out: &mut Vec<PathBuf>) {
        let Ok(rd) = std::fs::read_dir(d) else { return };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p
                .file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("blockMeshDict"))
            {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    walk(&common::tutorials(), &mut out);
    out.sort();
    out
}

/// The case directory of a dictionary and the dictionary's path inside it (without `.gz`): the
/// folder above the nearest `system` (also `system/<region>/`), or above `constant/polyMesh`.
fn case_of(dict: &Path) -> Option<(PathBuf, PathBuf)> {
    let name = dict
        .file_name()?
        .to_str()?
        .trim_end_matches(".gz")
        .to_string();
    let parent = dict.parent()?;
    if parent.file_name()? == "polyMesh" && parent.parent()?.file_name()? == "constant" {
        let case = parent.parent()?.parent()?.to_path_buf();
        return Some((case, PathBuf::from("constant/polyMesh").join(name)));
    }
    let mut rel = PathBuf::from(name);
    let mut d = parent;
    for _ in 0..2 {
        let dn = d.file_name()?.to_str()?.to_string();
        rel = PathBuf::from(&dn).join(rel);
        if dn == "system" {
            return Some((d.parent()?.to_path_buf(), rel));
        }
        d = d.parent()?;
    }
    None
}

fn sh(dir: &Path, cmd: &str) {
    let st = std::process::Command::new("bash")
        .arg("-c")
        .arg(cmd)
        .current_dir(dir)
        .status()
        .expect("bash");
    assert!(st.success(), "`{cmd}` failed in {}", dir.display());
}

/// Copies what blockMesh needs: the case without time directories or an existing mesh, uncompressed,
/// with a controlDict that writes ASCII at full precision.
fn prepare(case: &Path, rel: &Path, dir: &Path) {
    for sub in ["system", "constant"] {
        let from = case.join(sub);
        if from.is_dir() {
            common::copy_tree(&from, &dir.join(sub));
        }
    }
    // Files beside system/ that a dict may include (e.g. ../geometry or a parameter file).
    if let Ok(rd) = std::fs::read_dir(case) {
        for e in rd.flatten() {
            if e.path().is_file() {
                let _ = std::fs::copy(e.path(), dir.join(e.file_name()));
            }
        }
    }
    let pm = dir.join("constant/polyMesh");
    if pm.is_dir() {
        for e in std::fs::read_dir(&pm).expect("read polyMesh").flatten() {
            let keep = e
                .file_name()
                .to_str()
                .is_some_and(|n| n.starts_with("blockMeshDict"));
            if !keep {
                let p = e.path();
                let _ = if p.is_dir() {
                    std::fs::remove_dir_all(&p)
                } else {
                    std::fs::remove_file(&p)
                };
            }
        }
    }
    sh(dir, "find . -name '*.gz' -exec gunzip -f {} +");
    let cd = dir.join("system/controlDict");
    std::fs::create_dir_all(dir.join("system")).expect("mkdir system");
    let mut text = std::fs::read_to_string(&cd).unwrap_or_else(|_| {
        "FoamFile { version 2.0; format ascii; class dictionary; object controlDict; }\n\
         application blockMesh; startFrom startTime; startTime 0; stopAt endTime; endTime 1;\n\
         deltaT 1; writeControl timeStep; writeInterval 1;\n"
            .to_string()
    });
    text.push_str("\nwriteFormat ascii;\nwritePrecision 17;\nwriteCompression off;\n");
    std::fs::write(&cd, text).expect("write controlDict");
    assert!(
        dir.join(rel).is_file(),
        "{} missing after copy",
        rel.display()
    );
}

fn top_list(items: &[Item], what: &str) -> Result<List, String> {
    match items.first() {
        Some(Item::List(l)) => Ok(l.clone()),
        _ => Err(format!("{what}: no top-level list")),
    }
}

fn labels(items: &[Item], what: &str) -> Result<Vec<usize>, String> {
    let l = top_list(items, what)?;
    let v = l
        .to_labels()
        .ok_or_else(|| format!("{what}: not a label list"))?;
    Ok(v.into_iter().map(|x| x as usize).collect())
}

fn words_of(items: &[Item]) -> Vec<String> {
    let mut out = Vec::new();
    for it in items {
        match it {
            Item::Word(w) | Item::Str(w) => out.push(w.clone()),
            Item::List(l) => out.extend(words_of(&l.items())),
            _ => {}
        }
    }
    out
}

fn stream_text(items: &[Item]) -> String {
    items
        .iter()
        .map(|i| match i {
            Item::Word(w) | Item::Str(w) => w.clone(),
            Item::Label(x) => format!("{:e}", *x as f64),
            Item::Scalar(x) => format!("{x:e}"),
            Item::List(l) => format!("({})", stream_text(&l.items())),
            other => format!("{other:?}"),
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Compares our mesh with the polyMesh blockMesh wrote in `dir`.
fn compare(ours: &PolyMesh, dir: &Path) -> Result<(), String> {
    let pm = dir.join("constant/polyMesh");
    let read_any = |p: &Path| read_any(p).map_err(|e| format!("{UNREADABLE}{e}"));
    let (_, pitems) = read_any(&pm.join("points"))?;
    let pts = top_list(&pitems, "points")?
        .to_tuples(3)
        .ok_or("points: not a vector list")?;
    let n = pts.len() / 3;
    if n != ours.points.len() {
        return Err(format!("{} points, OpenFOAM has {n}", ours.points.len()));
    }
    let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
    for p in pts.chunks(3) {
        for d in 0..3 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    let size = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt();
    let tol = 1e-12 * size.max(f64::MIN_POSITIVE);
    let mut worst = (0.0f64, 0usize);
    for (i, p) in pts.chunks(3).enumerate() {
        let q = ours.points[i];
        let d = ((p[0] - q.x).powi(2) + (p[1] - q.y).powi(2) + (p[2] - q.z).powi(2)).sqrt();
        if d > worst.0 {
            worst = (d, i);
        }
    }
    if worst.0 > tol {
        let i = worst.1;
        return Err(format!(
            "point {i} is {:?}, OpenFOAM has ({} {} {}): off by {:e} (mesh size {size:e})",
            ours.points[i],
            pts[3 * i],
            pts[3 * i + 1],
            pts[3 * i + 2],
            worst.0
        ));
    }

    let (_, fitems) = read_any(&pm.join("faces"))?;
    let (off, data) = top_list(&fitems, "faces")?
        .to_ragged()
        .ok_or("faces: not a face list")?;
    if off.len() - 1 != ours.faces.len() {
        return Err(format!(
            "{} faces, OpenFOAM has {}",
            ours.faces.len(),
            off.len() - 1
        ));
    }
    for (i, f) in ours.faces.iter().enumerate() {
        let theirs: Vec<usize> = data[off[i]..off[i + 1]]
            .iter()
            .map(|&x| x as usize)
            .collect();
        if f != theirs.as_slice() {
            return Err(format!("face {i} is {f:?}, OpenFOAM has {theirs:?}"));
        }
    }
    let (_, oitems) = read_any(&pm.join("owner"))?;
    let owner = labels(&oitems, "owner")?;
    if owner != ours.owner {
        let i = owner
            .iter()
            .zip(&ours.owner)
            .position(|(a, b)| a != b)
            .unwrap_or(0);
        return Err(format!(
            "owner differs first at face {i} (of {})",
            owner.len()
        ));
    }
    let (_, nitems) = read_any(&pm.join("neighbour"))?;
    let nb = labels(&nitems, "neighbour")?;
    if nb != ours.neighbour {
        let i = nb
            .iter()
            .zip(&ours.neighbour)
            .position(|(a, b)| a != b)
            .unwrap_or(0);
        return Err(format!(
            "neighbour differs first at face {i} (of {})",
            nb.len()
        ));
    }

    let (_, bitems) = read_any(&pm.join("boundary"))?;
    let bl = top_list(&bitems, "boundary")?.items();
    let theirs: Vec<(String, Dict)> = bl
        .chunks(2)
        .filter_map(|c| match c {
            [Item::Word(n), Item::Dict(d)] => Some((n.clone(), d.clone())),
            _ => None,
        })
        .collect();
    if theirs.len() != ours.patches.len() {
        return Err(format!(
            "{} patches {:?}, OpenFOAM has {} {:?}",
            ours.patches.len(),
            ours.patches.iter().map(|p| &p.name).collect::<Vec<_>>(),
            theirs.len(),
            theirs.iter().map(|p| &p.0).collect::<Vec<_>>()
        ));
    }
    for (p, (name, d)) in ours.patches.iter().zip(&theirs) {
        let ty = d.word("type").map_err(|e| e.to_string())?;
        let nf = d.label("nFaces").map_err(|e| e.to_string())? as usize;
        let sf = d.label("startFace").map_err(|e| e.to_string())? as usize;
        let groups = d.get("inGroups").map(|e| match &e.value {
            Value::Stream(s) => words_of(s),
            Value::Dict(_) => Vec::new(),
        });
        let ours_desc = format!(
            "{} {} start {} size {} groups {:?}",
            p.name, p.kind, p.start, p.size, p.in_groups
        );
        let theirs_desc = format!(
            "{name} {ty} start {sf} size {nf} groups {:?}",
            groups.clone().unwrap_or_default()
        );
        if ours_desc != theirs_desc {
            return Err(format!("patch {ours_desc}, OpenFOAM has {theirs_desc}"));
        }
        // Every other keyword, in order.
        let skip = ["type", "nFaces", "startFace", "inGroups"];
        let other = |d: &Dict| -> Vec<String> {
            d.entries
                .iter()
                .filter(|e| !skip.contains(&e.key.as_str()))
                .map(|e| match &e.value {
                    Value::Stream(s) => format!("{} {}", e.key.as_str(), stream_text(s)),
                    Value::Dict(_) => format!("{} {{...}}", e.key.as_str()),
                })
                .collect()
        };
        let (a, b) = (other(&p.extra), other(d));
        if a != b {
            return Err(format!("patch {name}: keywords {a:?}, OpenFOAM has {b:?}"));
        }
    }
    Ok(())
}

fn run_one(dict: &Path, idx: usize) -> Outcome {
    let Some((case, rel)) = case_of(dict) else {
        return Outcome::FailsInOpenFoam("not in a system/ or constant/polyMesh/ folder".into());
    };
    let dir = common::scratch(&format!("blockmesh-vs/{idx}"));
    prepare(&case, &rel, &dir);
    let out = common::foam_run(&dir, &format!("blockMesh -dict {} 2>&1", rel.display()));
    let log = String::from_utf8_lossy(&out.stdout).to_string();
    if !out.status.success() || !dir.join("constant/polyMesh/faces").is_file() {
        let reason = log
            .lines()
            .skip_while(|l| !l.contains("FOAM FATAL"))
            .skip(1)
            .find(|l| !l.trim().is_empty() && !l.contains("From ") && !l.contains("in file"))
            .unwrap_or("blockMesh failed")
            .trim()
            .to_string();
        return Outcome::FailsInOpenFoam(reason);
    }
    // Our side: the dictionary as our parser reads it.
    let dict_body = match read_any(&dir.join(&rel)) {
        Ok((b, _)) => b,
        Err(e) => return Outcome::RefusedByUs(format!("parser: {e}")),
    };
    let ours = match block_mesh(&dict_body) {
        Ok(m) => m,
        Err(e) => return Outcome::RefusedByUs(e.to_string()),
    };
    match compare(&ours, &dir) {
        Ok(()) => {
            let _ = std::fs::remove_dir_all(&dir);
            Outcome::Equal
        }
        Err(e) if e.starts_with(UNREADABLE) => Outcome::Unreadable(e),
        Err(e) => Outcome::Different(e),
    }
}

/// A refusal message with positions, names and numbers blanked, to group refusals by reason.
fn reason_key(msg: &str) -> String {
    let first = msg.lines().next().unwrap_or("");
    let re_pos = regex::Regex::new(r"^.*?:\d+:\d+: ").expect("regex");
    let s = re_pos.replace(first, "");
    let re_q = regex::Regex::new(r"'[^']*'").expect("regex");
    let s = re_q.replace_all(&s, "'…'");
    let re_n = regex::Regex::new(r"\[[^\]]*\]|\d+").expect("regex");
    re_n.replace_all(&s, "N").to_string()
}

fn sweep(dicts: &[PathBuf]) -> Vec<(usize, Outcome)> {
    let t0 = Instant::now();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, Outcome)>> = Mutex::new(Vec::new());
    let threads = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .min(4);
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    if i >= dicts.len() {
                        break;
                    }
                    let t = Instant::now();
                    let o = run_one(&dicts[i], i);
                    // Progress as it goes, so that a long sweep can be followed.
                    println!(
                        "[{i:3}] {:6.1} s {:?}: {}",
                        t.elapsed().as_secs_f64(),
                        &o,
                        dicts[i].display()
                    );
                    results.lock().expect("lock").push((i, o));
                }
            });
        }
    });
    let mut results = results.into_inner().expect("lock");
    results.sort_by_key(|r| r.0);
    let base = common::tutorials();
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    let mut reasons: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut of_fails: BTreeMap<String, usize> = BTreeMap::new();
    let mut different = Vec::new();
    for (i, o) in &results {
        let name = dicts[*i]
            .strip_prefix(&base)
            .unwrap_or(&dicts[*i])
            .display()
            .to_string();
        match o {
            Outcome::Equal => *counts.entry("equal").or_default() += 1,
            Outcome::RefusedByUs(m) => {
                *counts.entry("refused by us").or_default() += 1;
                reasons.entry(reason_key(m)).or_default().push(name.clone());
                println!("REFUSED  {name}: {}", m.lines().next().unwrap_or(""));
            }
            Outcome::FailsInOpenFoam(m) => {
                *counts.entry("fails in OpenFOAM").or_default() += 1;
                *of_fails.entry(m.clone()).or_default() += 1;
                println!("OF-FAILS {name}: {m}");
            }
            Outcome::Unreadable(m) => {
                *counts
                    .entry("UNREADABLE OpenFOAM output (parser defect, not compared)")
                    .or_default() += 1;
                println!("UNREADABLE {name}: {m}");
            }
            Outcome::Different(m) => {
                *counts.entry("DIFFERENT").or_default() += 1;
                println!("DIFFERENT {name}: {m}");
                different.push(format!("{name}: {m}"));
            }
        }
    }
    println!(
        "\n== blockMesh comparison: {} dictionaries in {:.1} s ({} threads) ==",
        dicts.len(),
        t0.elapsed().as_secs_f64(),
        threads
    );
    for (k, v) in &counts {
        println!("{v:5}  {k}");
    }
    println!("-- refused by us, by reason --");
    for (k, v) in &reasons {
        println!("{:5}  {k}   (e.g. {})", v.len(), v[0]);
    }
    println!("-- failing in OpenFOAM --");
    for (k, v) in &of_fails {
        println!("{v:5}  {k}");
    }
    let failed = !different.is_empty();
    assert!(
        !failed,
        "{} dictionaries differ from blockMesh:\n{}",
        different.len(),
        different.join("\n")
    );
    results
}

/// Representative dictionaries (features in the comments) and the outcome each must have.
const SAMPLE: &[(&str, &str)] = &[
    (
        "incompressible/icoFoam/cavity/cavity/system/blockMeshDict",
        "equal",
    ),
    (
        "basic/potentialFoam/pitzDaily/system/blockMeshDict",
        "equal",
    ), // edgeGrading, multi-grading
    (
        "incompressible/simpleFoam/backwardFacingStep2D/system/blockMeshDict.gz",
        "equal",
    ),
    (
        "incompressible/pimpleFoam/laminar/planarContraction/system/blockMeshDict",
        "equal",
    ),
    (
        "incompressible/nonNewtonianIcoFoam/offsetCylinder/system/blockMeshDict.gz",
        "equal",
    ), // arcs
    (
        "combustion/XiDyMFoam/oscillatingCylinder/system/blockMeshDict.gz",
        "equal",
    ), // defaultPatch
    (
        "mesh/refineMesh/refineFieldDirs/system/blockMeshDict",
        "equal",
    ), // old `patches`
    (
        "electromagnetics/electrostaticFoam/chargedWire/system/blockMeshDict",
        "equal",
    ),
    ("DNS/dnsFoam/boxTurb16/system/blockMeshDict", "equal"), // cyclic pairs
    (
        "incompressible/pimpleFoam/laminar/planarPoiseuille/system/blockMeshDict",
        "equal",
    ),
    (
        "combustion/PDRFoam/flamePropagationWithObstacles/system/blockMeshDict.gz",
        "equal",
    ),
    (
        "compressible/rhoCentralFoam/biconic25-55Run35/system/blockMeshDict",
        "equal",
    ), // wedge
    (
        "heatTransfer/chtMultiRegionFoam/reverseBurner/system/blockMeshDict.gz",
        "equal",
    ),
    (
        "combustion/coldEngineFoam/freePiston/system/blockMeshDict",
        "refused",
    ), // collapsed block
    ("mesh/blockMesh/pipe/system/blockMeshDict.gz", "refused"), // projection
    (
        "basic/overLaplacianDyMFoam/heatTransfer/system/blockMeshDict",
        "refused",
    ), // overset
    (
        "compressible/rhoPimpleFoam/RAS/angledDuct/system/blockMeshDict.m4.gz",
        "fails in OpenFOAM",
    ),
];

#[test]
fn blockmesh_matches_openfoam_on_a_sample() {
    let all = all_dicts();
    assert!(all.len() > 300, "only {} blockMeshDicts found", all.len());
    let base = common::tutorials();
    let sample: Vec<PathBuf> = SAMPLE.iter().map(|(p, _)| base.join(p)).collect();
    for p in &sample {
        assert!(p.is_file(), "{} missing", p.display());
    }
    let results = sweep(&sample);
    for (i, o) in results {
        let got = match o {
            Outcome::Equal => "equal",
            Outcome::RefusedByUs(_) => "refused",
            Outcome::FailsInOpenFoam(_) => "fails in OpenFOAM",
            Outcome::Different(_) | Outcome::Unreadable(_) => "different",
        };
        assert_eq!(got, SAMPLE[i].1, "{}: {o:?}", SAMPLE[i].0);
    }
}

#[test]
#[ignore = "all ~345 tutorials: cargo test --release --test blockmesh_vs_openfoam -- --ignored --nocapture"]
fn blockmesh_matches_openfoam_on_all_tutorials() {
    // BLOCKMESH_ONLY=text restricts the sweep to the dictionaries whose path contains it.
    let only = std::env::var("BLOCKMESH_ONLY").unwrap_or_default();
    let dicts: Vec<PathBuf> = all_dicts()
        .into_iter()
        .filter(|p| p.to_str().is_some_and(|s| s.contains(only.as_str())))
        .collect();
    sweep(&dicts);
}
