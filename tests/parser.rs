//! The OpenFOAM file language: the syntax checklist of `reference/rust-crates.md`, binary files as
//! Debian's OpenFOAM writes them, and broken files giving positioned errors.

mod common;

use std::path::Path;

use coarsefoam::foam::value::{dicts_same, items_same};
use coarsefoam::foam::write::{self, Format, WriteOptions};
use coarsefoam::foam::{self, Dims, Item, List, Value, parse_str};

fn body(text: &str) -> foam::Dict {
    match parse_str(text, None) {
        Ok(f) => f.body,
        Err(e) => panic!("parse failed: {e}\n{text}"),
    }
}

fn stream<'a>(d: &'a foam::Dict, k: &str) -> &'a [Item] {
    d.stream(k).unwrap()
}

#[test]
fn numbers_words_and_switches() {
    let d = body(
        "a 1; b 1.; c .1; d 1e-3; e nan; f inf; g -inf; h infinity; i inference; j yes; k off;",
    );
    assert!(matches!(stream(&d, "a"), [Item::Label(1)]));
    assert_eq!(d.scalar("b").unwrap(), 1.0);
    assert_eq!(d.scalar("c").unwrap(), 0.1);
    assert_eq!(d.scalar("d").unwrap(), 1e-3);
    assert!(d.scalar("e").unwrap().is_nan());
    assert_eq!(d.scalar("f").unwrap(), f64::INFINITY);
    assert_eq!(d.scalar("g").unwrap(), f64::NEG_INFINITY);
    assert_eq!(d.scalar("h").unwrap(), f64::INFINITY);
    assert_eq!(d.word("i").unwrap(), "inference");
    assert!(d.switch("j").unwrap());
    assert!(!d.switch("k").unwrap());
}

#[test]
fn words_with_punctuation_and_multi_token_values() {
    let d = body(
        "divSchemes { default none; div(phi,U) Gauss linearUpwind grad(U); \
         div((nuEff*dev2(T(grad(U))))) Gauss linear; }\n\
         laplacianSchemes { laplacian((1|A(U)),p) Gauss linear corrected; }\n\
         alpha.water 1; thermo:rho 2; empty;",
    );
    let div = d.dict("divSchemes").unwrap();
    let s = div.stream("div(phi,U)").unwrap();
    assert_eq!(s.len(), 3);
    assert_eq!(s[2].as_word(), Some("grad(U)"));
    assert!(div.get("div((nuEff*dev2(T(grad(U)))))").is_some());
    assert!(
        d.dict("laplacianSchemes")
            .unwrap()
            .get("laplacian((1|A(U)),p)")
            .is_some()
    );
    assert_eq!(d.label("alpha.water").unwrap(), 1);
    assert_eq!(d.label("thermo:rho").unwrap(), 2);
    assert!(stream(&d, "empty").is_empty());
}

#[test]
fn regex_keys_and_quoted_strings() {
    let d = body(
        "solvers { \".*\" { x 1; } p { solver PCG; } \"(U|k|epsilon)Final\" { solver smoothSolver; } }\n\
         name \"a b\";",
    );
    let s = d.dict("solvers").unwrap();
    assert_eq!(
        s.dict("kFinal").unwrap().word("solver").unwrap(),
        "smoothSolver"
    );
    assert_eq!(s.dict("p").unwrap().word("solver").unwrap(), "PCG");
    assert_eq!(s.dict("anything").unwrap().label("x").unwrap(), 1);
    assert!(s.get("kFinalX").is_some()); // matched by ".*"
    // The last pattern that matches wins, as in OpenFOAM.
    let t = body("s { \"(U|k)Final\" { a 1; } \".*Final\" { a 2; } }");
    assert_eq!(
        t.dict("s")
            .unwrap()
            .dict("UFinal")
            .unwrap()
            .label("a")
            .unwrap(),
        2
    );
    assert!(matches!(stream(&d, "name"), [Item::Str(x)] if x == "a b"));
}

#[test]
fn nested_dicts_duplicates_and_spurious_semicolons() {
    let d = body("a { b { c 1; }; }; a { b { d 2; } } x 1; x 2;;");
    let b = d.dict("a").unwrap().dict("b").unwrap();
    assert_eq!(b.label("c").unwrap(), 1, "dicts merge");
    assert_eq!(b.label("d").unwrap(), 2);
    assert_eq!(d.label("x").unwrap(), 2, "last wins");
    assert_eq!(d.entries.len(), 2);
    let e = body("a {} b { }");
    assert!(e.dict("a").unwrap().entries.is_empty());
}

