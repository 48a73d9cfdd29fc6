//! Decomposed cases (`decomposePar`'s `processorN/` directories): refused with the reason until
//! coarsefoam runs them in parallel, never run serially without a word.

use std::path::{Path, PathBuf};

use crate::foam::{FoamError, FoamResult};

/// True for a directory name `decomposePar` writes: `processorN`, or `processorsN` (collated format).
fn is_processor_name(name: &str) -> bool {
    ["processors", "processor"].iter().any(|p| {
        name.strip_prefix(p)
            .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
    })
}

/// The `processor*` directories of a case, sorted.
pub fn processor_dirs(case: &Path) -> FoamResult<Vec<PathBuf>> {
    let rd = std::fs::read_dir(case)
        .map_err(|e| FoamError::file(case, format!("cannot list the case directory: {e}")))?;
    let mut v: Vec<PathBuf> = rd
        .filter_map(Result::ok)
        .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
        .filter(|e| e.file_name().to_str().is_some_and(is_processor_name))
        .map(|e| e.path())
        .collect();
    v.sort();
    Ok(v)
}

/// The pieces of a decomposed case in the uncollated layout, `processor0`, `processor1`, ... in
/// order of N (empty when there are none). A gap in the numbering is an error naming the missing
/// piece.
pub fn numbered_processor_dirs(case: &Path) -> FoamResult<Vec<PathBuf>> {
    let mut numbered: Vec<(usize, PathBuf)> = processor_dirs(case)?
        .into_iter()
        .filter_map(|p| {
            let n = p
                .file_name()?
                .to_str()?
                .strip_prefix("processor")?
                .parse()
                .ok()?;
            Some((n, p))
        })
        .collect();
    numbered.sort_by_key(|(n, _)| *n);
    for (i, (n, _)) in numbered.iter().enumerate() {
        if *n != i {
            return Err(FoamError::file(
                &case.join(format!("processor{i}")),
                format!(
                    "decomposed case: processor{i} is missing (found processor{n}); the pieces \
                     must be numbered 0 to N-1 without gaps"
                ),
            ));
        }
    }
    Ok(numbered.into_iter().map(|(_, p)| p).collect())
}

/// Refuses a case that cannot be run serially as it is: a case with `processor*` directories (a
/// decomposed case: its parallel run would read those, a serial run would silently ignore them), or
/// a `processorN` directory itself (one piece of a decomposed case, without a `system/`).
pub fn refuse_decomposed(case: &Path) -> FoamResult<()> {
    let name = case
        .canonicalize()
        .ok()
        .and_then(|c| c.file_name().and_then(|n| n.to_str()).map(str::to_string));
    if let Some(name) = name.filter(|n| is_processor_name(n)) {
        let parent = case
            .canonicalize()
            .ok()
            .and_then(|c| c.parent().map(Path::to_path_buf));
        let of = parent
            .filter(|p| p.join("system").is_dir())
            .map(|p| format!(" of the decomposed case {}", p.display()))
            .unwrap_or_default();
        return Err(FoamError::file(
            case,
            format!(
                "'{name}' is a processor directory{of} (one piece written by decomposePar, with no system/): \
                 coarsefoam runs whole cases, serially, and decomposed cases are not run yet (parallel runs \
                 are not implemented); run the case itself after reconstructPar"
            ),
        ));
    }
    let procs = processor_dirs(case)?;
    if let (Some(first), Some(last)) = (procs.first(), procs.last()) {
        let show = |p: &PathBuf| {
            p.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        };
        return Err(FoamError::file(
            case,
            format!(
                "the case is decomposed ({} processor directories, {} ... {}): coarsefoam does not run \
                 decomposed cases yet (parallel runs are not implemented), and running it serially would \
                 ignore them; run reconstructPar and remove the processor* directories (or run a copy \
                 without them)",
                procs.len(),
                show(first),
                show(last)
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!(
            "coarsefoam-decomposed-{name}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("system")).unwrap();
        d
    }

    #[test]
    fn names_of_processor_directories() {
        assert!(is_processor_name("processor0"));
        assert!(is_processor_name("processor12"));
        assert!(is_processor_name("processors4"));
        assert!(!is_processor_name("processor"));
        assert!(!is_processor_name("processorX"));
        assert!(!is_processor_name("processor0.orig"));
    }

    #[test]
    fn a_decomposed_case_and_its_pieces_are_refused() {
        let case = scratch("case");
        refuse_decomposed(&case).unwrap();
        for p in ["processor0", "processor1"] {
            std::fs::create_dir_all(case.join(p).join("constant")).unwrap();
        }
        let e = refuse_decomposed(&case).unwrap_err();
        assert!(
            e.message.contains(
                "the case is decomposed (2 processor directories, processor0 ... processor1)"
            ),
            "{e}"
        );
        let e = refuse_decomposed(&case.join("processor0")).unwrap_err();
        assert!(
            e.message
                .contains("'processor0' is a processor directory of the decomposed case"),
            "{e}"
        );
        std::fs::remove_dir_all(&case).unwrap();
    }
}
