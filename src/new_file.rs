//! Output files that must never replace anything: written under a temporary name in their
//! target's directory and linked into place only when complete. Linking (not renaming) fails
//! if the target exists, so a file that was there before, or appeared meanwhile, is left as it
//! was; a file dropped before [`NewFile::link`] leaves nothing behind. The WFDB record
//! ([`crate::wfdb::writer`]) and the EDF+ file ([`crate::edf::writer`]) are written this way;
//! outputs that may replace their target go through [`crate::record::atomic_file`].

use std::fs::{File, OpenOptions};
use std::io::{self, Seek, SeekFrom, Write};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Distinguishes the temporary files of one process.
static NEXT_TEMP: AtomicU64 = AtomicU64::new(0);

/// One new file, under a temporary name until [`NewFile::link`].
pub struct NewFile {
    file: io::BufWriter<File>,
    temp: PathBuf,
    target: PathBuf,
}

impl NewFile {
    /// Creates the temporary file beside `target` ([`create_beside`]). Does not look at
    /// `target` itself.
    pub fn create(target: PathBuf) -> io::Result<NewFile> {
        let (file, temp) = create_beside(&target)?;
        Ok(NewFile {
            file: io::BufWriter::new(file),
            temp,
            target,
        })
    }

    /// Where the file goes.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Appends `bytes`.
    pub fn write(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.file.write_all(bytes)
    }

    /// Writes `bytes` at `offset` from the start (a header completed at the end), then goes
    /// back to the end.
    pub fn write_at(&mut self, offset: u64, bytes: &[u8]) -> io::Result<()> {
        self.file.flush()?;
        let file = self.file.get_mut();
        file.seek(SeekFrom::Start(offset))?;
        file.write_all(bytes)?;
        file.seek(SeekFrom::End(0))?;
        Ok(())
    }

    /// Makes the content durable and links it at its target. A target that exists is an
    /// `AlreadyExists` error and is left untouched; the temporary file goes either way.
    pub fn link(mut self) -> io::Result<PathBuf> {
        self.file.flush()?;
        self.file.get_ref().sync_all()?;
        std::fs::hard_link(&self.temp, &self.target)?;
        Ok(self.target.clone())
    }
}

/// Creates a new file beside `target` under a name no other file has
/// (`.NAME.PID.N.partial`), in `target`'s own directory so that renaming it onto `target` is
/// atomic. Never opens an existing file or follows a symlink (`O_EXCL | O_NOFOLLOW`).
pub fn create_beside(target: &Path) -> io::Result<(File, PathBuf)> {
    let dir = match target.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = target
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "the output has no name"))?
        .to_string_lossy()
        .into_owned();
    loop {
        let n = NEXT_TEMP.fetch_add(1, Ordering::Relaxed);
        let temp = dir.join(format!(".{name}.{}.{n}.partial", std::process::id()));
        let opened = OpenOptions::new()
            .write(true)
            .create_new(true)
            .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
            .open(&temp);
        match opened {
            Ok(file) => return Ok((file, temp)),
            // Left by an earlier run of a process with the same id, or taken meanwhile.
            Err(err) if err.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(err) => return Err(err),
        }
    }
}

impl Drop for NewFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.temp);
    }
}

/// Whether anything (a file, a directory, a dangling symlink) is at `path`.
pub fn occupied(path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_linked_file_holds_what_was_written_and_an_existing_target_is_kept() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.bin");
        let mut f = NewFile::create(target.clone()).unwrap();
        f.write(b"hello world").unwrap();
        f.write_at(0, b"HELLO").unwrap();
        f.write(b"!").unwrap();
        assert_eq!(f.link().unwrap(), target);
        assert_eq!(std::fs::read(&target).unwrap(), b"HELLO world!");

        let mut g = NewFile::create(target.clone()).unwrap();
        g.write(b"other").unwrap();
        let err = g.link().unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read(&target).unwrap(), b"HELLO world!");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "no temporary file is left");
    }

    #[test]
    fn a_file_dropped_before_linking_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let mut f = NewFile::create(dir.path().join("x")).unwrap();
        f.write(b"partial").unwrap();
        drop(f);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        assert!(!occupied(&dir.path().join("x")));
    }
}
