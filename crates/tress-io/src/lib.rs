//! File I/O every tress crate shares: bounded reads that refuse what is not a regular file, and
//! one atomic write (temporary sibling, fsync of the file, rename, fsync of the directory) for a
//! single file or an all-or-nothing set of files, with stale temporaries of a killed run
//! recognized and removed by the next one.
//!
//! Why one place: six writers had six different guarantees (some never synced, none synced the
//! directory, so a rename could be lost on power failure), and every reader used
//! `fs::read_to_string`, which reads `/dev/zero` forever.

use std::fmt;
use std::fs::File;
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Size limits of the files tress reads, in bytes. A file above its limit is refused before it
/// is read; the limits are far above anything real and far below the machine's memory.
pub mod limits {
    /// A material graph (the largest shipped one is ~10 KB; 10,000 nodes are ~3 MB).
    pub const GRAPH_BYTES: u64 = 64 << 20;
    /// A scene file (camera, lights, head).
    pub const SCENE_BYTES: u64 = 16 << 20;
    /// A parameter file of `tress eval` (`--afc`, `--physical`).
    pub const PARAMS_BYTES: u64 = 16 << 20;
    /// The `DIRS.csv` of `tress eval` (about 10 million rows).
    pub const CSV_BYTES: u64 = 1 << 30;
    /// A `.hair` file (about 100 million points with radii and colors).
    pub const HAIR_BYTES: u64 = 4 << 30;
    /// A texture image file (the decoded size has its own limit, checked from the header).
    pub const IMAGE_BYTES: u64 = 1 << 30;
    /// An EXR band read back by `tress merge`.
    pub const EXR_BYTES: u64 = 8 << 30;
    /// Small editor files (settings, recovery state).
    pub const EDITOR_BYTES: u64 = 64 << 20;
}

/// Why a file could not be read.
#[derive(Debug)]
pub enum ReadError {
    /// The file system refused (cannot open, not found, permission, I/O error).
    Io(io::Error),
    /// The path names a directory, device, FIFO or socket (the kind is named).
    NotRegular(&'static str),
    /// The file is larger than the limit (size or at least the size, limit, both bytes).
    TooLarge {
        /// The file's size in bytes (or the bytes read before giving up).
        size_bytes: u64,
        /// The limit in bytes.
        limit_bytes: u64,
    },
    /// The file is not UTF-8 text (the byte offset of the first bad byte).
    NotUtf8(usize),
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReadError::Io(e) => write!(f, "cannot read: {e}"),
            ReadError::NotRegular(kind) => {
                write!(f, "cannot read: a {kind}, not a regular file")
            }
            ReadError::TooLarge {
                size_bytes,
                limit_bytes,
            } => write!(
                f,
                "cannot read: {} is over the limit of {} for this kind of file",
                human_bytes(*size_bytes),
                human_bytes(*limit_bytes)
            ),
            ReadError::NotUtf8(at) => write!(f, "not UTF-8 text (bad byte at offset {at})"),
        }
    }
}

impl std::error::Error for ReadError {}

/// A byte count for messages in binary units, as `--max-memory` takes them: `512 B`,
/// `3.2 MiB`, `26.8 GiB`.
pub fn human_bytes(bytes: u64) -> String {
    let b = bytes as f64;
    const K: f64 = 1024.0;
    if b < K {
        format!("{bytes} B")
    } else if b < K * K {
        format!("{:.1} KiB", b / K)
    } else if b < K * K * K {
        format!("{:.1} MiB", b / (K * K))
    } else {
        format!("{:.1} GiB", b / (K * K * K))
    }
}

fn kind_of(ft: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_char_device() {
            return "character device";
        }
        if ft.is_block_device() {
            return "block device";
        }
        if ft.is_fifo() {
            return "FIFO";
        }
        if ft.is_socket() {
            return "socket";
        }
    }
    if ft.is_dir() {
        "directory"
    } else {
        "special file"
    }
}

