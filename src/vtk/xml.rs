//! VTK's XML file formats, written directly: `.vtu` (unstructured grid) and `.vtp` (poly data) pieces
//! with every data array in one raw appended section, and `.pvd` collections.
//!
//! Each array is encoded once into the bytes that go into the appended section ([`Encoded`]): VTK's
//! `UInt64` header and the little-endian values, either as they are or as zlib blocks of
//! [`BLOCK`] bytes with VTK's compression header (`vtkZLibDataCompressor`: number of blocks, block
//! size, size of the last block, compressed size of each block). Blocks are compressed in parallel,
//! each from a reset compressor, so the bytes do not depend on the thread count. An array that does
//! not change between the files of an export (the mesh) is encoded once and copied into each file.
//!
//! Why not `vtkio`'s writer (which the crate still uses for the cell-type names and, in the tests,
//! to read the files back): it base64-encodes every array and makes a new zlib encoder for each
//! 32 KiB block; on the 90 000-cell thrown bead, 62 % of the export's time went into zeroing those
//! encoders' buffers (session 5's profile, in its issue note), and nothing could be reused between
//! time directories.

use std::fs;
use std::io::{BufWriter, Write};
use std::path::Path;

use flate2::{Compress, Compression, FlushCompress, Status};
use rayon::prelude::*;

use crate::foam::{FoamError, FoamResult};

/// Uncompressed size of one zlib block (bytes).
pub const BLOCK: usize = 1 << 17;

/// The value type of a data array, as VTK names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scalar {
    /// `Float64`.
    F64,
    /// `Int64`.
    I64,
    /// `UInt64`.
    U64,
    /// `UInt8`.
    U8,
}

impl Scalar {
    fn vtk_name(self) -> &'static str {
        match self {
            Scalar::F64 => "Float64",
            Scalar::I64 => "Int64",
            Scalar::U64 => "UInt64",
            Scalar::U8 => "UInt8",
        }
    }
}

/// How the appended section holds the bytes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Encoding {
    /// As they are (`encoding="raw"`): the smallest and fastest.
    #[default]
    Raw,
    /// Base64 text (`encoding="base64"`): a third larger, safe in any text tool (and the only
    /// appended form `vtkio` reads back).
    Base64,
}

/// An array's bytes as they go into a raw appended section (header included).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Encoded {
    bytes: Vec<u8>,
    /// Length of VTK's header at the start of `bytes`.
    header: usize,
    compressed: bool,
}

impl Encoded {
    /// Encodes little-endian values (`raw`) with zlib `level` (0: stored as they are, 1-9: zlib).
    pub fn new(raw: &[u8], level: u32) -> FoamResult<Encoded> {
        if level == 0 {
            let mut bytes = Vec::with_capacity(8 + raw.len());
            bytes.extend_from_slice(&(raw.len() as u64).to_le_bytes());
            bytes.extend_from_slice(raw);
            return Ok(Encoded {
                bytes,
                header: 8,
                compressed: false,
            });
        }
        let level = Compression::new(level.min(9));
        let blocks: Vec<Vec<u8>> = raw
            .par_chunks(BLOCK)
            .map_init(|| Compress::new(level, true), deflate_block)
            .collect::<Result<_, _>>()
            .map_err(|e| FoamError::msg(format!("zlib compression failed: {e}")))?;
        // VTK reads a last-block size of 0 as a full block, vtkio as an empty one: a full last
        // block is given its size, which both read the same way.
        let last = match raw.len() % BLOCK {
            0 if !raw.is_empty() => BLOCK,
            r => r,
        };
        let total: usize = blocks.iter().map(Vec::len).sum();
        let mut bytes = Vec::with_capacity(8 * (3 + blocks.len()) + total);
        for h in [blocks.len(), BLOCK, last] {
            bytes.extend_from_slice(&(h as u64).to_le_bytes());
        }
        for b in &blocks {
            bytes.extend_from_slice(&(b.len() as u64).to_le_bytes());
        }
        let header = bytes.len();
        for b in &blocks {
            bytes.extend_from_slice(b);
        }
        Ok(Encoded {
            bytes,
            header,
            compressed: true,
        })
    }