#[test]
fn lists_of_every_shape() {
    let d = body(
        "a 3(1 2 3); b (1 2 3); c (); d 0(); e 2(3(1 2 3) 4(4 5 6 7)); f 2{1}; g 2{(1 2 3)}; \
         h ((0 0 0) (1 0.5 0)); i (a (1 2) \"s\"); j List<scalar> 3(1 2 3.5);",
    );
    let list = |k: &str| match stream(&d, k) {
        [.., Item::List(l)] => l.clone(),
        other => panic!("{k}: {other:?}"),
    };
    assert_eq!(list("a").to_labels().unwrap(), vec![1, 2, 3]);
    assert_eq!(list("b").to_labels().unwrap(), vec![1, 2, 3]);
    assert!(list("c").is_empty() && list("d").is_empty());
    let (off, data) = list("e").to_ragged().unwrap();
    assert_eq!(off, vec![0, 3, 7]);
    assert_eq!(data, vec![1, 2, 3, 4, 5, 6, 7]);
    assert_eq!(list("f").to_labels().unwrap(), vec![1, 1]);
    assert_eq!(
        list("g").to_tuples(3).unwrap(),
        vec![1., 2., 3., 1., 2., 3.]
    );
    assert_eq!(
        list("h").to_tuples(3).unwrap(),
        vec![0., 0., 0., 1., 0.5, 0.]
    );
    assert_eq!(list("i").len(), 3);
    assert_eq!(list("j").to_scalars().unwrap(), vec![1., 2., 3.5]);
}

#[test]
fn a_label_before_a_list_is_not_a_count_inside_values() {
    // blockMesh edges: `arc 0 3 (1 0 0)` is two labels and a point.
    let d = body("edges ( arc 0 3 (1 0 0) arc 1 2 origin (0 0 0) );");
    let Item::List(l) = &stream(&d, "edges")[0] else {
        panic!()
    };
    let items = l.items();
    assert_eq!(items.len(), 9);
    assert!(matches!(items[2], Item::Label(3)));
    assert!(matches!(&items[3], Item::List(p) if p.len() == 3));
}

#[test]
fn blockmesh_grading_and_dimensions() {
    let d = body(
        "blocks ( hex (0 1 2 3 4 5 6 7) (40 1 64) simpleGrading (1 ((0.1 0.25 41.9) (0.9 0.75 1)) 1) );\n\
         dimensions [0 1 -1 0 0 0 0]; nu [0 2 -1 0 0 0 0] 1e-05; nu2 nu [0 2 -1 0 0] 1e-05; \
         sym [m^2 s^-1] 3;",
    );
    let Item::List(b) = &stream(&d, "blocks")[0] else {
        panic!()
    };
    assert_eq!(b.len(), 5);
    assert!(matches!(&stream(&d, "dimensions")[0], Item::Dims(Dims::Numeric(v)) if v.len() == 7));
    assert_eq!(d.scalar("nu").unwrap(), 1e-5);
    assert_eq!(d.scalar("nu2").unwrap(), 1e-5);
    assert!(matches!(&stream(&d, "sym")[0], Item::Dims(Dims::Symbolic(s)) if s == "m^2 s^-1"));
}

#[test]
fn fields_uniform_and_nonuniform() {
    let d = body(
        "internalField uniform (0 0 0);\n\
         boundaryField { inlet { type fixedValue; value nonuniform List<vector> 2((1 2 3) (4 5 6)); } \
         wall { type calculated; value nonuniform List<scalar> 0(); } }",
    );
    let bf = d.dict("boundaryField").unwrap();
    let v = bf.dict("inlet").unwrap().stream("value").unwrap();
    assert_eq!(v[2].as_list().unwrap().to_tuples(3).unwrap().len(), 6);
    let w = bf.dict("wall").unwrap().stream("value").unwrap();
    assert!(w[2].as_list().unwrap().is_empty());
}

#[test]
fn macros_and_scopes() {
    let e = parse_str("k $internal; internal uniform 0;", None).unwrap_err();
    assert!(e.message.contains("undefined variable '$internal'"), "{e}");
    let d = body(
        "a 1; b { c 2; d { e $..c; f $:a; g $c; } } h $b.c; i $:b.d.e;\n\
         p { solver PCG; tol 1; } pFinal { $p; tol 0; } internalField uniform 3; v $internalField;",
    );
    let dd = d.dict("b").unwrap().dict("d").unwrap();
    assert_eq!(dd.label("e").unwrap(), 2);
    assert_eq!(dd.label("f").unwrap(), 1);
    assert_eq!(dd.label("g").unwrap(), 2);
    assert_eq!(d.label("h").unwrap(), 2);
    assert_eq!(d.label("i").unwrap(), 2);
    let pf = d.dict("pFinal").unwrap();
    assert_eq!(pf.word("solver").unwrap(), "PCG");
    assert_eq!(pf.label("tol").unwrap(), 0);
    assert!(matches!(stream(&d, "v"), [Item::Word(u), Item::Label(3)] if u == "uniform"));
}