/// Reads a whole regular file of at most `limit_bytes`. Refuses directories, devices
/// (`/dev/zero`), FIFOs and sockets before reading, and a file over the limit by its size; a file
/// growing while read is cut off at the limit and refused, so memory stays bounded.
pub fn read_bounded(path: &Path, limit_bytes: u64) -> Result<Vec<u8>, ReadError> {
    // The type is checked on the path first, so opening a FIFO does not block.
    let meta = std::fs::metadata(path).map_err(ReadError::Io)?;
    if !meta.file_type().is_file() {
        return Err(ReadError::NotRegular(kind_of(&meta.file_type())));
    }
    let file = File::open(path).map_err(ReadError::Io)?;
    // Checked again on the open file: the path may have been replaced in between.
    let meta = file.metadata().map_err(ReadError::Io)?;
    if !meta.file_type().is_file() {
        return Err(ReadError::NotRegular(kind_of(&meta.file_type())));
    }
    if meta.len() > limit_bytes {
        return Err(ReadError::TooLarge {
            size_bytes: meta.len(),
            limit_bytes,
        });
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(limit_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(ReadError::Io)?;
    if bytes.len() as u64 > limit_bytes {
        return Err(ReadError::TooLarge {
            size_bytes: bytes.len() as u64,
            limit_bytes,
        });
    }
    Ok(bytes)
}

/// [`read_bounded`] for UTF-8 text.
pub fn read_text_bounded(path: &Path, limit_bytes: u64) -> Result<String, ReadError> {
    let bytes = read_bounded(path, limit_bytes)?;
    String::from_utf8(bytes).map_err(|e| ReadError::NotUtf8(e.utf8_error().valid_up_to()))
}

/// Refuses a path that is not a regular file (without reading it); for readers that take a
/// path themselves (image decoders).
pub fn check_regular(path: &Path, limit_bytes: u64) -> Result<u64, ReadError> {
    let meta = std::fs::metadata(path).map_err(ReadError::Io)?;
    if !meta.file_type().is_file() {
        return Err(ReadError::NotRegular(kind_of(&meta.file_type())));
    }
    if meta.len() > limit_bytes {
        return Err(ReadError::TooLarge {
            size_bytes: meta.len(),
            limit_bytes,
        });
    }
    Ok(meta.len())
}

/// Whether two paths name the same existing file (same device and inode on Unix; the same
/// canonical path elsewhere). Used to refuse an output that is one of the inputs.
pub fn same_file(a: &Path, b: &Path) -> bool {
    let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) else {
        return false;
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        ma.dev() == mb.dev() && ma.ino() == mb.ino()
    }
    #[cfg(not(unix))]
    {
        let _ = (ma, mb);
        match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
            (Ok(x), Ok(y)) => x == y,
            _ => false,
        }
    }
}

/// The marker in every temporary file name: `.<name>.tress-tmp-<pid>-<n>`.
const TMP_MARK: &str = ".tress-tmp-";

static COUNTER: AtomicU64 = AtomicU64::new(0);

fn dir_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn file_name_of(path: &Path) -> io::Result<String> {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| {
            io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("{}: not a file path", path.display()),
            )
        })
}

/// Whether process `pid` is alive. On Linux from /proc; elsewhere unknown (`None`).
fn pid_alive(pid: u32) -> Option<bool> {
    let proc_root = Path::new("/proc/self");
    if proc_root.exists() {
        Some(Path::new(&format!("/proc/{pid}")).exists())
    } else {
        None
    }
}

/// How old a temporary file must be to count as stale where process liveness is unknown.
const STALE_AGE: std::time::Duration = std::time::Duration::from_secs(24 * 3600);

