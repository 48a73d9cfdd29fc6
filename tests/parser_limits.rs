//! The parser cannot be knocked over (issue 16): deep nesting, `$macro` expansion bombs, huge list
//! counts, `#include` of devices, of itself and of foreign files each give a located error (or are
//! read), never a stack overflow, an allocation abort, a hang, or the text of a foreign file.

mod common;

use std::path::{Path, PathBuf};

use coarsefoam::foam::parse::{MAX_NESTING, parse_bytes};
use coarsefoam::foam::{self, FoamError};

const HEADER: &str = "FoamFile { version 2.0; format ascii; class dictionary; object d; }\n";

fn case_file(name: &str, text: &[u8]) -> PathBuf {
    let case = common::scratch(&format!("parser-limits-{name}"));
    std::fs::create_dir_all(case.join("system")).unwrap();
    let p = case.join("system").join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn located(e: &FoamError, file: &Path) {
    assert_eq!(e.file.as_deref(), Some(file), "{e}");
    assert!(e.line > 0 && e.col > 0, "not located: {e}");
}

fn nested_dicts(n: usize) -> String {
    format!("{HEADER}{}x 1; {}\n", "a { ".repeat(n), "} ".repeat(n))
}

fn nested_lists(n: usize) -> String {
    format!("{HEADER}x {}1 {};\n", "( ".repeat(n), ") ".repeat(n))
}

#[test]
fn nesting_deeper_than_foamdictionary_reads_is_accepted() {
    // foamDictionary (v1912, 8 MiB stack) reads 8878 nested dictionaries and segfaults at 8882.
    let f = foam::parse_str(&nested_dicts(9000), None).unwrap();
    let mut d = &f.body;
    for _ in 0..9000 {
        d = d.dict("a").unwrap();
    }
    assert_eq!(d.label("x").unwrap(), 1);
    // Lists, and a mix of both, up to the limit; dropped and written back on this test thread.
    foam::parse_str(&nested_lists(MAX_NESTING - 1), None).unwrap();
    let mixed = format!(
        "{HEADER}x {}1 {};\n",
        "( a { b ".repeat(20_000),
        "; } ) ".repeat(20_000)
    );
    let f = foam::parse_str(&mixed, None).unwrap();
    let text = foam::write::to_string(&f, &Default::default());
    // Linear in the depth (uncapped indentation would write 4 bytes per level on each line: 1.6 GB).
    assert!(
        text.len() < 200 * mixed.len(),
        "{} bytes written",
        text.len()
    );
}

#[test]
fn nesting_beyond_the_limit_is_a_located_error() {
    for text in [
        nested_dicts(MAX_NESTING + 1),
        nested_lists(MAX_NESTING + 2),
        format!(
            "{HEADER}x {}1 {};\n",
            "1{ ".repeat(MAX_NESTING + 1),
            "} ".repeat(MAX_NESTING + 1)
        ),
    ] {
        let p = case_file("deep", text.as_bytes());
        let e = foam::read_file(&p).unwrap_err();
        located(&e, &p);
        assert!(e.message.contains("nested deeper than 100000"), "{e}");
    }
}

#[test]
fn a_macro_expansion_bomb_stops_with_a_located_error() {
    // 266 bytes of this shape took 8 s and 1.9 GB before the expansion budget.
    let mut text = format!("{HEADER}a0 1;\n");
    for k in 1..12 {
        let r = format!("$a{} ", k - 1).repeat(8);
        text.push_str(&format!("a{k} ({r});\n"));
    }
    let p = case_file("bomb", text.as_bytes());
    let t = std::time::Instant::now();
    let e = foam::read_file(&p).unwrap_err();
    located(&e, &p);
    assert!(e.message.contains("macro expansions"), "{e}");
    // Not a speed assertion: a guard against a hang (the budget is reached in well under a second).
    assert!(t.elapsed().as_secs() < 60);
    // A modest expansion is fine.
    let ok = format!("{HEADER}a (1 2 3);\nb ($a $a);\nc {{ d $b; }}\ne {{ $c }}\n");
    foam::parse_str(&ok, None).unwrap();
}

#[test]
fn huge_counts_are_checked_against_the_bytes_left() {
    let bin = |class: &str, obj: &str| {
        format!("FoamFile {{ version 2.0; format binary; class {class}; object {obj}; }}\n")
    };
    let cases: Vec<(String, Vec<u8>)> = vec![
        // The binary Cloud file that asked for 206 GB.
        (
            "cloud".into(),
            [
                bin("Cloud<basicKinematicMPPICParcel>", "positions").as_bytes(),
                b"2147483647(abc)\n",
            ]
            .concat(),
        ),
        (
            "coords".into(),
            [
                bin("Cloud<basicKinematicMPPICParcel>", "coordinates").as_bytes(),
                b"9223372036854775807(abc)\n",
            ]
            .concat(),
        ),
        (
            "labels".into(),
            [bin("labelList", "l").as_bytes(), b"2147483647(abc)\n"].concat(),
        ),
        (
            "vectors".into(),
            [bin("vectorField", "v").as_bytes(), b"4611686018427387904(abc)\n"].concat(),
        ),
        (
            "faces".into(),
            [bin("faceList", "f").as_bytes(), b"2(3(0 1 2) 2147483647(ab))\n"].concat(),
        ),
        (
            "field".into(),
            [
                bin("volScalarField", "p").as_bytes(),
                b"internalField nonuniform List<scalar> 2147483647(abc);\n",
            ]
            .concat(),
        ),
        (
            "ascii".into(),
            format!("{HEADER}x List<vector> 2147483647((1 2 3));\n").into_bytes(),
        ),
        (
            "asciitop".into(),
            b"FoamFile { version 2.0; format ascii; class labelList; object l; }\n2147483647(1 2 3)\n"
                .to_vec(),
        ),
    ];
    for (name, text) in cases {
        let p = case_file(&name, &text);
        let e = foam::read_file(&p).unwrap_err();
        located(&e, &p);
    }
}

#[test]
fn includes_of_devices_directories_and_itself_are_refused() {
    for (name, inc) in [
        ("urandom", "/dev/urandom"),
        ("zero", "/dev/zero"),
        ("dir", "/tmp"),
        ("me", "me"),
    ] {
        for body in [
            format!("#include \"{inc}\"\n"),
            format!("x (#include \"{inc}\");\n"),
        ] {
            let p = case_file(name, format!("{HEADER}{body}").as_bytes());
            let e = foam::read_file(&p).unwrap_err();
            located(&e, &p);
            let why = if name == "me" {
                "include cycle"
            } else {
                "not a regular file"
            };
            assert!(e.message.contains(why), "{e}");
        }
    }
    // A cycle through two files.
    let a = case_file("a", format!("{HEADER}#include \"b\"\n").as_bytes());
    std::fs::write(a.with_file_name("b"), format!("{HEADER}#include \"a\"\n")).unwrap();
    let e = foam::read_file(&a).unwrap_err();
    assert!(e.message.contains("include cycle"), "{e}");
}

#[test]
fn errors_in_foreign_files_give_place_and_reason_only() {
    // A file outside the case: its text must not appear in the error.
    let outside = common::scratch("parser-limits-outside").join("secret");
    std::fs::write(&outside, "root:x:0:0:root:/root:/bin/bash\n").unwrap();
    let p = case_file(
        "foreign",
        format!("{HEADER}#include \"{}\"\n", outside.display()).as_bytes(),
    );
    let e = foam::read_file(&p).unwrap_err();
    let shown = e.to_string();
    assert_eq!(e.file.as_deref(), Some(outside.as_path()), "{shown}");
    assert!(e.line > 0 && e.col > 0, "{shown}");
    assert!(!shown.contains("root"), "foreign text echoed: {shown}");
    assert!(e.source_line.is_none(), "{shown}");
    // The same text inside the case is quoted, with its line.
    let inside = p.with_file_name("inside");
    std::fs::write(&inside, "root:x:0:0:root:/root:/bin/bash\n").unwrap();
    std::fs::write(&p, format!("{HEADER}#include \"inside\"\n")).unwrap();
    let e = foam::read_file(&p).unwrap_err();
    assert!(e.to_string().contains("root:x:0:0"), "{e}");
}

#[test]
fn a_parse_on_a_small_stack_is_safe() {
    // A library caller on a 256 KiB thread: the parse runs on its own deep stack, and the value tree
    // is freed without recursion.
    let text = nested_lists(50_000);
    std::thread::Builder::new()
        .stack_size(256 << 10)
        .spawn(move || {
            let f = parse_bytes(text.as_bytes(), None).unwrap();
            drop(f);
        })
        .unwrap()
        .join()
        .unwrap();
}
