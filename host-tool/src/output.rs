//! Writing output files without losing anything: an output is never one of
//! the inputs, never a device, a directory or a symlink, and is written whole
//! or not at all.

use std::fs::File;
use std::io;
use std::path::Path;

/// Refuses `path` as an output when it exists and is not a regular file, or
/// when it is the same file as one of `inputs`.
pub fn check(path: &Path, inputs: &[&Path]) -> Result<(), String> {
    let shown = path.display();
    let Ok(meta) = std::fs::symlink_metadata(path) else {
        return Ok(()); // a new file
    };
    if !meta.file_type().is_file() {
        return Err(format!(
            "{shown} exists and is not a regular file; refusing to replace it"
        ));
    }
    let same = |input: &&Path| match (path.canonicalize(), input.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if inputs.iter().any(same) {
        return Err(format!(
            "{shown} is also the input; refusing to overwrite it"
        ));
    }
    Ok(())
}

/// Opens a new file at `path` for a recording, after [`check`]: an existing
/// file is refused unless `force`.
pub fn create(path: &Path, inputs: &[&Path], force: bool) -> Result<File, String> {
    check(path, inputs)?;
    let mut options = std::fs::OpenOptions::new();
    options.write(true);
    if force {
        options.create(true).truncate(true);
    } else {
        options.create_new(true);
    }
    options.open(path).map_err(|e| match e.kind() {
        io::ErrorKind::AlreadyExists => format!(
            "{} exists; refusing to overwrite it (--force replaces it)",
            path.display()
        ),
        _ => format!("cannot create {}: {e}", path.display()),
    })
}

/// Writes `contents` to `path` whole or not at all, after [`check`]: into a
/// temporary file beside it, then renamed over it.
pub fn write_atomically(path: &Path, inputs: &[&Path], contents: &[u8]) -> Result<(), String> {
    check(path, inputs)?;
    let failed = |e: io::Error| format!("cannot write {}: {e}", path.display());
    let file_name = path.file_name().ok_or_else(|| {
        failed(io::Error::new(
            io::ErrorKind::InvalidInput,
            "the path has no file name",
        ))
    })?;
    let mut temporary_name = std::ffi::OsString::from(".");
    temporary_name.push(file_name);
    temporary_name.push(format!(".{}.tmp", std::process::id()));
    let temporary = path.with_file_name(temporary_name);
    let result =
        std::fs::write(&temporary, contents).and_then(|()| std::fs::rename(&temporary, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result.map_err(failed)
}
