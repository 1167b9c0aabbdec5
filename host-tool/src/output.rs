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
use std::sync::{Mutex, MutexGuard};

/// The temporary files and folders being written now. A temporary is
/// created, moved into place and removed only under this lock, and the
/// signal handler holds it until the process has exited
/// ([`remove_temporaries_and_exit`]): after its sweep, nothing is created
/// or committed any more.
static IN_PROGRESS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn in_progress() -> MutexGuard<'static, Vec<PathBuf>> {
    IN_PROGRESS
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Removes the file or folder at `path`, if there is one.
fn remove_path(path: &Path) {
    if std::fs::remove_file(path).is_err() {
        let _ = std::fs::remove_dir_all(path);
    }
}

/// A temporary file or folder beside an output, listed from its creation
/// until it is committed (moved into place); dropped uncommitted (an error,
/// a panic), it is removed.
struct Temporary {
    path: PathBuf,
}

impl Temporary {
    /// Creates the empty file at `path` (replacing one) and lists it.
    fn file(path: PathBuf) -> io::Result<(Self, File)> {
        let mut list = in_progress();
        let file = File::create(&path)?;
        list.push(path.clone());
        Ok((Self { path }, file))
    }

    /// Creates the empty folder at `path` (replacing one) and lists it.
    fn folder(path: PathBuf) -> io::Result<Self> {
        let mut list = in_progress();
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir(&path)?;
        list.push(path.clone());
        Ok(Self { path })
    }

    /// Moves it in place of `target`. A folder already there is swapped
    /// out first and removed once the new one is in, or put back if that
    /// fails; all of it under the lock, so that a signal meanwhile finds
    /// either the old output or the new one.
    fn commit(self, target: &Path) -> io::Result<()> {
        let mut list = in_progress();
        let old = self.path.with_extension("old");
        let swapped = target.is_dir() && std::fs::rename(target, &old).is_ok();
        let moved = std::fs::rename(&self.path, target);
        match &moved {
            Ok(()) if swapped => {
                let _ = std::fs::remove_dir_all(&old);
            }
            Err(_) if swapped => {
                let _ = std::fs::rename(&old, target);
            }
            _ => {}
        }
        if moved.is_ok() {
            list.retain(|path| path != &self.path);
        }
        drop(list);
        // Dropped: removed if it is still here (the move failed).
        drop(self);
        moved
    }
}

impl Drop for Temporary {
    fn drop(&mut self) {
        let mut list = in_progress();
        if list.contains(&self.path) {
            remove_path(&self.path);
            list.retain(|path| path != &self.path);
        }
    }
}

/// Removes every temporary file and folder still being written, then runs
/// `end` (which should end the process) and exits with `code` if it
/// returns: what a signal does (`interrupt`), so that an interrupted
/// export, replay or plot leaves nothing behind. A folder is renamed
/// before it is removed, so that files the main thread still writes into
/// it by path fail instead of appearing in a new one.
pub fn remove_temporaries_and_exit(end: impl FnOnce(), code: i32) -> ! {
    let list = in_progress();
    for (i, path) in list.iter().enumerate() {
        let gone = path.with_extension(format!("gone{i}"));
        match std::fs::rename(path, &gone) {
            Ok(()) => remove_path(&gone),
            Err(_) => remove_path(path),
        }
    }
    // The lock stays held: nothing is created or committed any more.
    let _held = list;
    end();
    std::process::exit(code)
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
/// [`check_new`] when not `replace`): `write` fills a temporary file at the
/// path it is given (beside `path`, ending in `extension` if one is given,
/// for writers that choose the format by it, and that open it themselves),
/// which then is renamed over `path`; on an error, or a signal meanwhile,
/// the temporary file goes.
pub fn write_through<T>(
    path: &Path,
    inputs: &[&Path],
    replace: bool,
    extension: Option<&str>,
    write: impl FnOnce(&Path) -> Result<T, String>,
) -> Result<T, String> {
    write_whole_with(path, inputs, replace, extension, |temporary, _| {
        write(temporary)
    })
}

/// [`write_through`] for a writer of the open file.
pub fn write_whole<T>(
    path: &Path,
    inputs: &[&Path],
    replace: bool,
    write: impl FnOnce(File) -> Result<T, String>,
) -> Result<T, String> {
    write_whole_with(path, inputs, replace, None, |_, file| write(file))
}

/// What [`write_through`] and [`write_whole`] share.
fn write_whole_with<T>(
    path: &Path,
    inputs: &[&Path],
    replace: bool,
    extension: Option<&str>,
    write: impl FnOnce(&Path, File) -> Result<T, String>,
) -> Result<T, String> {
    check_new(path, inputs, replace)?;
    let cannot = |e: io::Error| format!("cannot write {}: {e}", path.display());
    let (temporary, file) = Temporary::file(temporary_beside(path, extension)?).map_err(cannot)?;
    let value = write(&temporary.path, file)?;
    temporary.commit(path).map_err(cannot)?;
    Ok(value)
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
    let temporary = Temporary::folder(temporary_beside(path, None)?)
        .map_err(|e| format!("cannot create {shown}: {e}"))?;
    let value = write(&temporary.path)?;
    temporary
        .commit(path)
        .map_err(|e| format!("cannot write {shown}: {e}"))?;
    Ok(value)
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

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("host-tool-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        let _ = std::fs::remove_file(&path);
        let _ = std::fs::remove_dir_all(&path);
        path
    }

    fn listed(path: &Path) -> bool {
        in_progress().iter().any(|p| p == path)
    }

    /// Hidden entries beside `out` whose names start with `prefix`.
    fn hidden_beside(out: &Path, prefix: &str) -> usize {
        std::fs::read_dir(out.parent().unwrap())
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .starts_with(prefix)
            })
            .count()
    }

    #[test]
    fn a_temporary_is_listed_while_written_and_gone_after_an_error_or_a_panic() {
        let out = scratch("plot.png");
        let mut seen = PathBuf::new();
        let result = write_through(&out, &[], false, Some("png"), |temporary| {
            assert!(temporary.to_string_lossy().ends_with(".tmp.png"));
            assert!(temporary.is_file() && listed(temporary));
            seen = temporary.to_path_buf();
            Err::<(), _>("the plot failed".to_string())
        });
        assert!(result.is_err());
        assert!(!out.exists() && !seen.exists() && !listed(&seen));
        let panicked = std::panic::catch_unwind(|| {
            write_whole(&out, &[], false, |_| -> Result<(), String> {
                panic!("a bug")
            })
        });
        assert!(panicked.is_err());
        assert_eq!(
            hidden_beside(&out, ".plot"),
            0,
            "a panic leaves no temporary file"
        );
        write_atomically(&out, &[], b"a plot").unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), b"a plot");
    }

    #[test]
    fn a_folder_replaces_the_old_one_whole() {
        let out = scratch("export");
        write_folder(&out, &[], false, |folder| {
            std::fs::write(folder.join("a.csv"), "1").map_err(|e| e.to_string())
        })
        .unwrap();
        let result = write_folder(&out, &[], true, |folder| {
            std::fs::write(folder.join("b.csv"), "2").map_err(|e| e.to_string())?;
            Err::<(), _>("failed halfway".to_string())
        });
        assert!(result.is_err());
        assert!(out.join("a.csv").exists(), "the old export is kept");
        write_folder(&out, &[], true, |folder| {
            std::fs::write(folder.join("b.csv"), "2").map_err(|e| e.to_string())
        })
        .unwrap();
        assert!(out.join("b.csv").exists() && !out.join("a.csv").exists());
        assert_eq!(hidden_beside(&out, ".export"), 0);
    }
}
