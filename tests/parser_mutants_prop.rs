//! Property test: a reduced form of `scripts/parser-mutants` (issue 16). Deep nesting, macro bombs,
//! huge list counts and random byte edits of the installed OpenFOAM tutorial files are each read or
//! refused with a located error; none aborts (a stack overflow or an allocation failure would take
//! this test binary down).

mod common;

use std::path::{Path, PathBuf};

use coarsefoam::foam;
use proptest::prelude::*;

const HEADER: &str = "FoamFile { version 2.0; format ascii; class dictionary; object d; }\n";

/// A sample of tutorial files (every 40th, by sorted path): the seeds of the byte edits.
fn seeds() -> &'static [(PathBuf, Vec<u8>)] {
    static SEEDS: std::sync::OnceLock<Vec<(PathBuf, Vec<u8>)>> = std::sync::OnceLock::new();
    SEEDS.get_or_init(|| {
        let mut files = Vec::new();
        let mut stack = vec![common::tutorials()];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).expect("tutorials installed (openfoam-examples)") {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.metadata().is_ok_and(|m| m.len() < 200_000)
                    && p.extension().is_none_or(|x| x != "gz" && x != "png")
                {
                    files.push(p);
                }
            }
        }
        files.sort();
        assert!(files.len() > 1000, "too few tutorial files");
        files
            .into_iter()
            .step_by(40)
            .map(|p| {
                let b = std::fs::read(&p).unwrap();
                (p, b)
            })
            .collect()
    })
}

fn dir() -> &'static Path {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let case = common::scratch("parser-mutants-prop");
        std::fs::create_dir_all(case.join("system")).unwrap();
        case.join("system")
    })
}

/// Parses `bytes` as a file of a case: accepted, or an error naming the file, line and column.
fn read_or_located(name: &str, bytes: &[u8]) -> Result<(), TestCaseError> {
    let p = dir().join(name);
    std::fs::write(&p, bytes).unwrap();
    match foam::read_file(&p) {
        Ok(_) => Ok(()),
        Err(e) => {
            prop_assert!(
                e.file.is_some() && e.line > 0 && e.col > 0,
                "not located: {e}"
            );
            Ok(())
        }
    }
}

const TOKENS: &[&[u8]] = &[
    b"{",
    b"}",
    b"(",
    b")",
    b";",
    b"$",
    b"#include",
    b"\"",
    b"\0",
    b"/*",
    b"#{",
    b"${",
    b"$:",
    b"2147483647",
    b"-1",
    b"9223372036854775807",
    b"\n",
    b"[",
    b"List<scalar>",
];

#[derive(Clone, Debug)]
enum Edit {
    Set(usize, u8),
    Delete(usize, usize),
    Insert(usize, usize),
    Repeat(usize, usize, usize),
    Truncate(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(a, b)| Edit::Set(a, b)),
        (any::<usize>(), 1usize..64).prop_map(|(a, n)| Edit::Delete(a, n)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(a, t)| Edit::Insert(a, t)),
        (any::<usize>(), 1usize..200, 1usize..20).prop_map(|(a, n, k)| Edit::Repeat(a, n, k)),
        any::<usize>().prop_map(Edit::Truncate),
    ]
}

fn apply(mut b: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        let at = |a: usize| if b.is_empty() { 0 } else { a % b.len() };
        match *e {
            Edit::Set(a, v) if !b.is_empty() => {
                let i = at(a);
                b[i] = v
            }
            Edit::Delete(a, n) => {
                let i = at(a);
                b.drain(i..(i + n).min(b.len()));
            }
            Edit::Insert(a, t) => {
                let i = at(a);
                b.splice(i..i, TOKENS[t].iter().copied());
            }
            Edit::Repeat(a, n, k) => {
                let i = at(a);
                let seg = b[i..(i + n).min(b.len())].to_vec();
                for _ in 0..k {
                    b.splice(i..i, seg.iter().copied());
                }
            }
            Edit::Truncate(a) => {
                let i = at(a);
                b.truncate(i)
            }
            _ => {}
        }
    }
    b
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn byte_edits_of_tutorial_files(k in any::<usize>(), edits in prop::collection::vec(edit(), 1..12)) {
        let (_, bytes) = &seeds()[k % seeds().len()];
        read_or_located("edit", &apply(bytes.clone(), &edits))?;
    }

}

proptest! {
    // Deep nesting and expansion bombs are slow in an unoptimised build: a few of each here (the
    // script runs 10^4 mutants on the release build).
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    #[test]
    fn nesting_of_any_depth(depth in prop_oneof![1usize..3000, 8800usize..9000],
                            kinds in prop::collection::vec(0usize..4, 1..6), close in any::<bool>()) {
        let (mut open, mut shut) = (String::new(), String::new());
        for k in 0..depth {
            let (o, c) = [("a { ", "} "), ("( ", ") "), ("1{ ", "} "), ("b ( ", ") ")][kinds[k % kinds.len()]];
            open.push_str(o);
            shut.insert_str(0, c);
        }
        let text = format!("{HEADER}x {open}1 {};\n", if close { shut.as_str() } else { "" });
        read_or_located("deep", text.as_bytes())?;
    }

    #[test]
    fn macro_chains(levels in 2usize..40, fan in 2usize..12, form in 0usize..3) {
        let mut text = format!("{HEADER}a0 {};\n", if form == 2 { "{ x 1; }" } else { "(1 2 3)" });
        for k in 1..levels {
            let r = format!("$a{} ", k - 1).repeat(fan);
            text.push_str(&match form {
                0 => format!("a{k} ({r});\n"),
                1 => format!("a{k} {r};\n"),
                _ => format!("a{k} {{ {} }}\n", (0..fan).map(|j| format!("k{j} $a{};", k - 1)).collect::<String>()),
            });
        }
        read_or_located("macro", text.as_bytes())?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn huge_counts(count in prop_oneof![Just(2147483647i64), Just(-1), Just(i64::MAX), 1_000_000i64..4_000_000_000],
                   class in 0usize..6, binary in any::<bool>(), payload in prop::collection::vec(any::<u8>(), 0..64)) {
        let (cls, obj) = [("labelList", "l"), ("scalarField", "s"), ("vectorField", "v"), ("faceList", "f"),
            ("Cloud<basicKinematicMPPICParcel>", "positions"), ("Cloud<basicKinematicMPPICParcel>", "coordinates")][class];
        let fmt = if binary { "binary" } else { "ascii" };
        let mut text = format!("FoamFile {{ version 2.0; format {fmt}; class {cls}; object {obj}; }}\n{count}(").into_bytes();
        text.extend_from_slice(&payload);
        text.extend_from_slice(b")\n");
        read_or_located("count", &text)?;
    }
}
