//! Property test: any value tree written (ASCII exact, or binary) and parsed back is the same tree.

use coarsefoam::foam::value::dicts_same;
use coarsefoam::foam::write::{Format, WriteOptions, to_bytes};
use coarsefoam::foam::{Dict, Entry, FoamFile, Item, Key, List, Value, parse::parse_bytes};
use proptest::prelude::*;

fn word() -> impl Strategy<Value = String> {
    "[a-zA-Z_][a-zA-Z0-9_.:]{0,8}".prop_filter("not a number word", |w| {
        coarsefoam::foam::lex::classify_number(w.as_bytes()).is_none()
    })
}

fn scalar() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>().prop_filter("finite", |x| x.is_finite()),
        -1e6f64..1e6,
        Just(0.5),
    ]
}

fn leaf() -> impl Strategy<Value = Item> {
    prop_oneof![
        word().prop_map(Item::Word),
        "[a-z ()|*.]{0,10}".prop_map(Item::Str),
        any::<i32>().prop_map(|v| Item::Label(v as i64)),
        scalar().prop_map(Item::Scalar),
        prop::collection::vec(any::<i32>(), 0..20)
            .prop_map(|v| Item::List(List::Labels(v.into_iter().map(i64::from).collect()))),
        prop::collection::vec(scalar(), 1..20).prop_map(|v| Item::List(List::Scalars(v))),
        prop::collection::vec(prop::collection::vec(any::<i16>(), 0..5), 1..12).prop_map(|v| {
            let mut offsets = vec![0];
            let mut data = Vec::new();
            for f in v {
                data.extend(f.into_iter().map(i64::from));
                offsets.push(data.len());
            }
            Item::List(List::Ragged { offsets, data })
        }),
        prop::collection::vec(word(), 0..5)
            .prop_map(|v| Item::List(List::Items(v.into_iter().map(Item::Word).collect()))),
        prop::collection::vec((scalar(), scalar(), scalar()), 1..15).prop_map(|v| {
            Item::List(List::Tuples {
                width: 3,
                data: v.into_iter().flat_map(|(a, b, c)| [a, b, c]).collect(),
            })
        }),
        (1usize..5, any::<i16>()).prop_map(|(n, v)| Item::List(List::Uniform {
            count: n,
            value: Box::new(Item::Label(v as i64))
        })),
    ]
}

fn dict(depth: u32) -> BoxedStrategy<Dict> {
    let typed = prop::collection::vec(scalar(), 0..30).prop_map(|v| {
        Value::Stream(vec![
            Item::Word("nonuniform".into()),
            Item::Word("List<scalar>".into()),
            Item::List(List::Scalars(v)),
        ])
    });
    let value = if depth == 0 {
        prop_oneof![
            4 => prop::collection::vec(leaf(), 0..4).prop_map(Value::Stream),
            1 => typed,
        ]
        .boxed()
    } else {
        prop_oneof![
            3 => prop::collection::vec(leaf(), 0..4).prop_map(Value::Stream),
            1 => dict(depth - 1).prop_map(Value::Dict),
        ]
        .boxed()
    };
    prop::collection::btree_map(word(), value, 0..6)
        .prop_map(|m| Dict {
            entries: m
                .into_iter()
                .filter(|(k, _)| k != "FoamFile")
                .map(|(k, v)| Entry {
                    key: Key::Word(k),
                    value: v,
                    pos: Default::default(),
                })
                .collect(),
            pos: Default::default(),
        })
        .boxed()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn write_then_parse_is_identity(d in dict(2), binary in any::<bool>()) {
        let mut f = FoamFile::new("dictionary", "x", None);
        f.body = d;
        let opts = WriteOptions {
            format: if binary { Format::Binary } else { Format::Ascii },
            precision: 0,
            compress: false,
        };
        let bytes = to_bytes(&f, &opts);
        let g = parse_bytes(&bytes, None).map_err(|e| TestCaseError::fail(format!("{e}\n{}", String::from_utf8_lossy(&bytes))))?;
        prop_assert!(dicts_same(&f.body, &g.body), "{}", String::from_utf8_lossy(&bytes));
    }
}
