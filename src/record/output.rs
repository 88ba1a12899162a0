//! Where a recording may be written, and how its files are created without destroying
//! anything.
//!
//! `start_recording` is callable by any peer on the DDS domain, and the node may run as root,
//! so a path from the service is a path from a stranger: it is resolved inside
//! `record.directory` (default: the working directory), may not climb out of it with `..`, an
//! absolute path or a symlinked directory, unless `record.confine_service_paths` is off. Paths
//! the operator gives (`--record`, `record.path`) may point anywhere.
//!
//! Whoever asks, an existing file is never replaced by accident: files are created with
//! `O_CREAT | O_EXCL` (which also refuses a symlink, dangling or not, so a link is never
//! followed to its target). With `record.overwrite: true`, a recording is written to a new
//! temporary file beside the target and renamed over it only when finished, so the old file
//! stays whole until the new one is complete and a symlink at the target is replaced, not
//! followed.

use std::fs::{File, OpenOptions};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Component, Path, PathBuf};

use super::{atomic_file, RecordError};

/// Who asked for a recording path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Requester {
    /// The operator: the command line or the config file.
    Operator,
    /// A `start_recording` request from a peer on the domain.
    Service,
}

/// Why a requested path was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PathRefusal {
    /// A file (or symlink) is already there and `record.overwrite` is off.
    #[error("{path} already exists (set record.overwrite: true to replace it atomically)")]
    Exists {
        /// The path asked for.
        path: PathBuf,
    },
    /// A service path with a `..` component.
    #[error("{path}: `..` is not allowed in a start_recording path")]
    ParentComponent {
        /// The path asked for.
        path: PathBuf,
    },
    /// A service path that resolves outside `record.directory`.
    #[error(
        "{path} is outside the recording directory {directory} (record.directory; \
         record.confine_service_paths: false lifts this)"
    )]
    OutsideDirectory {
        /// The path asked for.
        path: PathBuf,
        /// The recording directory, resolved.
        directory: PathBuf,
    },
    /// The path names no file (empty, or ends in `/`).
    #[error("{path:?} names no file")]
    NoFileName {
        /// The path asked for.
        path: PathBuf,
    },
}

/// Resolves `requested` for `requester`: relative service paths are taken inside `directory`,
/// operator paths as given. Checks only; creates nothing.
pub fn resolve(
    requested: &Path,
    requester: Requester,
    directory: &Path,
    confine_service_paths: bool,
) -> Result<PathBuf, RecordError> {
    if requested.file_name().is_none() || requested.as_os_str().to_string_lossy().ends_with('/') {
        return Err(PathRefusal::NoFileName {
            path: requested.to_path_buf(),
        }
        .into());
    }
    if requester == Requester::Operator || !confine_service_paths {
        return Ok(requested.to_path_buf());
    }
    if requested.components().any(|c| c == Component::ParentDir) {
        return Err(PathRefusal::ParentComponent {
            path: requested.to_path_buf(),
        }
        .into());
    }
    let joined = directory.join(requested);
    let directory = directory
        .canonicalize()
        .map_err(|source| RecordError::Create {
            path: directory.to_path_buf(),
            source,
        })?;
    // The parent must exist and lie inside the directory once every symlink is resolved.
    let parent = joined.parent().unwrap_or(Path::new("."));
    let parent = parent
        .canonicalize()
        .map_err(|source| RecordError::Create {
            path: joined.clone(),
            source,
        })?;
    if !parent.starts_with(&directory) {
        return Err(PathRefusal::OutsideDirectory {
            path: requested.to_path_buf(),
            directory,
        }
        .into());
    }
    Ok(parent.join(joined.file_name().expect("checked above")))
}

/// Fails when a file or symlink is at `path` and `overwrite` is off: the check a caller can
/// make before starting (the creation itself refuses the same, race-free, with `O_EXCL`).
pub fn check_free(path: &Path, overwrite: bool) -> Result<(), PathRefusal> {
    if !overwrite && std::fs::symlink_metadata(path).is_ok() {
        return Err(PathRefusal::Exists {
            path: path.to_path_buf(),
        });
    }
    Ok(())
}

/// A recording file being written: to its final path, or to a temporary one renamed over it
/// by [`OutputFile::commit`].
#[derive(Debug)]
pub struct OutputFile {
    /// Where the recording will be when finished.
    pub path: PathBuf,
    /// Where it is being written meanwhile, when that differs (overwrite mode).
    pub temporary: Option<PathBuf>,
}

