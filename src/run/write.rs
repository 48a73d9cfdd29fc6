//! The run's time directories: what a write time writes (the rounded files, in the default mode
//! their exact copy for a restart, purgeWrite), the frozen start fields, `uniform/time`, and the
//! derived carrier fields MPPICFoam writes beside the flow's.

use std::path::{Path, PathBuf};

use crate::case::{Carrier, Control, TimeDir};
use crate::cloud::output::carrier_fields::{derived_scalar, write_cumulative_cont_err};
use crate::compat::Quirks;
use crate::foam::write::{Format, WriteOptions, write_file};
use crate::foam::{self, FoamResult, Item, Value};

/// The write times of a run: the time directories written so far and how they are written.
pub(super) struct Writer {
    root: PathBuf,
    /// controlDict's format, precision and compression.
    pub opts: WriteOptions,
    /// The default mode's exact copy below round-trip precision ([`crate::case::exact`]).
    exact: bool,
    purge: usize,
    names: Vec<String>,
    /// The directories written, in order.
    pub written: Vec<PathBuf>,
}

impl Writer {
    /// The writer of the case at `root` with `control`'s settings.
    pub fn new(root: &Path, control: &Control, quirks: &Quirks) -> Writer {
        let opts = control.write_options();
        Writer {
            root: root.to_path_buf(),
            exact: crate::case::exact::writes_copy(&opts, quirks),
            opts,
            purge: control.purge_write,
            names: Vec::new(),
            written: Vec::new(),
        }
    }

    /// Writes time directory `name`: `fill` writes its files into each view of it (the rounded
    /// directory, then the exact copy if there is one) with that view's options; then the
    /// directory is committed and the oldest one beyond purgeWrite removed.
    pub fn write(
        &mut self,
        name: &str,
        mut fill: impl FnMut(&TimeDir, &WriteOptions) -> FoamResult<()>,
    ) -> FoamResult<()> {
        let td = TimeDir::begin(&self.root, name)?;
        fill(&td, &self.opts)?;
        if self.exact {
            fill(
                &crate::case::exact::copy_dir(&td),
                &crate::case::exact::copy_options(&self.opts),
            )?;
            crate::case::exact::write_manifest(&td, name)?;
        }
        self.written.push(td.commit()?);
        self.names.push(name.to_string());
        if self.purge > 0 && self.names.len() > self.purge {
            let old = self.names.remove(0);
            let _ = std::fs::remove_dir_all(self.root.join(old));
        }
        Ok(())
    }
}

/// The start time's field files, parsed once: `(object name, file)`. While the carrier is frozen they
/// are written unchanged into every time directory.
pub(super) fn read_start_fields(start: &Path) -> FoamResult<Vec<(String, foam::FoamFile)>> {
    let Ok(rd) = std::fs::read_dir(start) else {
        return Ok(Vec::new());
    };
    let mut files: Vec<PathBuf> = rd
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|f| {
            let file_name = f
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let object = file_name
                .strip_suffix(".gz")
                .unwrap_or(&file_name)
                .to_string();
            Ok((object, foam::read_file(&f)?))
        })
        .collect()
}

/// Writes the frozen fields into a time directory with the header's location set to it.
pub(super) fn write_fields(
    fields: &mut [(String, foam::FoamFile)],
    td: &TimeDir,
    name: &str,
    opts: &WriteOptions,
) -> FoamResult<()> {
    for (object, ff) in fields.iter_mut() {
        if let Some(h) = ff.header.as_mut() {
            let loc = Value::Stream(vec![Item::Str(name.to_string())]);
            if let Some(e) = h.get_exact_mut("location") {
                e.value = loc;
            } else {
                h.entries.insert(
                    h.entries.len().saturating_sub(1),
                    foam::Entry {
                        key: foam::Key::Word("location".into()),
                        value: loc,
                        pos: Default::default(),
                    },
                );
            }
        }
        write_file(&td.path(object)?, ff, opts)?;
    }
    Ok(())
}

/// Writes `uniform/time` (v1912's time value, name, index and step) into a time directory.
pub(super) fn write_uniform_time(
    td: &TimeDir,
    name: &str,
    t: f64,
    index: u64,
    dt: f64,
) -> FoamResult<()> {
    let text = format!(
        "value {t:e};\nname \"{name}\";\nindex {index};\ndeltaT {dt:e};\ndeltaT0 {dt:e};\n"
    );
    let mut f = foam::FoamFile::new("dictionary", "time", Some(&format!("{name}/uniform")));
    f.body = foam::parse_str(&text, None)?.body;
    let opts = WriteOptions {
        format: Format::Ascii,
        precision: 0,
        compress: false,
    };
    write_file(&td.path("uniform/time")?, &f, &opts)?;
    Ok(())
}

/// The time value (s) and time index of a start directory, from its `uniform/time` when present
/// (`value`, `index`), else `(start, 0)`.
pub(super) fn read_uniform_time(start_dir: &Path, start: f64) -> FoamResult<(f64, u64)> {
    let path = start_dir.join("uniform/time");
    if !path.exists() {
        return Ok((start, 0));
    }
    let f = foam::read_file(&path)?;
    let value = f.body.scalar_or("value", start)?;
    let index = f.body.label_or("index", 0)?.max(0) as u64;
    // Only trust a value that names this directory (a hand-copied time directory may not).
    if (value - start).abs() > 1e-9 * start.abs().max(1e-300) {
        return Ok((start, 0));
    }
    Ok((value, index))
}

/// The solved carrier's fields of a time directory with a cloud: the flow's, then alpha_c, rho
/// and mu (the derived fields MPPICFoam writes) and the continuity-error sum.
pub(super) fn write_carrier(
    td: &TimeDir,
    name: &str,
    wopts: &WriteOptions,
    fv: &crate::field::FvMesh,
    f: &crate::flow::Flow,
    carrier: &Carrier,
    alpha_c: &[f64],
) -> FoamResult<()> {
    f.write(fv, td, name, wopts)?;
    let nc = fv.n_cells;
    let alpha_name = carrier.field("alpha");
    for (field, dims, cells) in [
        (&alpha_name, [0.0; 7], alpha_c),
        (
            &carrier.field("rho"),
            [1.0, -3.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            &vec![carrier.rho; nc][..],
        ),
        (
            &carrier.field("mu"),
            [1.0, -1.0, -1.0, 0.0, 0.0, 0.0, 0.0],
            &vec![carrier.rho * carrier.nu; nc][..],
        ),
    ] {
        derived_scalar(fv, field, dims, cells).write(fv, &td.path(field)?, name, wopts)?;
    }
    write_cumulative_cont_err(td, name, f.cumulative_cont_err)
}
