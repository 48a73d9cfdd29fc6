//! Parsing speed of a 1-million-vector `points` file, ASCII and binary, in MB/s. A benchmark, not a
//! test: it prints figures (`cargo bench --bench foam_io`).

use std::time::Instant;

use coarsefoam::foam::write::{Format, WriteOptions, to_bytes};
use coarsefoam::foam::{FoamFile, Item, List, parse::parse_bytes};

fn best_of<F: FnMut() -> usize>(n: usize, mut f: F) -> (f64, usize) {
    let mut best = f64::MAX;
    let mut out = 0;
    for _ in 0..n {
        let t = Instant::now();
        out = f();
        best = best.min(t.elapsed().as_secs_f64());
    }
    (best, out)
}

fn main() {
    let n = 1_000_000usize;
    // A deterministic pseudo-random cloud of points (no RNG dependency needed).
    let mut s: u64 = 0x9E3779B97F4A7C15;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let data: Vec<f64> = (0..3 * n).map(|_| next() * 2.0 - 0.5).collect();
    let mut f = FoamFile::new("vectorField", "points", Some("constant/polyMesh"));
    f.items.push(Item::List(List::Tuples { width: 3, data }));
    for (label, format, precision) in [
        ("ascii, writePrecision 6", Format::Ascii, 6),
        ("ascii, full precision", Format::Ascii, 0),
        ("binary", Format::Binary, 0),
    ] {
        let opts = WriteOptions {
            format,
            precision,
            compress: false,
        };
        let t = Instant::now();
        let bytes = to_bytes(&f, &opts);
        let write_s = t.elapsed().as_secs_f64();
        let (secs, len) = best_of(3, || {
            let g = parse_bytes(&bytes, None).expect("parse");
            g.items[0].as_list().map_or(0, List::len)
        });
        assert_eq!(len, n);
        let mb = bytes.len() as f64 / 1e6;
        println!(
            "points 1e6 vectors, {label:<24}: {mb:7.1} MB, parse {secs:6.3} s = {:7.1} MB/s ({:5.1} M vectors/s); write {write_s:6.3} s",
            mb / secs,
            n as f64 / secs / 1e6
        );
    }
}