    /// Encoded `f64` values.
    pub fn f64s(values: &[f64], level: u32) -> FoamResult<Encoded> {
        Encoded::new(&le_bytes(values, |v| v.to_le_bytes()), level)
    }

    /// Encoded `i64` values.
    pub fn i64s(values: &[i64], level: u32) -> FoamResult<Encoded> {
        Encoded::new(&le_bytes(values, |v| v.to_le_bytes()), level)
    }

    /// Encoded `u64` values.
    pub fn u64s(values: &[u64], level: u32) -> FoamResult<Encoded> {
        Encoded::new(&le_bytes(values, |v| v.to_le_bytes()), level)
    }

    /// The bytes as an appended section of `encoding` holds them: in base64, VTK encodes a
    /// compressed array's header and its blocks separately, an uncompressed one as a whole.
    fn appended(&self, encoding: Encoding) -> std::borrow::Cow<'_, [u8]> {
        use base64::Engine as _;
        let b64 = |b: &[u8]| {
            base64::engine::general_purpose::STANDARD
                .encode(b)
                .into_bytes()
        };
        match encoding {
            Encoding::Raw => std::borrow::Cow::Borrowed(&self.bytes),
            Encoding::Base64 if self.compressed => {
                let (head, data) = self.bytes.split_at(self.header);
                let mut out = b64(head);
                out.extend(b64(data));
                std::borrow::Cow::Owned(out)
            }
            Encoding::Base64 => std::borrow::Cow::Owned(b64(&self.bytes)),
        }
    }
}

fn le_bytes<T: Copy, const N: usize>(values: &[T], f: impl Fn(T) -> [u8; N]) -> Vec<u8> {
    let mut out = Vec::with_capacity(N * values.len());
    for &v in values {
        out.extend_from_slice(&f(v));
    }
    out
}

/// One zlib stream of `block` from the reset compressor `c`.
fn deflate_block(c: &mut Compress, block: &[u8]) -> Result<Vec<u8>, flate2::CompressError> {
    c.reset();
    let mut out = Vec::with_capacity(block.len() / 2 + 64);
    loop {
        let done = c.total_in() as usize;
        if out.len() == out.capacity() {
            out.reserve(out.capacity().max(64));
        }
        if let Status::StreamEnd =
            c.compress_vec(&block[done..], &mut out, FlushCompress::Finish)?
        {
            return Ok(out);
        }
    }
}

/// A named data array of a piece.
#[derive(Clone, Debug)]
pub struct Array {
    /// Name shown by ParaView.
    pub name: String,
    /// Value type.
    pub scalar: Scalar,
    /// Values per point or cell (1 scalar, 3 vector).
    pub components: usize,
    /// The values.
    pub data: Encoded,
}

impl Array {
    /// An `f64` array of `components` values per item.
    pub fn f64s(name: &str, components: usize, v: &[f64], level: u32) -> FoamResult<Array> {
        Ok(Array::new(
            name,
            Scalar::F64,
            components,
            Encoded::f64s(v, level)?,
        ))
    }

    /// An `i64` array of one value per item.
    pub fn i64s(name: &str, v: &[i64], level: u32) -> FoamResult<Array> {
        Ok(Array::new(name, Scalar::I64, 1, Encoded::i64s(v, level)?))
    }

    /// A `u64` array of one value per item.
    pub fn u64s(name: &str, v: &[u64], level: u32) -> FoamResult<Array> {
        Ok(Array::new(name, Scalar::U64, 1, Encoded::u64s(v, level)?))
    }

    /// A `u8` array of one value per item.
    pub fn u8s(name: &str, v: &[u8], level: u32) -> FoamResult<Array> {
        Ok(Array::new(name, Scalar::U8, 1, Encoded::new(v, level)?))
    }