/// Removes the temporary files a killed run left beside `path` (`.<name>.tress-tmp-<pid>-<n>`
/// whose process is gone, or, where that cannot be told, older than a day). Returns how many
/// were removed. Called by every atomic write, so the next run cleans up.
pub fn remove_stale_temps(path: &Path) -> usize {
    let Ok(name) = file_name_of(path) else {
        return 0;
    };
    let prefix = format!(".{name}{TMP_MARK}");
    let Ok(entries) = std::fs::read_dir(dir_of(path)) else {
        return 0;
    };
    let me = std::process::id();
    let mut removed = 0;
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some(rest) = file_name.to_str().and_then(|n| n.strip_prefix(&prefix)) else {
            continue;
        };
        let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if pid == me {
            continue;
        }
        let stale = match pid_alive(pid) {
            Some(alive) => !alive,
            None => entry
                .metadata()
                .and_then(|m| m.modified())
                .ok()
                .and_then(|t| t.elapsed().ok())
                .is_some_and(|age| age > STALE_AGE),
        };
        if stale && std::fs::remove_file(entry.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// The temporary sibling a write of `path` goes to first.
fn temp_path(path: &Path) -> io::Result<PathBuf> {
    let name = file_name_of(path)?;
    Ok(dir_of(path).join(format!(
        ".{name}{TMP_MARK}{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    )))
}

/// Flushes a directory's entries (the rename) to disk. Not possible on every platform.
fn sync_dir(dir: &Path) -> io::Result<()> {
    #[cfg(unix)]
    {
        File::open(dir)?.sync_all()
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        Ok(())
    }
}

/// Writes a file atomically: `write` fills a temporary sibling, which is flushed to disk
/// (fsync), renamed over `path`, and the directory is synced, so `path` holds either its old
/// content or all of the new, even after a crash or power loss. The temporary file is removed
/// on any failure, and stale ones of killed runs are removed first.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> io::Result<()> {
    let mut set = AtomicSet::new();
    set.add_with(path, write)?;
    set.commit()
}

/// [`write_atomic_with`] for bytes already in memory.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Several files written all-or-nothing (an image and its AOVs): each is written and synced to
/// its temporary sibling; only when every one is on disk are they renamed into place. If any
/// write fails (a full disk part-way), every temporary file is removed and no target changes.
/// Dropping a set without [`AtomicSet::commit`] removes its temporary files too.
#[derive(Default)]
pub struct AtomicSet {
    /// (temporary, target) pairs written so far.
    staged: Vec<(PathBuf, PathBuf)>,
}

impl AtomicSet {
    /// An empty set.
    pub fn new() -> Self {
        AtomicSet::default()
    }

    /// Writes one member to its temporary file now; on failure every member is discarded.
    pub fn add_with(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    ) -> io::Result<()> {
        // A target the rename could not replace fails now, before anything is renamed.
        if std::fs::metadata(path).is_ok_and(|m| m.is_dir()) {
            self.discard();
            return Err(io::Error::other(format!(
                "{} is a directory",
                path.display()
            )));
        }
        remove_stale_temps(path);
        let tmp = temp_path(path)?;
        let result = (|| {
            let file = File::create(&tmp)?;
            let mut w = io::BufWriter::new(file);
            write(&mut w)?;
            let file = w.into_inner().map_err(|e| e.into_error())?;
            file.sync_all()
        })();
        match result {
            Ok(()) => {
                self.staged.push((tmp, path.to_path_buf()));
                Ok(())
            }
            Err(e) => {
                let _ = std::fs::remove_file(&tmp);
                self.discard();
                Err(e)
            }
        }
    }

    /// [`AtomicSet::add_with`] for bytes in memory.
    pub fn add(&mut self, path: &Path, bytes: &[u8]) -> io::Result<()> {
        self.add_with(path, |w| w.write_all(bytes))
    }

    /// Removes every temporary file; no target is touched.
    fn discard(&mut self) {
        for (tmp, _) in self.staged.drain(..) {
            let _ = std::fs::remove_file(tmp);
        }
    }

    /// Renames every member into place, then syncs their directories. The data is already on
    /// disk, so only a rename can fail here (it needs no space); the members not yet renamed
    /// are then removed and the error returned.
    pub fn commit(mut self) -> io::Result<()> {
        let mut dirs: Vec<PathBuf> = Vec::new();
        let staged = std::mem::take(&mut self.staged);
        let mut iter = staged.into_iter();
        while let Some((tmp, target)) = iter.next() {
            if let Err(e) = std::fs::rename(&tmp, &target) {
                let _ = std::fs::remove_file(&tmp);
                for (rest, _) in iter {
                    let _ = std::fs::remove_file(rest);
                }
                return Err(e);
            }
            let d = dir_of(&target);
            if !dirs.contains(&d) {
                dirs.push(d);
            }
        }
        for d in dirs {
            sync_dir(&d)?;
        }
        Ok(())
    }
}

impl Drop for AtomicSet {
    fn drop(&mut self) {
        self.discard();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("tress-io-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn names(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn bounded_read_refuses_devices_directories_and_large_files() {
        let d = scratch("read");
        #[cfg(unix)]
        {
            let e = read_bounded(Path::new("/dev/zero"), 1 << 20).unwrap_err();
            assert!(e.to_string().contains("character device"), "{e}");
        }
        let e = read_bounded(&d, 1 << 20).unwrap_err();
        assert!(e.to_string().contains("directory"), "{e}");
        let f = d.join("f.txt");
        std::fs::write(&f, vec![b'a'; 1001]).unwrap();
        let e = read_bounded(&f, 1000).unwrap_err();
        assert!(
            matches!(
                e,
                ReadError::TooLarge {
                    size_bytes: 1001,
                    limit_bytes: 1000
                }
            ),
            "{e}"
        );
        assert_eq!(read_bounded(&f, 1001).unwrap().len(), 1001);
        std::fs::write(&f, [b'o', b'k', 0xff]).unwrap();
        assert!(matches!(
            read_text_bounded(&f, 10),
            Err(ReadError::NotUtf8(2))
        ));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let d = scratch("write");
        let p = d.join("out.json");
        write_atomic(&p, b"first").unwrap();
        write_atomic(&p, b"second").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"second");
        assert_eq!(names(&d), ["out.json"]);
        // A failing writer leaves the old content and no temporary file.
        let e = write_atomic_with(&p, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("disk full"))
        })
        .unwrap_err();
        assert_eq!(e.to_string(), "disk full");
        assert_eq!(std::fs::read(&p).unwrap(), b"second");
        assert_eq!(names(&d), ["out.json"]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_set_is_all_or_nothing() {
        let d = scratch("set");
        let (a, b, c) = (d.join("a.png"), d.join("b.png"), d.join("c.png"));
        std::fs::write(&a, b"old a").unwrap();
        let mut set = AtomicSet::new();
        set.add(&a, b"new a").unwrap();
        set.add(&b, b"new b").unwrap();
        // The third member fails part-way (as on a full disk): nothing is written.
        let e = set.add_with(&c, |w| {
            w.write_all(b"partial")?;
            Err(io::Error::other("No space left on device"))
        });
        assert!(e.is_err());
        drop(set);
        assert_eq!(names(&d), ["a.png"]);
        assert_eq!(std::fs::read(&a).unwrap(), b"old a");
        let mut set = AtomicSet::new();
        for p in [&a, &b, &c] {
            set.add(p, p.file_name().unwrap().as_encoded_bytes())
                .unwrap();
        }
        set.commit().unwrap();
        assert_eq!(names(&d), ["a.png", "b.png", "c.png"]);
        assert_eq!(std::fs::read(&c).unwrap(), b"c.png");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn stale_temporaries_of_dead_processes_are_removed() {
        let d = scratch("stale");
        let p = d.join("g.json");
        // A process id that cannot be alive (above Linux's pid_max of 2^22).
        let dead = d.join(format!(".g.json{TMP_MARK}99999999-0"));
        let mine = d.join(format!(".g.json{TMP_MARK}{}-77", std::process::id()));
        let other = d.join(".other.json.tress-tmp-99999999-0");
        for f in [&dead, &mine, &other] {
            std::fs::write(f, b"x").unwrap();
        }
        if pid_alive(1).is_some() {
            assert_eq!(remove_stale_temps(&p), 1);
            assert!(!dead.exists());
        }
        assert!(mine.exists() && other.exists());
        write_atomic(&p, b"{}").unwrap();
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn same_file_sees_through_different_spellings() {
        let d = scratch("same");
        let f = d.join("x.json");
        std::fs::write(&f, b"{}").unwrap();
        let other = d.join(".").join("x.json");
        assert!(same_file(&f, &other));
        assert!(!same_file(&f, &d.join("missing.json")));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn bytes_are_printed_for_people() {
        assert_eq!(human_bytes(512), "512 B");
        assert_eq!(human_bytes(28_800_000_000), "26.8 GiB");
        assert_eq!(human_bytes(3 << 19), "1.5 MiB");
    }
}
