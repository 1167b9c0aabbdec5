//! Writing output files without losing anything: an output is never one of
//! the inputs (by path or by hard link), never a device, a directory or a
//! symlink; a recording, written as it comes so that a killed recorder
//! leaves its chunks, never replaces a file without `--force`; every other
//! output is written whole or not at all, through a hidden temporary file
//! or folder beside it, which a signal that ends the process removes too
//! ([`remove_temporaries`]).

use std::fs::File;
use std::io;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The temporary files and folders being written now.
static IN_PROGRESS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// A temporary file or folder, listed in [`IN_PROGRESS`] while it exists
/// here (removed, or renamed into place, before this is dropped).
struct Temporary(PathBuf);

impl Temporary {
    fn new(path: PathBuf) -> Self {
        IN_PROGRESS
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .push(path.clone());
        Self(path)
    }
}

impl Drop for Temporary {
    fn drop(&mut self) {
        let mut in_progress = IN_PROGRESS
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        in_progress.retain(|path| path != &self.0);
    }
}

/// Removes every temporary file and folder still being written: what a
/// signal that ends the process calls (`interrupt`), so that an
/// interrupted export, replay or plot leaves nothing behind.
pub fn remove_temporaries() {
    let in_progress = IN_PROGRESS
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    for path in in_progress.iter() {
        if std::fs::remove_file(path).is_err() {
            let _ = std::fs::remove_dir_all(path);
        }
    }
}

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
    let same = |input: &&Path| {
        std::fs::metadata(input).is_ok_and(|i| i.dev() == meta.dev() && i.ino() == meta.ino())
    };
    if inputs.iter().any(same) {
        return Err(format!(
            "{shown} is also the input; refusing to overwrite it"
        ));
    }
    Ok(())
}

/// [`check`], and an existing file refused unless `force`.
pub fn check_new(path: &Path, inputs: &[&Path], force: bool) -> Result<(), String> {
    check(path, inputs)?;
    if !force && std::fs::symlink_metadata(path).is_ok() {
        return Err(format!(
            "{} exists; refusing to overwrite it (--force replaces it)",
            path.display()
        ));
    }
    Ok(())
}

/// Opens `path` for a recording, written in place as it comes, after
/// [`check_new`].
pub fn create(path: &Path, inputs: &[&Path], force: bool) -> Result<File, String> {
    check_new(path, inputs, force)?;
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

/// A temporary path beside `path`, hidden, named after it and this
/// process, ending in `.tmp` and then `extension` if one is given.
fn temporary_beside(path: &Path, extension: Option<&str>) -> Result<PathBuf, String> {
    let file_name = path
        .file_name()
        .ok_or_else(|| format!("cannot write {}: the path has no file name", path.display()))?;
    let mut temporary_name = std::ffi::OsString::from(".");
    temporary_name.push(file_name);
    temporary_name.push(format!(".{}.tmp", std::process::id()));
    if let Some(extension) = extension {
        temporary_name.push(format!(".{extension}"));
    }
    Ok(path.with_file_name(temporary_name))
}

/// Writes the file `path` whole or not at all, after [`check`] (and
/// [`check_new`] when not `replace`): `write` makes a temporary file at the
/// path it is given (beside `path`, ending in `extension` if one is given,
/// for writers that choose the format by it), which then is renamed over
/// `path`; on an error, or a signal meanwhile, the temporary file goes.
pub fn write_through<T>(
    path: &Path,
    inputs: &[&Path],
    replace: bool,
    extension: Option<&str>,
    write: impl FnOnce(&Path) -> Result<T, String>,
) -> Result<T, String> {
    check_new(path, inputs, replace)?;
    let temporary = Temporary::new(temporary_beside(path, extension)?);
    let result = write(&temporary.0).and_then(|value| {
        std::fs::rename(&temporary.0, path)
            .map(|()| value)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary.0);
    }
    result
}

/// [`write_through`] for a writer of an open file.
pub fn write_whole<T>(
    path: &Path,
    inputs: &[&Path],
    replace: bool,
    write: impl FnOnce(File) -> Result<T, String>,
) -> Result<T, String> {
    write_through(path, inputs, replace, None, |temporary| {
        File::create(temporary)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))
            .and_then(write)
    })
}

