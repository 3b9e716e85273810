//! Output files that replace what was there only once they are complete.
//!
//! Every file a command writes goes first to a temporary name beside its
//! destination (`<stem>.tmp.<ext>`, so writers that choose a format by the
//! extension still see it) and is renamed over the destination only when
//! it, and every other file of the same set, has been written without
//! error. A rename within one folder is atomic, so a reader sees either the
//! old file or the complete new one. A set that is dropped before
//! [`Staged::commit`] (an error, an interrupt) removes its temporary files
//! and leaves every destination as it was.

use std::path::{Path, PathBuf};

/// The temporary name of `dest`: `<stem>.tmp.<ext>` (`<name>.tmp` without
/// an extension), in the same folder.
pub fn temporary_path(dest: &Path) -> PathBuf {
    let name = dest
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = match dest.extension() {
        Some(ext) => {
            let ext = ext.to_string_lossy();
            let stem = &name[..name.len() - ext.len() - 1];
            format!("{stem}.tmp.{ext}")
        }
        None => format!("{name}.tmp"),
    };
    dest.with_file_name(tmp)
}

/// A set of files written to temporary names and moved into place together.
#[derive(Debug, Default)]
pub struct Staged {
    /// (temporary, destination), in the order staged.
    files: Vec<(PathBuf, PathBuf)>,
}

impl Staged {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `dest` to the set; returns the temporary path to write its
    /// content to.
    pub fn stage(&mut self, dest: &Path) -> PathBuf {
        let tmp = temporary_path(dest);
        self.files.push((tmp.clone(), dest.to_path_buf()));
        tmp
    }

    /// Writes `bytes` as the content of `dest`.
    pub fn write(&mut self, dest: &Path, bytes: &[u8]) -> std::io::Result<()> {
        let tmp = self.stage(dest);
        std::fs::write(&tmp, bytes)
    }

    /// Moves every staged file over its destination, in the order staged.
    /// On an error the files not yet moved are removed and the error names
    /// the destination.
    pub fn commit(mut self) -> Result<(), (PathBuf, std::io::Error)> {
        let files = std::mem::take(&mut self.files);
        let mut rest = files.into_iter();
        while let Some((tmp, dest)) = rest.next() {
            if let Err(e) = std::fs::rename(&tmp, &dest) {
                let _ = std::fs::remove_file(&tmp);
                for (t, _) in rest {
                    let _ = std::fs::remove_file(&t);
                }
                return Err((dest, e));
            }
        }
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        for (tmp, _) in &self.files {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_keep_the_extension() {
        assert_eq!(
            temporary_path(Path::new("a/summary.parquet")),
            Path::new("a/summary.tmp.parquet")
        );
        assert_eq!(
            temporary_path(Path::new("a/r_o.x.png")),
            Path::new("a/r_o.x.tmp.png")
        );
        assert_eq!(temporary_path(Path::new("a/lock")), Path::new("a/lock.tmp"));
    }

    #[test]
    fn a_set_replaces_all_or_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.txt");
        let b = dir.path().join("b.txt");
        std::fs::write(&a, "old a").unwrap();
        std::fs::write(&b, "old b").unwrap();
        // dropped before commit: nothing changes, nothing is left behind
        {
            let mut s = Staged::new();
            s.write(&a, b"new a").unwrap();
            s.write(&b, b"new b").unwrap();
        }
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "old b");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
        // committed: both replaced
        let mut s = Staged::new();
        s.write(&a, b"new a").unwrap();
        s.write(&b, b"new b").unwrap();
        s.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "new b");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }
}