#[test]
fn comments_directives_and_verbatim() {
    let dir = common::scratch("parser-include");
    std::fs::write(dir.join("inc"), "x 5; y { z 6; }\n").unwrap();
    let main = dir.join("main");
    std::fs::write(
        &main,
        "/* block\n comment */ a 1; // line\n#include \"inc\"\n#includeIfPresent \"absent\"\n\
         w $x; #remove y\n code #{ int i = 0; // c++ #};\n#includeFunc streamlines\n\
         #inputMode overwrite\n a 2;\n",
    )
    .unwrap();
    let f = foam::read_file(&main).unwrap();
    assert_eq!(f.body.label("a").unwrap(), 2);
    assert_eq!(f.body.label("w").unwrap(), 5);
    assert!(f.body.get("y").is_none());
    assert!(matches!(f.body.stream("code").unwrap(), [Item::Verbatim(v)] if v.contains("int i")));
    assert!(f.body.get("#includeFunc").is_some());
    // #includeEtc resolves against Debian's OpenFOAM etc folder.
    let etc = dir.join("etc");
    std::fs::write(
        &etc,
        "internalField uniform 0;\na { type patch; }\n#includeEtc \"caseDicts/setConstraintTypes\"\n",
    )
    .unwrap();
    let f = foam::read_file(&etc).unwrap();
    assert!(
        f.body.get("cyclic").is_some(),
        "{:?}",
        f.body.keys().collect::<Vec<_>>()
    );
}

#[test]
fn gz_files_are_read_transparently() {
    let dir = common::scratch("parser-gz");
    let f = parse_str(
        "FoamFile { version 2.0; format ascii; class dictionary; object x; }\na (1 2 3);",
        None,
    )
    .unwrap();
    let opts = WriteOptions {
        compress: true,
        ..WriteOptions::exact()
    };
    let written = write::write_file(&dir.join("x"), &f, &opts).unwrap();
    assert!(written.ends_with("x.gz"));
    let g = foam::read_file(&dir.join("x")).unwrap();
    assert!(dicts_same(&f.body, &g.body));
}

fn same_files(a: &foam::FoamFile, b: &foam::FoamFile) -> bool {
    dicts_same(&a.body, &b.body)
        && a.items.len() == b.items.len()
        && a.items.iter().zip(&b.items).all(|(x, y)| items_same(x, y))
}

#[test]
fn binary_mesh_from_openfoam_equals_ascii() {
    let case = common::scratch("parser-binary");
    common::copy_tree(
        &common::tutorials().join("incompressible/icoFoam/cavity/cavity"),
        &case,
    );
    common::foam_run_ok(&case, "blockMesh");
    let mesh = case.join("constant/polyMesh");
    let ascii: Vec<_> = ["points", "faces", "owner", "neighbour", "boundary"]
        .iter()
        .map(|n| foam::read_file(&mesh.join(n)).unwrap())
        .collect();
    let cd = case.join("system/controlDict");
    let text = std::fs::read_to_string(&cd)
        .unwrap()
        .replace("writeFormat     ascii", "writeFormat     binary");
    std::fs::write(&cd, text).unwrap();
    common::foam_run_ok(&case, "foamFormatConvert -constant");
    let head = std::fs::read(mesh.join("points")).unwrap();
    assert!(String::from_utf8_lossy(&head[..800]).contains("format      binary"));
    for (n, a) in ["points", "faces", "owner", "neighbour", "boundary"]
        .iter()
        .zip(&ascii)
    {
        let b = foam::read_file(&mesh.join(n)).unwrap();
        if *n == "faces" {
            // Binary faces are a faceCompactList: offsets then flat labels.
            assert_eq!(b.class(), Some("faceCompactList"));
            let (off, data) = a.items[0].as_list().unwrap().to_ragged().unwrap();
            let boff = b.items[0].as_list().unwrap().to_labels().unwrap();
            let bdata = b.items[1].as_list().unwrap().to_labels().unwrap();
            assert_eq!(off.iter().map(|&x| x as i64).collect::<Vec<_>>(), boff);
            assert_eq!(data, bdata);
        } else {
            assert!(same_files(a, &b), "{n} differs between ascii and binary");
        }
    }
    // And our binary writer's output reads back the same, and OpenFOAM reads it (checkMesh).
    for n in ["points", "owner", "neighbour"] {
        let f = foam::read_file(&mesh.join(n)).unwrap();
        let opts = WriteOptions {
            format: Format::Binary,
            precision: 0,
            compress: false,
        };
        write::write_file(&mesh.join(n), &f, &opts).unwrap();
        let g = foam::read_file(&mesh.join(n)).unwrap();
        assert!(same_files(&f, &g), "{n}: our binary round trip differs");
    }
    common::foam_run_ok(&case, "checkMesh");
}