/// Writes `contents` to `path` whole or not at all ([`write_whole`]),
/// replacing an earlier one.
pub fn write_atomically(path: &Path, inputs: &[&Path], contents: &[u8]) -> Result<(), String> {
    write_whole(path, inputs, true, |mut file| {
        io::Write::write_all(&mut file, contents)
            .and_then(|()| file.sync_all())
            .map_err(|e| format!("cannot write {}: {e}", path.display()))
    })
}

/// Writes a new folder at `path` whole or not at all: `write` fills a
/// temporary folder beside it, which then takes its place. An existing one
/// is replaced only when `replace`, only once the new one is complete, and
/// only if it holds nothing but CSV files and none of `inputs`.
pub fn write_folder<T>(
    path: &Path,
    inputs: &[&Path],
    replace: bool,
    write: impl FnOnce(&Path) -> Result<T, String>,
) -> Result<T, String> {
    let shown = path.display();
    match std::fs::symlink_metadata(path) {
        Ok(meta) if !meta.file_type().is_dir() => {
            return Err(format!(
                "{shown} exists and is not a folder; refusing to replace it"
            ))
        }
        Ok(_) if !replace => {
            return Err(format!(
                "{shown} exists; refusing to overwrite it (--force replaces it)"
            ))
        }
        Ok(_) => refuse_unless_an_export(path, inputs)?,
        _ => {}
    }
    let temporary = Temporary::new(temporary_beside(path, None)?);
    let temporary = &temporary.0;
    let _ = std::fs::remove_dir_all(temporary);
    std::fs::create_dir(temporary).map_err(|e| format!("cannot create {shown}: {e}"))?;
    let result = write(temporary).and_then(|value| {
        let old = temporary.with_extension("old");
        let had_one = std::fs::rename(path, &old).is_ok();
        match std::fs::rename(temporary, path) {
            Ok(()) => {
                if had_one {
                    let _ = std::fs::remove_dir_all(&old);
                }
                Ok(value)
            }
            Err(e) => {
                if had_one {
                    let _ = std::fs::rename(&old, path);
                }
                Err(format!("cannot write {shown}: {e}"))
            }
        }
    });
    if result.is_err() {
        let _ = std::fs::remove_dir_all(temporary);
    }
    result
}

/// Refuses to replace the folder `path` unless it holds only CSV files
/// (an earlier export) and none of `inputs`.
fn refuse_unless_an_export(path: &Path, inputs: &[&Path]) -> Result<(), String> {
    let shown = path.display();
    let folder = path.canonicalize().map_err(|e| format!("{shown}: {e}"))?;
    if inputs
        .iter()
        .filter_map(|input| input.canonicalize().ok())
        .any(|input| input.starts_with(&folder))
    {
        return Err(format!("{shown} holds the input; refusing to replace it"));
    }
    for entry in std::fs::read_dir(path).map_err(|e| format!("{shown}: {e}"))? {
        let entry = entry.map_err(|e| format!("{shown}: {e}"))?;
        let is_csv = entry.file_type().is_ok_and(|t| t.is_file())
            && entry.path().extension().is_some_and(|e| e == "csv");
        if !is_csv {
            return Err(format!(
                "{shown} holds {}, not only an earlier export's CSV files; refusing to replace it",
                entry.file_name().to_string_lossy()
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_temporary_file_is_listed_while_written_and_removed_on_a_signal() {
        let dir = std::env::temp_dir().join(format!("host-tool-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("plot.png");
        let _ = std::fs::remove_file(&out);
        let result = write_through(&out, &[], false, Some("png"), |temporary| {
            assert!(temporary.to_string_lossy().ends_with(".tmp.png"));
            std::fs::write(temporary, b"half a plot").unwrap();
            // What the signal handler does, mid-write.
            remove_temporaries();
            assert!(!temporary.exists());
            Err::<(), _>("interrupted".to_string())
        });
        assert!(result.is_err());
        assert!(!out.exists());
        // Finished, it is no longer listed: a later signal leaves it alone.
        write_atomically(&out, &[], b"a plot").unwrap();
        remove_temporaries();
        assert_eq!(std::fs::read(&out).unwrap(), b"a plot");
        let hidden = std::fs::read_dir(&dir)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .starts_with('.')
            })
            .count();
        assert_eq!(hidden, 0);
    }
}
