//! Time-directory names exactly as OpenFOAM makes them, listing a case's times, and writing a time
//! directory atomically: it appears complete or not at all.

use std::path::{Path, PathBuf};

use crate::foam::{FoamError, FoamResult, write::fmt_scalar};

/// `timeFormat` of controlDict.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TimeFormat {
    /// C++ default float format (`%g`): `0.1`, `1e-05`, `100`.
    #[default]
    General,
    /// Fixed-point with `timePrecision` decimals.
    Fixed,
    /// Scientific with `timePrecision` decimals: `1.000000e-01`.
    Scientific,
}

/// The name OpenFOAM gives the time directory of time `t`.
pub fn time_name(t: f64, format: TimeFormat, precision: usize) -> String {
    // OpenFOAM snaps times within round-off of zero to 0 (Time::timeName).
    let t = if t.abs() < 1e-15 { 0.0 } else { t };
    match format {
        TimeFormat::General => {
            let mut s = String::new();
            fmt_scalar(t, precision.max(1), &mut s);
            if s == "-0" { "0".into() } else { s }
        }
        TimeFormat::Fixed => format!("{t:.precision$}"),
        TimeFormat::Scientific => {
            let s = format!("{t:.precision$e}");
            let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
            let e: i32 = e.parse().unwrap_or(0);
            format!("{m}e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs())
        }
    }
}

/// The time directories of a case, sorted by time: `(time, directory name)`. `constant` and hidden
/// directories are not times.
pub fn list_times(case: &Path) -> FoamResult<Vec<(f64, String)>> {
    let rd = std::fs::read_dir(case)
        .map_err(|e| FoamError::file(case, format!("cannot list the case directory: {e}")))?;
    let mut v: Vec<(f64, String)> = rd
        .filter_map(Result::ok)
        .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') {
                return None;
            }
            let t: f64 = name.parse().ok()?;
            t.is_finite().then_some((t, name))
        })
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(v)
}

/// A time directory being written: files go into a hidden sibling that is renamed into place by
/// [`TimeDir::commit`]. Dropped without commit, it removes the partial directory.
pub struct TimeDir {
    tmp: PathBuf,
    dest: PathBuf,
    done: bool,
    /// A view of a sub-directory of another `TimeDir` ([`TimeDir::nested`]): never committed.
    nested: bool,
}