#[test]
fn binary_label64_scalar32() {
    let mut bytes = b"FoamFile { version 2.0; format binary; arch \"LSB;label=64;scalar=32\"; class labelList; object owner; }\n3\n(".to_vec();
    for v in [7i64, -1, 1 << 40] {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    bytes.extend_from_slice(b")\n");
    let f = foam::parse::parse_bytes(&bytes, None).unwrap();
    assert_eq!(
        f.items[0].as_list().unwrap().to_labels().unwrap(),
        vec![7, -1, 1 << 40]
    );
    let mut bytes = b"FoamFile { version 2.0; format binary; arch \"LSB;label=32;scalar=32\"; class volScalarField; object p; }\ninternalField nonuniform List<scalar> 2(".to_vec();
    for v in [1.5f32, -2.25] {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    bytes.extend_from_slice(b");\n");
    let f = foam::parse::parse_bytes(&bytes, None).unwrap();
    let s = f.body.stream("internalField").unwrap();
    assert_eq!(
        s[2].as_list().unwrap().to_scalars().unwrap(),
        vec![1.5, -2.25]
    );
    // A ')' byte inside the payload does not end the list.
    let mut bytes =
        b"FoamFile { version 2.0; format binary; class labelList; object o; }\n2(".to_vec();
    bytes.extend_from_slice(&(b')' as i32).to_le_bytes());
    bytes.extend_from_slice(&41i32.to_le_bytes());
    bytes.extend_from_slice(b")");
    let f = foam::parse::parse_bytes(&bytes, None).unwrap();
    assert_eq!(
        f.items[0].as_list().unwrap().to_labels().unwrap(),
        vec![41, 41]
    );
    // Truncated payload: a positioned error.
    let mut bytes =
        b"FoamFile { version 2.0; format binary; class labelList; object o; }\n3(".to_vec();
    bytes.extend_from_slice(&1i32.to_le_bytes());
    let e = foam::parse::parse_bytes(&bytes, None).unwrap_err();
    assert!(e.message.contains("truncated binary list"), "{e}");
    assert_eq!(e.line, 2);
}

/// Each broken file: (name, line, column, words the message must contain).
const BAD: &[(&str, u32, u32, &str)] = &[
    ("unclosed-brace", 3, 1, "unclosed '{'"),
    (
        "missing-semicolon",
        2,
        9,
        "missing ';' after the value of keyword 'b'",
    ),
    (
        "count-mismatch",
        2,
        1,
        "the count says 3 but the list has 2",
    ),
    ("unclosed-list", 3, 1, "unclosed '('"),
    ("unterminated-string", 2, 10, "unterminated string"),
    ("undefined-macro", 3, 3, "undefined variable '$c'"),
    ("unsupported-codestream", 2, 3, "unsupported: '#codeStream'"),
    ("unknown-directive", 2, 1, "unknown directive '#frobnicate'"),
    ("stray-close", 3, 1, "unexpected '}'"),
    ("missing-include", 2, 10, "no such file"),
    ("unclosed-comment", 2, 6, "unterminated comment"),
];

#[test]
fn broken_files_give_positioned_errors_and_nonzero_exit() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad-input");
    for (name, line, col, words) in BAD {
        let p = dir.join(name);
        let e = foam::read_file(&p).expect_err(name);
        assert!(e.message.contains(words), "{name}: {e}");
        assert_eq!((e.line, e.col), (*line, *col), "{name}: {e}");
        assert_eq!(e.file.as_deref(), Some(p.as_path()), "{name}");
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_coarsefoam"))
            .arg("parse")
            .arg(&p)
            .output()
            .unwrap();
        assert!(
            !out.status.success(),
            "{name}: exit status must be non-zero"
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!("{}:{line}:{col}:", p.display())),
            "{name}: {err}"
        );
        assert!(out.stdout.is_empty(), "{name}: nothing may be written");
    }
}