    fn new(name: &str, scalar: Scalar, components: usize, data: Encoded) -> Array {
        Array {
            name: name.to_string(),
            scalar,
            components,
            data,
        }
    }
}

/// The cells of a piece.
#[derive(Clone, Copy, Debug)]
pub enum Topology<'a> {
    /// An unstructured grid's cells: vertex lists, their ends and VTK cell types.
    Cells {
        /// Concatenated vertex lists.
        connectivity: &'a Array,
        /// End of each cell in `connectivity`.
        offsets: &'a Array,
        /// VTK cell type of each cell.
        types: &'a Array,
    },
    /// Poly data of vertices (one point each: a cloud).
    Verts {
        /// Concatenated point lists.
        connectivity: &'a Array,
        /// End of each vertex cell.
        offsets: &'a Array,
    },
    /// Poly data of polygons (a patch).
    Polys {
        /// Concatenated point lists.
        connectivity: &'a Array,
        /// End of each polygon.
        offsets: &'a Array,
    },
}

/// One piece of a `.vtu` or `.vtp` file.
#[derive(Clone, Debug)]
pub struct Piece<'a> {
    /// Number of points.
    pub n_points: usize,
    /// Number of cells (grid cells, vertices or polygons).
    pub n_cells: usize,
    /// Point coordinates (3 `Float64` components, m).
    pub points: &'a Array,
    /// The cells.
    pub topology: Topology<'a>,
    /// Arrays with one item per point.
    pub point_data: Vec<&'a Array>,
    /// Arrays with one item per cell.
    pub cell_data: Vec<&'a Array>,
}

/// Writes a piece as a `.vtu` (grid cells) or `.vtp` (vertices or polygons) file, atomically.
pub fn write_piece(path: &Path, piece: &Piece, encoding: Encoding) -> FoamResult<()> {
    let (file_type, arrays_of_cells): (&str, Vec<(&str, &Array)>) = match piece.topology {
        Topology::Cells {
            connectivity,
            offsets,
            types,
        } => (
            "UnstructuredGrid",
            vec![
                ("connectivity", connectivity),
                ("offsets", offsets),
                ("types", types),
            ],
        ),
        Topology::Verts {
            connectivity,
            offsets,
        }
        | Topology::Polys {
            connectivity,
            offsets,
        } => (
            "PolyData",
            vec![("connectivity", connectivity), ("offsets", offsets)],
        ),
    };
    let all: Vec<&Array> = piece
        .point_data
        .iter()
        .chain(&piece.cell_data)
        .copied()
        .chain([piece.points])
        .chain(arrays_of_cells.iter().map(|a| a.1))
        .collect();
    let compressed = piece.points.data.compressed;
    if all.iter().any(|a| a.data.compressed != compressed) {
        return Err(FoamError::file(
            path,
            "arrays encoded with and without compression in one file",
        ));
    }
    let mut head = String::new();
    head.push_str("<?xml version=\"1.0\"?>\n");
    head.push_str(&format!(
        "<VTKFile type=\"{file_type}\" version=\"1.0\" byte_order=\"LittleEndian\" \
         header_type=\"UInt64\"{}>\n  <{file_type}>\n",
        if compressed {
            " compressor=\"vtkZLibDataCompressor\""
        } else {
            ""
        }
    ));
    let n = (piece.n_points, piece.n_cells);
    head.push_str(&match piece.topology {
        Topology::Cells { .. } => format!(
            "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n",
            n.0, n.1
        ),
        Topology::Verts { .. } => format!(
            "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"0\" \
             NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
            n.0, n.1
        ),
        Topology::Polys { .. } => format!(
            "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"0\" \
             NumberOfStrips=\"0\" NumberOfPolys=\"{}\">\n",
            n.0, n.1
        ),
    });
    let bodies: Vec<std::borrow::Cow<[u8]>> =
        all.iter().map(|a| a.data.appended(encoding)).collect();
    let mut sizes = bodies.iter().map(|b| b.len());
    let mut offset = 0usize;
    let mut element = |head: &mut String, tag: &str, arrays: &[(&str, &Array)]| {
        if arrays.is_empty() {
            return;
        }
        head.push_str(&format!("      <{tag}>\n"));
        for (name, a) in arrays {
            head.push_str(&format!(
                "        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" \
                 format=\"appended\" offset=\"{offset}\"/>\n",
                a.scalar.vtk_name(),
                xml_escape(name),
                a.components
            ));
            offset += sizes.next().unwrap_or(0);
        }
        head.push_str(&format!("      </{tag}>\n"));
    };
    let pd: Vec<(&str, &Array)> = piece
        .point_data
        .iter()
        .map(|a| (a.name.as_str(), *a))
        .collect();
    let cd: Vec<(&str, &Array)> = piece
        .cell_data
        .iter()
        .map(|a| (a.name.as_str(), *a))
        .collect();
    element(&mut head, "PointData", &pd);
    element(&mut head, "CellData", &cd);
    element(&mut head, "Points", &[("Points", piece.points)]);
    let cells_tag = match piece.topology {
        Topology::Cells { .. } => "Cells",
        Topology::Verts { .. } => "Verts",
        Topology::Polys { .. } => "Polys",
    };
    element(&mut head, cells_tag, &arrays_of_cells);
    head.push_str(&format!(
        "    </Piece>\n  </{file_type}>\n  <AppendedData encoding=\"{}\">\n   _",
        match encoding {
            Encoding::Raw => "raw",
            Encoding::Base64 => "base64",
        }
    ));
    write_atomic(path, |w| {
        w.write_all(head.as_bytes())?;
        for b in &bodies {
            w.write_all(b)?;
        }
        w.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
    })
}