impl TimeDir {
    /// Starts writing `case/name`.
    pub fn begin(case: &Path, name: &str) -> FoamResult<TimeDir> {
        let dest = case.join(name);
        let tmp = case.join(format!(".{name}.partial"));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(|e| {
                FoamError::file(&tmp, format!("cannot remove stale directory: {e}"))
            })?;
        }
        std::fs::create_dir_all(&tmp)
            .map_err(|e| FoamError::file(&tmp, format!("cannot create directory: {e}")))?;
        Ok(TimeDir {
            tmp,
            dest,
            done: false,
            nested: false,
        })
    }

    /// A view that writes into sub-directory `rel` of this directory (the same writers can fill
    /// it); it is committed with this directory, and committing or dropping the view does nothing.
    pub fn nested(&self, rel: &str) -> TimeDir {
        TimeDir {
            tmp: self.tmp.join(rel),
            dest: self.dest.join(rel),
            done: true,
            nested: true,
        }
    }

    /// Where to write `rel` (e.g. `U`, `uniform/time`, `lagrangian/kinematicCloud/U`) inside the
    /// directory; parent folders are created.
    pub fn path(&self, rel: &str) -> FoamResult<PathBuf> {
        let p = self.tmp.join(rel);
        if let Some(dir) = p.parent() {
            std::fs::create_dir_all(dir)
                .map_err(|e| FoamError::file(dir, format!("cannot create directory: {e}")))?;
        }
        Ok(p)
    }

    /// The final directory.
    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// Flushes every file of the finished directory to disk, then moves the directory into place
    /// (replacing an older one of the same name). The flushes run concurrently so the file system can
    /// commit them together (one journal commit instead of one per file).
    pub fn commit(mut self) -> FoamResult<PathBuf> {
        if self.nested {
            return Err(FoamError::file(
                &self.dest,
                "a nested time-directory view is committed with its parent",
            ));
        }
        let mut files = Vec::new();
        let mut stack = vec![self.tmp.clone()];
        while let Some(d) = stack.pop() {
            let rd = std::fs::read_dir(&d)
                .map_err(|e| FoamError::file(&d, format!("cannot list directory: {e}")))?;
            for e in rd.flatten() {
                match e.file_type() {
                    Ok(t) if t.is_dir() => stack.push(e.path()),
                    Ok(t) if t.is_file() => files.push(e.path()),
                    _ => {}
                }
            }
        }
        // I/O-bound: one short-lived thread per file (at most 32 at a time), independent of the
        // compute thread count.
        for chunk in files.chunks(32) {
            std::thread::scope(|s| {
                let handles: Vec<_> = chunk
                    .iter()
                    .map(|f| s.spawn(move || std::fs::File::open(f).and_then(|h| h.sync_all())))
                    .collect();
                for (h, f) in handles.into_iter().zip(chunk) {
                    match h.join() {
                        Ok(Ok(())) => {}
                        Ok(Err(e)) => {
                            return Err(FoamError::file(f, format!("cannot flush to disk: {e}")));
                        }
                        Err(_) => return Err(FoamError::file(f, "flushing to disk failed")),
                    }
                }
                Ok(())
            })?;
        }
        let err = |p: &Path, e: std::io::Error| FoamError::file(p, format!("cannot rename: {e}"));
        if self.dest.exists() {
            let old = self.tmp.with_extension("old");
            let _ = std::fs::remove_dir_all(&old);
            std::fs::rename(&self.dest, &old).map_err(|e| err(&self.dest, e))?;
            std::fs::rename(&self.tmp, &self.dest).map_err(|e| err(&self.tmp, e))?;
            let _ = std::fs::remove_dir_all(&old);
        } else {
            std::fs::rename(&self.tmp, &self.dest).map_err(|e| err(&self.tmp, e))?;
        }
        self.done = true;
        Ok(self.dest.clone())
    }
}

impl Drop for TimeDir {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_like_openfoam() {
        let g = |t| time_name(t, TimeFormat::General, 6);
        assert_eq!(g(0.0), "0");
        assert_eq!(g(0.1), "0.1");
        assert_eq!(g(0.1 + 0.2), "0.3");
        assert_eq!(g(1e-5), "1e-05");
        assert_eq!(g(100.0), "100");
        assert_eq!(g(0.0001), "0.0001");
        assert_eq!(g(1234567.0), "1.23457e+06");
        assert_eq!(g(3.0 * 0.1), "0.3");
        assert_eq!(time_name(0.1, TimeFormat::Fixed, 3), "0.100");
        assert_eq!(time_name(0.1, TimeFormat::Scientific, 2), "1.00e-01");
    }

    #[test]
    fn time_dir_is_atomic() {
        let case = std::env::temp_dir().join(format!("cf-timedir-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&case);
        std::fs::create_dir_all(&case).unwrap();
        {
            let td = TimeDir::begin(&case, "0.5").unwrap();
            std::fs::write(td.path("U").unwrap(), "x").unwrap();
            assert!(!case.join("0.5").exists());
            // dropped without commit: nothing appears
        }
        assert!(!case.join("0.5").exists());
        assert!(list_times(&case).unwrap().is_empty());
        let td = TimeDir::begin(&case, "0.5").unwrap();
        std::fs::write(td.path("uniform/time").unwrap(), "y").unwrap();
        td.commit().unwrap();
        assert!(case.join("0.5/uniform/time").exists());
        assert_eq!(list_times(&case).unwrap(), vec![(0.5, "0.5".to_string())]);
        let _ = std::fs::remove_dir_all(&case);
    }
}