/// Creates `path` for writing, never opening an existing file or following a symlink.
fn create_new(path: &Path) -> Result<File, RecordError> {
    OpenOptions::new()
        .write(true)
        .create_new(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
        .open(path)
        .map_err(|source| {
            if source.kind() == std::io::ErrorKind::AlreadyExists {
                PathRefusal::Exists {
                    path: path.to_path_buf(),
                }
                .into()
            } else {
                RecordError::Create {
                    path: path.to_path_buf(),
                    source,
                }
            }
        })
}

/// Creates the file a recording at `path` is written to (see the module doc).
pub fn create(path: &Path, overwrite: bool) -> Result<(File, OutputFile), RecordError> {
    if !overwrite {
        let file = create_new(path)?;
        return Ok((
            file,
            OutputFile {
                path: path.to_path_buf(),
                temporary: None,
            },
        ));
    }
    let (file, temporary) =
        atomic_file::create_beside(path).map_err(|source| RecordError::Create {
            path: path.to_path_buf(),
            source,
        })?;
    Ok((
        file,
        OutputFile {
            path: path.to_path_buf(),
            temporary: Some(temporary),
        },
    ))
}

impl OutputFile {
    /// Puts the finished `file` at its path: in overwrite mode synced and renamed over it
    /// ([`atomic_file::replace`]); nothing otherwise.
    pub fn commit(&self, file: &File) -> std::io::Result<()> {
        match &self.temporary {
            Some(temporary) => atomic_file::replace(file, temporary, &self.path),
            None => Ok(()),
        }
    }

    /// The file being written now.
    pub fn writing(&self) -> &Path {
        self.temporary.as_deref().unwrap_or(&self.path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refusal(result: Result<impl std::fmt::Debug, RecordError>) -> PathRefusal {
        match result {
            Err(RecordError::PathRefused(refusal)) => refusal,
            other => panic!("expected a refusal, got {other:?}"),
        }
    }

    #[test]
    fn an_existing_file_is_never_opened_without_overwrite() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("old.mcap");
        std::fs::write(&path, b"precious").unwrap();
        assert!(matches!(
            refusal(create(&path, false)),
            PathRefusal::Exists { .. }
        ));
        assert_eq!(std::fs::read(&path).unwrap(), b"precious");
    }

    #[test]
    fn a_symlink_is_refused_not_followed_even_when_dangling() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("notes.txt");
        std::fs::write(&target, b"precious").unwrap();
        let link = dir.path().join("link.mcap");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        assert!(matches!(
            refusal(create(&link, false)),
            PathRefusal::Exists { .. }
        ));
        assert_eq!(std::fs::read(&target).unwrap(), b"precious");
        let dangling = dir.path().join("dangling.mcap");
        std::os::unix::fs::symlink(dir.path().join("nowhere"), &dangling).unwrap();
        assert!(matches!(
            refusal(create(&dangling, false)),
            PathRefusal::Exists { .. }
        ));
        assert!(!dir.path().join("nowhere").exists());
    }

    #[test]
    fn overwrite_replaces_the_file_only_when_committed_and_replaces_links_themselves() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("notes.txt");
        std::fs::write(&target, b"precious").unwrap();
        let link = dir.path().join("link.mcap");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let (mut file, output) = create(&link, true).unwrap();
        std::io::Write::write_all(&mut file, b"new recording").unwrap();
        assert_eq!(
            std::fs::read(&target).unwrap(),
            b"precious",
            "untouched until commit"
        );
        output.commit(&file).unwrap();
        assert_eq!(std::fs::read(&link).unwrap(), b"new recording");
        assert!(!std::fs::symlink_metadata(&link).unwrap().is_symlink());
        assert_eq!(
            std::fs::read(&target).unwrap(),
            b"precious",
            "never followed"
        );
    }

    #[test]
    fn service_paths_stay_inside_the_recording_directory() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("recordings");
        std::fs::create_dir(&root).unwrap();
        std::fs::create_dir(root.join("day1")).unwrap();
        let outside = dir.path().join("elsewhere");
        std::fs::create_dir(&outside).unwrap();
        std::os::unix::fs::symlink(&outside, root.join("escape")).unwrap();
        let service = |p: &str| resolve(Path::new(p), Requester::Service, &root, true);

        let inside = service("day1/run.mcap").unwrap();
        assert_eq!(inside, root.canonicalize().unwrap().join("day1/run.mcap"));
        assert!(matches!(
            refusal(service("../../etc/passwd.mcap")),
            PathRefusal::ParentComponent { .. }
        ));
        assert!(matches!(
            refusal(service("/tmp/x.mcap")),
            PathRefusal::OutsideDirectory { .. }
        ));
        assert!(matches!(
            refusal(service("escape/x.mcap")),
            PathRefusal::OutsideDirectory { .. }
        ));
        assert!(matches!(
            refusal(service("day1/")),
            PathRefusal::NoFileName { .. }
        ));
        // The operator may write anywhere, and so may the service when configured so.
        let anywhere = outside.join("x.mcap");
        assert_eq!(
            resolve(&anywhere, Requester::Operator, &root, true).unwrap(),
            anywhere
        );
        assert_eq!(
            resolve(&anywhere, Requester::Service, &root, false).unwrap(),
            anywhere
        );
    }
}