fn vtk_err(path: &Path, e: impl std::fmt::Display) -> FoamError {
    FoamError::file(path, format!("cannot write VTK file: {e}"))
}

/// Writes through a temporary file in the same directory, renamed over `path` when complete, so a
/// reader never sees half a file.
pub fn write_atomic(
    path: &Path,
    body: impl FnOnce(&mut BufWriter<fs::File>) -> std::io::Result<()>,
) -> FoamResult<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    if let Some(d) = dir {
        fs::create_dir_all(d).map_err(|e| FoamError::file(d, format!("cannot create: {e}")))?;
    }
    let name = path
        .file_name()
        .ok_or_else(|| FoamError::file(path, "not a file name"))?
        .to_string_lossy();
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let f = fs::File::create(&tmp)?;
        let mut w = BufWriter::with_capacity(1 << 20, f);
        body(&mut w)?;
        let f = w.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(vtk_err(path, e));
    }
    Ok(())
}

/// `s` with XML's five special characters escaped.
pub fn xml_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c => o.push(c),
        }
    }
    o
}

/// One data set of a ParaView collection.
#[derive(Clone, Debug, PartialEq)]
pub struct PvdEntry {
    /// Time (s).
    pub time: f64,
    /// Part number: data sets of the same time and different parts form the blocks of one data set.
    pub part: usize,
    /// Block name shown by ParaView, if any.
    pub name: Option<String>,
    /// File, relative to the `.pvd` file's directory.
    pub file: String,
}

/// Writes a ParaView collection (`.pvd`) of one data set per time: `(time (s), file relative to
/// the .pvd)`.
pub fn write_pvd(path: &Path, entries: &[(f64, String)]) -> FoamResult<()> {
    let e: Vec<PvdEntry> = entries
        .iter()
        .map(|(t, f)| PvdEntry {
            time: *t,
            part: 0,
            name: None,
            file: f.clone(),
        })
        .collect();
    write_pvd_entries(path, &e)
}

