//! Output files that appear only when they are complete, and the identity test that keeps a
//! tool from writing over its own input.
//!
//! [`AtomicFile`] writes into a temporary file beside the target and renames it onto the
//! target only on [`AtomicFile::commit`]: until then the target is untouched (an existing
//! file keeps its content), and if the work fails or panics the temporary file is removed, so
//! a failure leaves nothing behind and never truncates anything. The rename is atomic because
//! the temporary file is in the target's own directory (same file system).
//!
//! The temporary name and the final rename ([`create_beside`], [`replace`]) are shared with the
//! recorder's overwrite mode ([`super::output`]), which differs only in what it does with the
//! target: it replaces a symlink instead of writing through it, and keeps a failed recording's
//! temporary file for `mcap recover` instead of removing it.
//!
//! [`same_file`] compares device and inode numbers, not names: a hard link, a symlink or a
//! `..` detour to the input is the input.

use std::fs::{File, Metadata, OpenOptions};
use std::io;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// Device and inode of a file: what makes two paths the same file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FileIdentity {
    pub device: u64,
    pub inode: u64,
}

impl FileIdentity {
    /// The identity of the file `metadata` describes.
    pub fn of(metadata: &Metadata) -> Self {
        Self {
            device: metadata.dev(),
            inode: metadata.ino(),
        }
    }
}

/// The identity of the file at `path` (following symlinks), `None` if nothing is there.
pub fn identity(path: &Path) -> io::Result<Option<FileIdentity>> {
    match std::fs::metadata(path) {
        Ok(metadata) => Ok(Some(FileIdentity::of(&metadata))),
        Err(err) if err.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(err) => Err(err),
    }
}

/// Whether `path` names the file whose identity is `input` (a hard link, a symlink, the same
/// path spelled another way). A missing `path` is not the same file.
pub fn same_file(input: FileIdentity, path: &Path) -> io::Result<bool> {
    Ok(identity(path)? == Some(input))
}

/// A file written under a temporary name and moved onto its target when complete.
///
/// A target that exists and is not a regular file (`/dev/null`, `/dev/full`, a FIFO) is
/// written directly: a device cannot be replaced by a rename (and must not be), and has no
/// content to protect.
#[derive(Debug)]
pub struct AtomicFile {
    file: File,
    /// Where the content ends up (a symlink's target, so that the link stays a link).
    target: PathBuf,
    /// The temporary file, `None` when writing directly to a non-regular target.
    temp: Option<PathBuf>,
}

impl AtomicFile {
    /// Creates the temporary file beside `target`, with the permissions an existing target
    /// has (else the usual `0666 & !umask`).
    pub fn create(target: &Path) -> io::Result<Self> {
        let existing = match std::fs::metadata(target) {
            Ok(metadata) => Some(metadata),
            Err(err) if err.kind() == io::ErrorKind::NotFound => None,
            Err(err) => return Err(err),
        };
        if let Some(metadata) = &existing {
            if metadata.is_dir() {
                return Err(io::Error::new(
                    io::ErrorKind::IsADirectory,
                    "the output is a directory",
                ));
            }
            if !metadata.is_file() {
                let file = OpenOptions::new().write(true).open(target)?;
                return Ok(Self {
                    file,
                    target: target.to_path_buf(),
                    temp: None,
                });
            }
        }
        // Writing through a symlink replaces the file it points to, as `File::create` would.
        let target = match &existing {
            Some(_) => target.canonicalize()?,
            None => target.to_path_buf(),
        };
        let (file, temp) = create_beside(&target)?;
        if let Some(metadata) = &existing {
            std::fs::set_permissions(&temp, metadata.permissions())?;
        }
        Ok(Self {
            file,
            target,
            temp: Some(temp),
        })
    }

    /// The file to write into (seekable).
    pub fn file_mut(&mut self) -> &mut File {
        &mut self.file
    }

    /// Where the content will be once committed.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Makes the content durable (`fsync`) and moves it onto the target.
    pub fn commit(mut self) -> io::Result<()> {
        let Some(temp) = self.temp.take() else {
            return self.file.sync_all().or_else(ignore_unsupported);
        };
        let result = replace(&self.file, &temp, &self.target);
        if result.is_err() {
            let _ = std::fs::remove_file(&temp);
        }
        result
    }
}

pub use crate::new_file::create_beside;

/// Makes `file` (open on `temp`) durable and renames `temp` onto `target`, so that a crash at
/// any point leaves either the old `target` or the complete new one.
pub fn replace(file: &File, temp: &Path, target: &Path) -> io::Result<()> {
    file.sync_all()?;
    std::fs::rename(temp, target)
}

/// `fsync` of a device such as `/dev/null` may be refused; its content is not ours to keep.
fn ignore_unsupported(err: io::Error) -> io::Result<()> {
    if err.kind() == io::ErrorKind::InvalidInput || err.raw_os_error() == Some(libc::EINVAL) {
        Ok(())
    } else {
        Err(err)
    }
}

impl io::Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl Drop for AtomicFile {
    /// Not committed: the work failed, so the temporary file goes.
    fn drop(&mut self) {
        if let Some(temp) = self.temp.take() {
            let _ = std::fs::remove_file(temp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn the_target_keeps_its_old_content_until_the_commit() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.mcap");
        std::fs::write(&target, b"old").unwrap();
        let mut out = AtomicFile::create(&target).unwrap();
        out.file_mut().write_all(b"new content").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        out.commit().unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new content");
        assert_eq!(entries(dir.path()), ["out.mcap"]);
    }

    #[test]
    fn an_abandoned_file_leaves_nothing_behind() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.mcap");
        let mut out = AtomicFile::create(&target).unwrap();
        out.file_mut().write_all(b"half").unwrap();
        drop(out);
        assert!(entries(dir.path()).is_empty());
    }

    #[test]
    fn a_symlinked_target_is_written_through_and_stays_a_link() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.mcap");
        let link = dir.path().join("link.mcap");
        std::fs::write(&real, b"old").unwrap();
        std::os::unix::fs::symlink(&real, &link).unwrap();
        let mut out = AtomicFile::create(&link).unwrap();
        out.file_mut().write_all(b"new").unwrap();
        out.commit().unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
    }

    #[test]
    fn a_hard_link_is_the_same_file_and_a_copy_is_not() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a");
        let b = dir.path().join("b");
        let c = dir.path().join("c");
        std::fs::write(&a, b"x").unwrap();
        std::fs::hard_link(&a, &b).unwrap();
        std::fs::write(&c, b"x").unwrap();
        let id = identity(&a).unwrap().unwrap();
        assert!(same_file(id, &b).unwrap());
        assert!(same_file(id, &dir.path().join(".").join("a")).unwrap());
        assert!(!same_file(id, &c).unwrap());
        assert!(!same_file(id, &dir.path().join("missing")).unwrap());
    }

    #[test]
    fn a_device_is_written_directly_and_never_replaced() {
        let mut out = AtomicFile::create(Path::new("/dev/null")).unwrap();
        out.file_mut().write_all(b"discarded").unwrap();
        out.commit().unwrap();
        assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
    }
}