#[test]
fn typed_access_errors_name_the_keyword() {
    let f = parse_str("a word; b 1 2; c { }", Some(Path::new("system/x"))).unwrap();
    let e = f.body.scalar("a").unwrap_err();
    assert!(e.message.contains("'a' must be a number"), "{e}");
    assert_eq!((e.line, e.col), (1, 1));
    let e = f.body.scalar("b").unwrap_err();
    assert!(e.message.contains("single value"), "{e}");
    let e = f.body.dict("c").unwrap().scalar("zz").unwrap_err();
    assert!(e.message.contains("'zz' is undefined"), "{e}");
    assert!(format!("{e}").starts_with("system/x:1:"), "{e}");
    let e = f.body.dict("a").unwrap_err();
    assert!(e.message.contains("must be a dictionary"), "{e}");
    assert!(matches!(f.body.get("c").unwrap().value, Value::Dict(_)));
    let _ = List::Labels(vec![]);
}

#[test]
fn binary_cloud_files_from_mppicfoam_equal_ascii() {
    // One MPPICFoam step of the column tutorial written in ASCII with 17 digits, then converted to
    // binary by foamFormatConvert: the parsed parcel files must be identical.
    let case = common::scratch("parser-cloud-binary");
    common::copy_tree(
        &common::tutorials().join("lagrangian/MPPICFoam/column"),
        &case,
    );
    let cd = case.join("system/controlDict");
    let text = std::fs::read_to_string(&cd).unwrap();
    let mut out = String::new();
    for line in text.lines() {
        let l = match line.split_whitespace().next() {
            Some("endTime") => "endTime 0.0002;".to_string(),
            Some("writeInterval") => "writeInterval 0.0002;".to_string(),
            Some("writePrecision") => "writePrecision 17;".to_string(),
            _ => line.to_string(),
        };
        out.push_str(&l);
        out.push('\n');
    }
    std::fs::write(&cd, &out).unwrap();
    common::foam_run_ok(&case, "blockMesh");
    common::foam_run_ok(&case, "MPPICFoam");
    let dir = case.join("0.0002/lagrangian/kinematicCloud");
    // (origId is not compared: foamFormatConvert rewrites it as -1.)
    let names = ["coordinates", "positions", "U", "d", "active", "nParticle"];
    let ascii: Vec<_> = names
        .iter()
        .map(|n| foam::read_file(&dir.join(n)).unwrap())
        .collect();
    std::fs::write(
        &cd,
        out.replace("writeFormat     ascii", "writeFormat     binary"),
    )
    .unwrap();
    common::foam_run_ok(&case, "foamFormatConvert -time 0.0002");
    let head = std::fs::read(dir.join("coordinates")).unwrap();
    assert!(String::from_utf8_lossy(&head[..900]).contains("binary"));
    for (n, a) in names.iter().zip(&ascii) {
        let b = foam::read_file(&dir.join(n)).unwrap();
        if *n == "positions" {
            // OpenFOAM recomputes positions from the barycentric coordinates: round-off only.
            let pa = a.items[0].as_list().unwrap().items();
            let pb = b.items[0].as_list().unwrap().items();
            assert_eq!(pa.len(), pb.len());
            for (x, y) in pa.iter().zip(&pb) {
                match (x, y) {
                    (Item::List(u), Item::List(v)) => {
                        for (p, q) in u.to_scalars().unwrap().iter().zip(v.to_scalars().unwrap()) {
                            assert!((p - q).abs() < 1e-15, "{p} vs {q}");
                        }
                    }
                    _ => assert!(items_same(x, y)),
                }
            }
        } else {
            assert!(same_files(a, &b), "{n} differs between ascii and binary");
        }
        // Our binary writer reads back to the same tree.
        let opts = WriteOptions {
            format: Format::Binary,
            precision: 0,
            compress: false,
        };
        let bytes = write::to_bytes(&b, &opts);
        let c = foam::parse::parse_bytes(&bytes, None).unwrap();
        assert!(same_files(&b, &c), "{n}: our binary writer differs");
    }
}

#[test]
fn headerless_face_list_reads_as_openfoam_reads_it() {
    let f = parse_str("2(4(0 3 2 1) 3(4 5 6))", None).unwrap();
    let (off, data) = f.items[0].as_list().unwrap().to_ragged().unwrap();
    assert_eq!(off, vec![0, 4, 7]);
    assert_eq!(data, vec![0, 3, 2, 1, 4, 5, 6]);
}