/// Writes a ParaView collection (`.pvd`) with explicit parts and block names.
pub fn write_pvd_entries(path: &Path, entries: &[PvdEntry]) -> FoamResult<()> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" \
         byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for e in entries {
        if !e.time.is_finite() {
            return Err(FoamError::file(
                path,
                format!("time {} of '{}' is not a finite number", e.time, e.file),
            ));
        }
        s.push_str(&format!(
            "    <DataSet timestep=\"{}\" group=\"\" part=\"{}\"",
            e.time, e.part
        ));
        if let Some(n) = &e.name {
            s.push_str(&format!(" name=\"{}\"", xml_escape(n)));
        }
        s.push_str(&format!(" file=\"{}\"/>\n", xml_escape(&e.file)));
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    write_atomic(path, |w| w.write_all(s.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use flate2::read::ZlibDecoder;
    use std::io::Read;

    fn u64_at(b: &[u8], i: usize) -> usize {
        u64::from_le_bytes(b[8 * i..8 * i + 8].try_into().unwrap()) as usize
    }

    /// Decodes VTK's compressed layout by the format's own rules (VTK's reading of a last-block
    /// size of 0 as a full block included).
    fn inflate(e: &Encoded) -> Vec<u8> {
        let b = &e.bytes;
        let (nb, nu, np) = (u64_at(b, 0), u64_at(b, 1), u64_at(b, 2));
        let mut at = 8 * (3 + nb);
        let mut out = Vec::new();
        for i in 0..nb {
            let nc = u64_at(b, 3 + i);
            let mut block = Vec::new();
            ZlibDecoder::new(&b[at..at + nc])
                .read_to_end(&mut block)
                .unwrap();
            let want = if i + 1 < nb || np == 0 { nu } else { np };
            assert_eq!(block.len(), want, "block {i}");
            out.extend(block);
            at += nc;
        }
        assert_eq!(at, b.len());
        out
    }

    #[test]
    fn stored_arrays_have_the_byte_count_then_the_bytes() {
        let e = Encoded::f64s(&[1.5, -2.0], 0).unwrap();
        assert!(!e.compressed);
        assert_eq!(u64_at(&e.bytes, 0), 16);
        assert_eq!(&e.bytes[8..16], &1.5f64.to_le_bytes());
        assert_eq!(&e.bytes[16..], &(-2.0f64).to_le_bytes());
    }

    #[test]
    fn compressed_arrays_decode_to_their_bytes_for_partial_full_and_empty_last_blocks() {
        for n in [0, 1, BLOCK - 1, BLOCK, BLOCK + 1, 3 * BLOCK] {
            let raw: Vec<u8> = (0..n).map(|i| (i * 7 % 251) as u8).collect();
            let e = Encoded::new(&raw, 1).unwrap();
            assert!(e.compressed);
            assert_eq!(u64_at(&e.bytes, 0), n.div_ceil(BLOCK), "n = {n}");
            assert_eq!(inflate(&e), raw, "n = {n}");
        }
    }

    #[test]
    fn encoding_does_not_depend_on_the_thread_count() {
        let raw: Vec<u8> = (0..5 * BLOCK + 17).map(|i| (i * i % 253) as u8).collect();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| Encoded::new(&raw, 6).unwrap());
        let four = rayon::ThreadPoolBuilder::new()
            .num_threads(4)
            .build()
            .unwrap()
            .install(|| Encoded::new(&raw, 6).unwrap());
        assert_eq!(one, four);
    }

    #[test]
    fn pvd_text() {
        let dir = std::env::temp_dir().join(format!("coarsefoam-pvd-{}", std::process::id()));
        let path = dir.join("a.pvd");
        write_pvd(&path, &[(0.0, "a_0.vtu".into()), (0.5, "a&b.vtu".into())]).unwrap();
        let s = std::fs::read_to_string(&path).unwrap();
        assert!(s.contains("<DataSet timestep=\"0\" group=\"\" part=\"0\" file=\"a_0.vtu\"/>"));
        assert!(s.contains("timestep=\"0.5\" group=\"\" part=\"0\" file=\"a&amp;b.vtu\"/>"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
