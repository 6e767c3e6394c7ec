//! Where esosmc writes: output folders and output files that never hold a
//! user's own files.
//!
//! The rules, checked before any work:
//!
//! * esosmc replaces only what it wrote. Every folder it writes holds a
//!   manifest, [`MANIFEST`], listing each file it wrote there with the file's
//!   size, modification time and inode. An output folder ([`StagedDir`]) is
//!   replaced only when it is new, empty, or holds nothing but the unchanged
//!   files of its manifest; an output file ([`StagedFiles`]) only when it is
//!   new or is listed, unchanged, in its folder's manifest. Anything else
//!   (a user's `notes.txt`, a file edited since, a symbolic link, the current
//!   folder, `..`, `/`) is refused with [`OutputError::Refused`] (exit 2).
//! * Replacement is atomic. Files are written into a staging folder (or a
//!   staging file) beside the target, with an unpredictable name created
//!   exclusively (never through a symbolic link) and short enough for the
//!   file-name limit. A folder is swapped in with one `renameat2(…,
//!   RENAME_EXCHANGE)` on Linux, so at every instant the target is the
//!   complete old or the complete new folder; a file is renamed over its
//!   target. (Where the exchange is not supported the old folder is renamed
//!   aside first: a moment without the target, never a mix.)
//! * Concurrent writers to one target: each stages on its own; the first to
//!   commit wins whole, and the others fail cleanly
//!   ([`OutputError::Changed`]), because a commit first checks, under a lock
//!   on the parent folder, that the target is as it was when the run began.
//! * Staging left behind by a killed run is removed by the next esosmc that
//!   writes in the same folder: a staging entry is locked by the process that
//!   owns it, so one whose lock is free belongs to a process that is gone.

use serde::{Deserialize, Serialize};
use std::ffi::{OsStr, OsString};
use std::fmt;
use std::fs::{File, OpenOptions};
use std::io::Write as _;
use std::path::{Component, Path, PathBuf};

/// The manifest file of a folder esosmc wrote in.
pub const MANIFEST: &str = ".esosmc-manifest";
/// A file inside a staging folder while it is being written.
const STAGING_MARKER: &str = ".esosmc-staging";
/// What staging names carry between the target's name and the random part.
const STAGING_TAG: &str = ".esosmc-";
/// The longest part of a target's name kept in a staging name (bytes), so
/// that `.{name}.esosmc-{16 hex}` fits the usual 255-byte limit.
const STAGING_NAME_KEEP: usize = 200;
/// How many names a staging entry tries before giving up.
const STAGING_ATTEMPTS: usize = 16;
/// At most this many offending names are listed in a refusal.
const LISTED: usize = 5;

/// Why an output could not be written.
#[derive(Debug)]
pub enum OutputError {
    /// The target is not esosmc's to replace, or cannot be: refused before
    /// any work (exit 2).
    Refused {
        /// The target as given.
        target: PathBuf,
        /// Why, and what to do.
        reason: String,
    },
    /// The target changed while the run was working (another esosmc wrote
    /// it, or someone added files): it is left as it is and this run's
    /// outputs are discarded (exit 1).
    Changed {
        /// The target as given.
        target: PathBuf,
        /// What changed.
        reason: String,
    },
    /// A file-system operation failed (exit 1).
    Io {
        /// The path it failed on.
        path: PathBuf,
        /// What was being done.
        action: &'static str,
        /// The system's error.
        source: std::io::Error,
    },
}

impl OutputError {
    /// The exit code: 2 for a refusal before any work, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            OutputError::Refused { .. } => 2,
            OutputError::Changed { .. } | OutputError::Io { .. } => 1,
        }
    }

    fn refused(target: &Path, reason: impl Into<String>) -> Self {
        OutputError::Refused {
            target: target.to_path_buf(),
            reason: reason.into(),
        }
    }

    /// A refusal found at commit, when the target was accepted before: the
    /// target changed meanwhile ([`OutputError::Changed`]); other errors as
    /// they are.
    fn changed(e: OutputError) -> Self {
        match e {
            OutputError::Refused { target, reason } => OutputError::Changed { target, reason },
            e => e,
        }
    }

    pub(crate) fn io<'p>(
        path: &'p Path,
        action: &'static str,
    ) -> impl FnOnce(std::io::Error) -> Self + 'p {
        move |source| OutputError::Io {
            path: path.to_path_buf(),
            action,
            source,
        }
    }
}

impl fmt::Display for OutputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OutputError::Refused { target, reason } => {
                write!(f, "{}: refused: {reason}", target.display())
            }
            OutputError::Changed { target, reason } => write!(
                f,
                "{}: {reason}; it is left as it is and this run's outputs are discarded",
                target.display()
            ),
            OutputError::Io {
                path,
                action,
                source,
            } => write!(f, "{}: cannot {action}: {source}", path.display()),
        }
    }
}

impl std::error::Error for OutputError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            OutputError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// What identifies a file's content as the one esosmc wrote: its size,
/// modification time and inode (an edit in place changes the first two, an
/// editor's save-and-rename the third).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Fingerprint {
    /// Size in bytes.
    pub len: u64,
    /// Modification time, nanoseconds since the Unix epoch.
    pub modified_ns: i128,
    /// Inode number (0 where the platform has none).
    pub inode: u64,
}

impl Fingerprint {
    fn of(meta: &std::fs::Metadata) -> Self {
        let modified_ns = meta
            .modified()
            .ok()
            .and_then(|t| match t.duration_since(std::time::UNIX_EPOCH) {
                Ok(d) => i128::try_from(d.as_nanos()).ok(),
                Err(e) => i128::try_from(e.duration().as_nanos()).ok().map(|n| -n),
            })
            .unwrap_or(0);
        #[cfg(unix)]
        let inode = std::os::unix::fs::MetadataExt::ino(meta);
        #[cfg(not(unix))]
        let inode = 0;
        Fingerprint {
            len: meta.len(),
            modified_ns,
            inode,
        }
    }
}

/// One file esosmc wrote, in a [`Manifest`].
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ManifestEntry {
    /// Path relative to the manifest's folder, `/`-separated.
    pub path: String,
    /// The file as esosmc left it.
    pub fingerprint: Fingerprint,
    /// Written as an output file of its own ([`StagedFiles`], a sweep's CSV
    /// or figure) rather than as part of an output folder: a command that
    /// replaces the folder as a whole does not take it with it.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub single: bool,
}

/// Why a folder's manifest cannot be read: the folder is then refused.
#[derive(Debug, thiserror::Error)]
pub enum ManifestError {
    /// The file exists but cannot be read.
    #[error("cannot read {}: {source}", path.display())]
    Unreadable {
        /// The manifest's path.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// Something other than a regular file holds the manifest's name.
    #[error("{} is not a regular file", path.display())]
    NotAFile {
        /// The manifest's path.
        path: PathBuf,
    },
    /// The file is not a manifest esosmc wrote.
    #[error("{} is not an esosmc manifest: {source}", path.display())]
    Malformed {
        /// The manifest's path.
        path: PathBuf,
        /// The parser's error.
        source: serde_json::Error,
    },
}

/// The files esosmc wrote in one folder ([`MANIFEST`]). A name may appear
/// twice while a file is being replaced (its old and its new fingerprint), so
/// that a kill at any instant leaves a file the manifest accepts.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Manifest {
    /// What wrote it.
    pub written_by: String,
    /// The files.
    pub files: Vec<ManifestEntry>,
}

impl Manifest {
    fn new(files: Vec<ManifestEntry>) -> Self {
        Manifest {
            written_by: format!("esosmc {}", env!("CARGO_PKG_VERSION")),
            files,
        }
    }

    /// Reads `folder`'s manifest: `Ok(None)` when there is none.
    fn read(folder: &Path) -> Result<Option<Self>, ManifestError> {
        let path = folder.join(MANIFEST);
        let unreadable = |source| ManifestError::Unreadable {
            path: path.clone(),
            source,
        };
        match std::fs::symlink_metadata(&path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(unreadable(e)),
            Ok(m) if !m.is_file() => return Err(ManifestError::NotAFile { path }),
            Ok(_) => {}
        }
        let text = std::fs::read_to_string(&path).map_err(unreadable)?;
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|source| ManifestError::Malformed { path, source })
    }

    /// Whether `path` (relative) is listed with `fp`.
    fn accepts(&self, path: &str, fp: Fingerprint) -> bool {
        self.files
            .iter()
            .any(|e| e.path == path && e.fingerprint == fp)
    }

    /// Writes the manifest into `folder` atomically (a staging file renamed
    /// over it).
    fn write_atomically(&self, folder: &Path) -> Result<(), OutputError> {
        let target = folder.join(MANIFEST);
        let (tmp, mut file) = create_staging_file(folder, MANIFEST)?;
        let text = serde_json::to_string_pretty(self).unwrap_or_default();
        let written = file
            .write_all(format!("{text}\n").as_bytes())
            .map_err(OutputError::io(&tmp, "write the manifest"))
            .and_then(|()| {
                std::fs::rename(&tmp, &target).map_err(OutputError::io(&target, "write"))
            });
        if written.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        written
    }
}

/// A random 64-bit number from the standard library's per-process random
/// hash keys, the time and a counter: unpredictable enough that a staging
/// name cannot be planted in advance (creation is exclusive regardless).
fn random_u64() -> u64 {
    use std::hash::{BuildHasher, Hasher};
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u64(COUNTER.fetch_add(1, Ordering::Relaxed));
    h.write_u32(std::process::id());
    if let Ok(d) = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH) {
        h.write_u128(d.as_nanos());
    }
    h.finish()
}

/// `.{name, cut to fit}.esosmc-{16 hex digits}`, then `.{extension}` when
/// the name has a short one (image writers choose the format by it).
fn staging_name(base: &OsStr) -> OsString {
    let text = base.to_string_lossy();
    let mut cut = text.len().min(STAGING_NAME_KEEP);
    while !text.is_char_boundary(cut) {
        cut -= 1;
    }
    let ext = Path::new(base)
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .filter(|e| e.len() <= 8 && e.bytes().all(|b| b.is_ascii_alphanumeric()))
        .map_or(String::new(), |e| format!(".{e}"));
    OsString::from(format!(
        ".{}{STAGING_TAG}{:016x}{ext}",
        &text[..cut],
        random_u64()
    ))
}

/// Whether `name` has the shape of a staging name.
fn is_staging_name(name: &OsStr) -> bool {
    let Some(name) = name.to_str() else {
        return false;
    };
    let Some(rest) = name.strip_prefix('.') else {
        return false;
    };
    let Some(at) = rest.rfind(STAGING_TAG) else {
        return false;
    };
    let tail = &rest[at + STAGING_TAG.len()..];
    let (hex, ext) = tail.split_at(tail.len().min(16));
    hex.len() == 16
        && hex.bytes().all(|b| b.is_ascii_hexdigit())
        && (ext.is_empty()
            || ext
                .strip_prefix('.')
                .is_some_and(|e| !e.is_empty() && e.bytes().all(|b| b.is_ascii_alphanumeric())))
}

/// Creates a staging file for `base` in `folder`, exclusively, and locks it
/// for this process's lifetime.
fn create_staging_file(folder: &Path, base: &str) -> Result<(PathBuf, File), OutputError> {
    let open = |path: &Path| {
        OpenOptions::new()
            .read(true)
            .write(true)
            .create_new(true)
            .open(path)
    };
    let fail = |path: &Path, e| OutputError::io(path, "create a staging file")(e);
    let (path, file) = create_staging_entry(
        folder,
        OsStr::new(base),
        "create a staging file",
        open,
        fail,
    )?;
    // A lock nobody else takes: its being free tells a later clean-up that
    // this process is gone. The caller keeps this handle until the file is
    // renamed or removed.
    let _ = file.try_lock();
    Ok((path, file))
}

/// Creates an entry with `create` under a fresh staging name for `base` in
/// `folder`: a name already taken is another try, up to [`STAGING_ATTEMPTS`];
/// any other error is `fail(path, error)`, and finding no free name an error
/// to `action`.
fn create_staging_entry<T>(
    folder: &Path,
    base: &OsStr,
    action: &'static str,
    mut create: impl FnMut(&Path) -> std::io::Result<T>,
    fail: impl Fn(&Path, std::io::Error) -> OutputError,
) -> Result<(PathBuf, T), OutputError> {
    let mut last = None;
    for _ in 0..STAGING_ATTEMPTS {
        let path = folder.join(staging_name(base));
        match create(&path) {
            Ok(v) => return Ok((path, v)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(fail(&path, e)),
        }
    }
    Err(OutputError::io(folder, action)(
        last.unwrap_or_else(|| std::io::Error::other("no free name")),
    ))
}

/// A lock on a folder (`flock` of the folder itself), held while esosmc
/// checks and swaps entries in it; released when dropped.
struct FolderLock {
    _held: File,
}

impl FolderLock {
    fn take(folder: &Path) -> Result<Self, OutputError> {
        let f = File::open(folder).map_err(OutputError::io(folder, "open the folder"))?;
        match f.lock() {
            // A file system without locks: the checks at commit still hold,
            // only check-then-swap is no longer one step.
            Err(e) if e.kind() == std::io::ErrorKind::Unsupported => {}
            r => r.map_err(OutputError::io(folder, "lock the folder"))?,
        }
        Ok(FolderLock { _held: f })
    }
}

/// Removes the staging entries of killed esosmc runs from `folder`: entries
/// with a staging name, not a symbolic link, whose lock is free, and (a
/// folder) empty or holding the staging marker or a manifest.
fn clean_stale_staging(folder: &Path) {
    let Ok(entries) = std::fs::read_dir(folder) else {
        return;
    };
    for entry in entries.flatten() {
        if !is_staging_name(&entry.file_name()) {
            continue;
        }
        let path = entry.path();
        let Ok(meta) = std::fs::symlink_metadata(&path) else {
            continue;
        };
        let Ok(handle) = File::open(&path) else {
            continue;
        };
        if handle.try_lock().is_err() {
            continue; // a live esosmc owns it
        }
        if meta.is_dir() {
            // An empty one is a run killed between creating the folder and
            // marking it.
            let empty = std::fs::read_dir(&path).is_ok_and(|mut d| d.next().is_none());
            if empty || path.join(STAGING_MARKER).is_file() || path.join(MANIFEST).is_file() {
                let _ = std::fs::remove_dir_all(&path);
            }
        } else if meta.is_file() {
            let _ = std::fs::remove_file(&path);
        }
    }
}

/// `target` split into its existing or creatable parent folder and a name
/// that is a plain file name (not `.`, `..`, a root or a prefix).
fn split_target(target: &Path) -> Result<(PathBuf, OsString), OutputError> {
    let plain = || {
        OutputError::refused(
            target,
            "an output must be named by a plain file or folder name \
             (not `.`, `..` or `/`): esosmc writes its outputs as a whole, \
             so give it a name of their own, e.g. `results/case1`",
        )
    };
    // `Path::components` drops a trailing `.`; look at the text too.
    let text = target.as_os_str().to_string_lossy();
    if text.is_empty() || text.ends_with("/.") || text == "." {
        return Err(plain());
    }
    let Some(Component::Normal(base)) = target.components().next_back() else {
        return Err(plain());
    };
    if base == MANIFEST || is_staging_name(base) {
        return Err(OutputError::refused(
            target,
            format!(
                "names a file esosmc keeps for itself ({MANIFEST}, or a staging name \
                 `.NAME.esosmc-<16 hex digits>`): choose another name"
            ),
        ));
    }
    let parent = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((parent, base.to_os_string()))
}

/// Creates `parent` (and its ancestors) when missing, after checking that
/// the nearest existing ancestor is a folder; returns it canonical.
fn prepare_parent(target: &Path, parent: &Path) -> Result<PathBuf, OutputError> {
    if let Some(file) = parent
        .ancestors()
        .find(|a| !a.as_os_str().is_empty() && a.exists() && !a.is_dir())
    {
        return Err(OutputError::refused(
            target,
            format!("{} is a file, not a folder", file.display()),
        ));
    }
    std::fs::create_dir_all(parent).map_err(|e| {
        OutputError::refused(
            target,
            format!("cannot create the folder {}: {e}", parent.display()),
        )
    })?;
    std::fs::canonicalize(parent).map_err(|e| {
        OutputError::refused(target, format!("cannot resolve {}: {e}", parent.display()))
    })
}

/// What an output target was when a run began, to check at commit that no
/// one else has written it since.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Seen {
    /// Nothing there.
    Absent,
    /// A folder (its inode) holding only these esosmc files.
    Folder(u64, Listing),
    /// A file esosmc wrote.
    File(Fingerprint),
}

/// Files by relative, `/`-separated path, with their fingerprints.
type Listing = Vec<(String, Fingerprint)>;

/// Every file under `dir` with its fingerprint, and every entry that is
/// neither a file nor a folder (a symbolic link, …).
fn walk(dir: &Path) -> std::io::Result<(Listing, Vec<String>)> {
    let mut files = Vec::new();
    let mut others = Vec::new();
    let mut stack = vec![(dir.to_path_buf(), String::new())];
    while let Some((path, rel)) = stack.pop() {
        let mut entries: Vec<_> = std::fs::read_dir(&path)?.collect::<Result<_, _>>()?;
        entries.sort_by_key(|e| e.file_name());
        for e in entries {
            let name = e.file_name().to_string_lossy().into_owned();
            let rel = if rel.is_empty() {
                name
            } else {
                format!("{rel}/{name}")
            };
            let meta = std::fs::symlink_metadata(e.path())?;
            if meta.is_dir() {
                stack.push((e.path(), rel));
            } else if meta.is_file() {
                files.push((rel, Fingerprint::of(&meta)));
            } else {
                others.push(rel);
            }
        }
    }
    files.sort();
    Ok((files, others))
}

fn listed(names: &[String]) -> String {
    let mut s = names
        .iter()
        .take(LISTED)
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > LISTED {
        s += &format!(" and {} more", names.len() - LISTED);
    }
    s
}

/// The metadata of the entry at `path` itself (not following a link), or
/// `None` when there is none; an entry that cannot be inspected refuses
/// `target`.
fn entry_metadata(target: &Path, path: &Path) -> Result<Option<std::fs::Metadata>, OutputError> {
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(OutputError::refused(target, format!("cannot inspect: {e}"))),
        Ok(m) => Ok(Some(m)),
    }
}

/// The state of an output folder target, or why esosmc may not replace it.
fn inspect_folder(target: &Path, path: &Path) -> Result<Seen, OutputError> {
    let Some(meta) = entry_metadata(target, path)? else {
        return Ok(Seen::Absent);
    };
    refuse_non_folder(target, &meta)?;
    #[cfg(unix)]
    let inode = std::os::unix::fs::MetadataExt::ino(&meta);
    #[cfg(not(unix))]
    let inode = 0;
    let (files, others) =
        walk(path).map_err(|e| OutputError::refused(target, format!("cannot read: {e}")))?;
    if files.is_empty() && others.is_empty() {
        return Ok(Seen::Folder(inode, files));
    }
    let manifest = Manifest::read(path).map_err(|e| OutputError::refused(target, e.to_string()))?;
    let Some(manifest) = manifest else {
        return Err(unmanaged(target, &files, others));
    };
    Contents::sort(&manifest, &files, others).verdict(target)?;
    Ok(Seen::Folder(inode, files))
}

/// Refuses a target that is a symbolic link or not a folder.
fn refuse_non_folder(target: &Path, meta: &std::fs::Metadata) -> Result<(), OutputError> {
    if meta.file_type().is_symlink() {
        return Err(OutputError::refused(
            target,
            "is a symbolic link; esosmc replaces only folders it made itself: \
             give the link's destination, or another name",
        ));
    }
    if !meta.is_dir() {
        return Err(OutputError::refused(
            target,
            "exists and is not a folder; esosmc never overwrites it: choose another name",
        ));
    }
    Ok(())
}

/// The refusal of a non-empty folder without a manifest.
fn unmanaged(target: &Path, files: &Listing, others: Vec<String>) -> OutputError {
    let mut present: Vec<String> = files.iter().map(|(rel, _)| rel.clone()).collect();
    present.extend(others);
    present.sort();
    OutputError::refused(
        target,
        format!(
            "the folder is not empty ({}) and esosmc did not write it (it has no \
             {MANIFEST}); esosmc never replaces a folder holding files it did not \
             write: choose a new or empty folder (an output of an esosmc that wrote \
             no manifest is yours to delete)",
            listed(&present)
        ),
    )
}

/// A folder's entries against its manifest, by what they are.
#[derive(Default)]
struct Contents {
    /// Not listed in the manifest (nor inside a nested output).
    foreign: Vec<String>,
    /// Listed, but changed since esosmc wrote them.
    changed: Vec<String>,
    /// Listed as written there on their own by another command.
    single: Vec<String>,
    /// Folders holding a manifest of their own (`inner/`).
    nested: Vec<String>,
}

impl Contents {
    /// Sorts `files` (and the entries `others` that are not files) by what
    /// `manifest` says of them.
    fn sort(manifest: &Manifest, files: &Listing, others: Vec<String>) -> Contents {
        let mut c = Contents {
            foreign: others,
            ..Contents::default()
        };
        for (rel, fp) in files {
            if rel == MANIFEST {
                continue;
            }
            if let Some(inner) = rel.strip_suffix(&format!("/{MANIFEST}")) {
                c.nested.push(format!("{inner}/"));
            } else if manifest.accepts(rel, *fp) {
                if manifest.files.iter().any(|e| &e.path == rel && e.single) {
                    c.single.push(rel.clone());
                }
            } else if manifest.files.iter().any(|e| &e.path == rel) {
                c.changed.push(rel.clone());
            } else {
                c.foreign.push(rel.clone());
            }
        }
        // The files of a nested esosmc output are that output's, not foreign.
        let nested = &c.nested;
        c.foreign
            .retain(|f| !nested.iter().any(|n| f.starts_with(n.as_str())));
        c
    }

    /// Whether the folder may be replaced: it must be one output of one
    /// command, holding nothing but its own unchanged files.
    fn verdict(&self, target: &Path) -> Result<(), OutputError> {
        let foreign = (!self.foreign.is_empty()).then(|| {
            format!(
                "holds files esosmc did not write: {}",
                listed(&self.foreign)
            )
        });
        if !self.nested.is_empty() || !self.single.is_empty() {
            let nested = (!self.nested.is_empty())
                .then(|| format!("holds other esosmc outputs: {}", listed(&self.nested)));
            let single = (!self.single.is_empty()).then(|| {
                format!(
                    "holds files another esosmc command wrote there on their own: {}",
                    listed(&self.single)
                )
            });
            let why: Vec<String> = [nested, single, foreign].into_iter().flatten().collect();
            return Err(OutputError::refused(
                target,
                format!(
                    "the folder {}; esosmc replaces a folder only when it is one output of \
                     one command: move those, or choose another folder",
                    why.join(" and ")
                ),
            ));
        }
        if foreign.is_some() || !self.changed.is_empty() {
            let changed = (!self.changed.is_empty()).then(|| {
                format!(
                    "holds files changed since esosmc wrote them: {}",
                    listed(&self.changed)
                )
            });
            let why: Vec<String> = [foreign, changed].into_iter().flatten().collect();
            return Err(OutputError::refused(
                target,
                format!(
                    "the folder {}; esosmc replaces a folder only when it holds nothing \
                     but its own unchanged outputs: move those files, or choose another folder",
                    why.join(" and ")
                ),
            ));
        }
        Ok(())
    }
}

/// A test hook: `ESOSMC_TEST_COMMIT_DELAY_MS` makes a commit pause this long
/// at each of its steps, so that tests can kill a process inside the swap.
/// Any value that is not a small whole number is ignored.
fn test_delay() {
    if let Some(ms) = std::env::var("ESOSMC_TEST_COMMIT_DELAY_MS")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
        .filter(|ms| *ms <= 10_000)
    {
        std::thread::sleep(std::time::Duration::from_millis(ms));
    }
}

/// How a staged folder takes its target's place.
enum Swap {
    /// The target did not exist: a rename that refuses to replace anything.
    Create,
    /// The target exists: exchanged with the staging folder in one step.
    Exchange,
}

/// Renames `from` to `to` with `renameat2` flags (Linux); `Ok(false)` when
/// the file system or kernel does not support them.
#[cfg(target_os = "linux")]
fn rename_with(from: &Path, to: &Path, swap: &Swap) -> std::io::Result<bool> {
    use std::os::unix::ffi::OsStrExt;
    let c = |p: &Path| {
        std::ffi::CString::new(p.as_os_str().as_bytes())
            .map_err(|_| std::io::Error::other("path holds a NUL byte"))
    };
    let (from_c, to_c) = (c(from)?, c(to)?);
    let flags = match swap {
        Swap::Create => libc::RENAME_NOREPLACE,
        Swap::Exchange => libc::RENAME_EXCHANGE,
    };
    // SAFETY: both paths are valid NUL-terminated strings that outlive the
    // call; renameat2 reads them and touches no other memory.
    let rc = unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            from_c.as_ptr(),
            libc::AT_FDCWD,
            to_c.as_ptr(),
            flags,
        )
    };
    if rc == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    match e.raw_os_error() {
        Some(libc::EINVAL) | Some(libc::ENOSYS) | Some(libc::ENOTSUP) => Ok(false),
        _ => Err(e),
    }
}

#[cfg(not(target_os = "linux"))]
fn rename_with(_: &Path, _: &Path, _: &Swap) -> std::io::Result<bool> {
    Ok(false)
}

/// An output folder written all or nothing. Files go to a staging folder
/// beside the target, which takes the target's place on
/// [`StagedDir::commit`] (see the [module](self) for the rules). Dropped
/// without a commit, the staging folder is removed and the target untouched.
pub struct StagedDir {
    target: PathBuf,
    /// Canonical parent folder / target name.
    path: PathBuf,
    parent: PathBuf,
    staging: PathBuf,
    seen: Seen,
    /// Held for the life of the staging folder.
    _staging_lock: File,
    committed: bool,
}

impl StagedDir {
    /// Prepares to write the folder `target`: refuses (exit 2) any target
    /// esosmc may not replace, creates missing parent folders, clears the
    /// staging left by killed runs and creates this run's staging folder.
    pub fn new(target: &Path) -> Result<Self, OutputError> {
        let (parent, base) = split_target(target)?;
        let parent = prepare_parent(target, &parent)?;
        let path = parent.join(&base);
        if let Ok(cwd) = std::env::current_dir().and_then(std::fs::canonicalize) {
            if cwd.starts_with(&path) {
                return Err(OutputError::refused(
                    target,
                    "is the current folder or holds it; esosmc replaces an output folder \
                     as a whole: give a folder of its own, e.g. `results/case1`",
                ));
            }
        }
        let lock = FolderLock::take(&parent)?;
        clean_stale_staging(&parent);
        let seen = inspect_folder(target, &path)?;
        let (staging, staging_lock) = Self::create_staging(&parent, &base)?;
        drop(lock);
        Ok(StagedDir {
            target: target.to_path_buf(),
            path,
            parent,
            staging,
            seen,
            _staging_lock: staging_lock,
            committed: false,
        })
    }

    fn create_staging(parent: &Path, base: &OsStr) -> Result<(PathBuf, File), OutputError> {
        let fail =
            |_: &Path, e| OutputError::refused(parent, format!("cannot write in this folder: {e}"));
        let (staging, ()) = create_staging_entry(
            parent,
            base,
            "create a staging folder",
            |path| std::fs::create_dir(path),
            fail,
        )?;
        let lock = File::open(&staging).map_err(OutputError::io(&staging, "open"))?;
        let _ = lock.try_lock();
        File::create_new(staging.join(STAGING_MARKER))
            .map_err(OutputError::io(&staging, "mark the staging folder"))?;
        Ok((staging, lock))
    }

    /// Path of a file inside the staging folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    /// Creates `name` inside the staging folder (and its sub-folders).
    pub fn create(&self, name: &str) -> Result<File, OutputError> {
        let p = self.path(name);
        if let Some(dir) = p.parent() {
            std::fs::create_dir_all(dir).map_err(OutputError::io(dir, "create"))?;
        }
        File::create_new(&p).map_err(OutputError::io(&p, "create"))
    }

    /// Writes `bytes` to `name` inside the staging folder.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), OutputError> {
        let p = self.path(name);
        self.create(name)?
            .write_all(bytes)
            .map_err(OutputError::io(&p, "write"))
    }

    /// Puts the staged folder in the target's place, atomically.
    pub fn commit(mut self) -> Result<(), OutputError> {
        // The manifest is written before the marker is removed, so a kill at
        // any instant leaves a staging folder holding one or the other,
        // which the next run's cleaning recognises.
        let (mut files, others) =
            walk(&self.staging).map_err(OutputError::io(&self.staging, "list"))?;
        files.retain(|(path, _)| path != STAGING_MARKER);
        if let Some(o) = others.first() {
            return Err(OutputError::io(&self.staging, "list")(
                std::io::Error::other(format!("{o} is not a regular file")),
            ));
        }
        let entries = files
            .into_iter()
            .map(|(path, fingerprint)| ManifestEntry {
                path,
                fingerprint,
                single: false,
            })
            .collect();
        Manifest::new(entries).write_atomically(&self.staging)?;
        let marker = self.staging.join(STAGING_MARKER);
        std::fs::remove_file(&marker).map_err(OutputError::io(&marker, "unmark"))?;
        test_delay();
        let lock = FolderLock::take(&self.parent)?;
        let now = inspect_folder(&self.target, &self.path).map_err(OutputError::changed)?;
        if now != self.seen {
            return Err(OutputError::Changed {
                target: self.target.clone(),
                reason: "the folder changed while this run was working (another esosmc \
                         run wrote it, or files were added)"
                    .into(),
            });
        }
        let swap = if now == Seen::Absent {
            Swap::Create
        } else {
            Swap::Exchange
        };
        if let Swap::Exchange = swap {
            // The new folder keeps the mode of the one it replaces (its
            // owner stays this process's).
            if let Ok(meta) = std::fs::metadata(&self.path) {
                let _ = std::fs::set_permissions(&self.staging, meta.permissions());
            }
        }
        test_delay();
        let old = self.swap_in(&swap)?;
        self.committed = true;
        drop(lock);
        test_delay();
        if let Some(old) = old {
            if let Err(e) = std::fs::remove_dir_all(&old) {
                eprintln!(
                    "esosmc: warning: {} is written; its previous contents, now in {}, \
                     could not be removed ({e}): remove that folder yourself",
                    self.target.display(),
                    old.display()
                );
            }
        }
        Ok(())
    }

    /// Swaps the staging folder in; returns where the old folder now is.
    fn swap_in(&self, swap: &Swap) -> Result<Option<PathBuf>, OutputError> {
        let io = |e| OutputError::io(&self.target, "put the new folder in place")(e);
        if rename_with(&self.staging, &self.path, swap).map_err(io)? {
            return Ok(match swap {
                Swap::Create => None,
                Swap::Exchange => Some(self.staging.clone()),
            });
        }
        // No atomic exchange here: move the old folder aside, then rename.
        let aside = match swap {
            Swap::Create => None,
            Swap::Exchange => {
                let base = self.path.file_name().unwrap_or_default();
                let aside = self.parent.join(staging_name(base));
                std::fs::rename(&self.path, &aside).map_err(io)?;
                Some(aside)
            }
        };
        if let Err(e) = std::fs::rename(&self.staging, &self.path) {
            if let Some(a) = &aside {
                let _ = std::fs::rename(a, &self.path);
            }
            return Err(io(e));
        }
        Ok(aside)
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// One output file of a [`StagedFiles`].
struct StagedFile {
    target: PathBuf,
    name: String,
    staging: PathBuf,
    /// The locked handle, held until the file is renamed or removed.
    lock: File,
    seen: Seen,
}

/// A set of output files in one folder (a sweep's CSV and figures), each
/// written to a staging file beside it and renamed over its target on
/// [`StagedFiles::commit`] (see the [module](self) for the rules). Dropped
/// without a commit, the staging files are removed and the targets
/// untouched.
pub struct StagedFiles {
    parent: PathBuf,
    files: Vec<StagedFile>,
    committed: bool,
}

impl StagedFiles {
    /// Prepares to write the files `targets`, which must lie in one folder:
    /// refuses (exit 2) two targets naming one file, and any target esosmc
    /// may not replace; creates missing parent folders, clears the staging
    /// left by killed runs and creates this run's staging files.
    pub fn new(targets: &[PathBuf]) -> Result<Self, OutputError> {
        let mut split: Vec<(PathBuf, PathBuf, OsString)> = Vec::new();
        for t in targets {
            if t.as_os_str().to_string_lossy().ends_with('/') {
                return Err(OutputError::refused(
                    t,
                    "names a folder (it ends with `/`); this output is a file: give a file name",
                ));
            }
            let (p, base) = split_target(t)?;
            if let Some((other, _, _)) = split.iter().find(|(_, q, b)| *b == base && *q == p) {
                return Err(OutputError::refused(
                    t,
                    format!(
                        "two outputs would both be written to this file ({} and {}): \
                         give them different names",
                        other.display(),
                        t.display()
                    ),
                ));
            }
            split.push((t.clone(), p, base));
        }
        let mut parent = None;
        let mut names: Vec<(PathBuf, OsString)> = Vec::new();
        for (t, p, base) in split {
            let p = prepare_parent(&t, &p)?;
            match &parent {
                None => parent = Some(p),
                Some(q) if *q == p => {}
                Some(_) => return Err(OutputError::refused(&t, "outputs must share one folder")),
            }
            names.push((t, base));
        }
        let Some(parent) = parent else {
            return Ok(StagedFiles {
                parent: PathBuf::from("."),
                files: Vec::new(),
                committed: true,
            });
        };
        let lock = FolderLock::take(&parent)?;
        clean_stale_staging(&parent);
        let manifest =
            Manifest::read(&parent).map_err(|e| OutputError::refused(&parent, e.to_string()))?;
        let mut files = Vec::new();
        let mut staged = StagedFiles {
            parent: parent.clone(),
            files: Vec::new(),
            committed: false,
        };
        for (target, base) in names {
            let name = base.to_string_lossy().into_owned();
            let seen = inspect_file(&target, &parent.join(&base), &name, manifest.as_ref())?;
            files.push((target, name, seen));
        }
        for (target, name, seen) in files {
            let (staging, file) = create_staging_file(&parent, &name).map_err(|e| {
                OutputError::refused(&target, format!("cannot write in its folder: {e}"))
            })?;
            staged.files.push(StagedFile {
                target,
                name,
                staging,
                lock: file,
                seen,
            });
        }
        drop(lock);
        Ok(staged)
    }

    /// A handle on the staging file of output `index` (in `targets` order),
    /// to write into.
    pub fn file(&self, index: usize) -> Result<File, OutputError> {
        let f = self.files.get(index).ok_or_else(|| {
            OutputError::io(&self.parent, "find a staged output")(std::io::Error::other(format!(
                "no output {index}"
            )))
        })?;
        f.lock
            .try_clone()
            .map_err(OutputError::io(&f.staging, "open"))
    }

    /// The staging path of output `index`, for writers that open it by name.
    pub fn path(&self, index: usize) -> Option<&Path> {
        self.files.get(index).map(|f| f.staging.as_path())
    }

    /// Renames every staged file over its target, after checking that no
    /// target changed since [`StagedFiles::new`], and records them in the
    /// folder's manifest.
    pub fn commit(mut self) -> Result<(), OutputError> {
        test_delay();
        let _lock = FolderLock::take(&self.parent)?;
        let manifest = Manifest::read(&self.parent)
            .map_err(|e| {
                OutputError::io(&self.parent, "read the manifest")(std::io::Error::other(e))
            })?
            .unwrap_or_default();
        let mut fresh = Vec::new();
        for f in &self.files {
            let now = inspect_file(
                &f.target,
                &self.parent.join(&f.name),
                &f.name,
                Some(&manifest),
            )
            .map_err(OutputError::changed)?;
            if now != f.seen {
                return Err(OutputError::Changed {
                    target: f.target.clone(),
                    reason: "the file changed while this run was working (another esosmc \
                             run wrote it)"
                        .into(),
                });
            }
            let meta =
                std::fs::metadata(&f.staging).map_err(OutputError::io(&f.staging, "read"))?;
            fresh.push(ManifestEntry {
                single: true,
                path: f.name.clone(),
                fingerprint: Fingerprint::of(&meta),
            });
        }
        // The manifest accepts old and new while the files are renamed, then
        // only the new: a kill at any instant leaves files it accepts.
        let mut both = Manifest::new(manifest.files.clone());
        both.files.extend(fresh.iter().cloned());
        both.write_atomically(&self.parent)?;
        test_delay();
        for f in &self.files {
            let to = self.parent.join(&f.name);
            std::fs::rename(&f.staging, &to).map_err(OutputError::io(&f.target, "write"))?;
            test_delay();
        }
        self.committed = true;
        let mut after = Manifest::new(
            manifest
                .files
                .into_iter()
                .filter(|e| !fresh.iter().any(|n| n.path == e.path))
                .filter(|e| self.parent.join(&e.path).exists())
                .collect(),
        );
        after.files.extend(fresh);
        after.write_atomically(&self.parent)
    }
}

impl Drop for StagedFiles {
    fn drop(&mut self) {
        if !self.committed {
            for f in &self.files {
                let _ = std::fs::remove_file(&f.staging);
            }
        }
    }
}

/// The state of an output file target, or why esosmc may not replace it.
fn inspect_file(
    target: &Path,
    path: &Path,
    name: &str,
    manifest: Option<&Manifest>,
) -> Result<Seen, OutputError> {
    let Some(meta) = entry_metadata(target, path)? else {
        return Ok(Seen::Absent);
    };
    if meta.file_type().is_symlink() {
        return Err(OutputError::refused(
            target,
            "is a symbolic link; esosmc never writes through one: give another name",
        ));
    }
    if meta.is_dir() {
        return Err(OutputError::refused(
            target,
            "is a folder; give a file name for this output",
        ));
    }
    let fp = Fingerprint::of(&meta);
    if let Some(m) = manifest.filter(|m| m.accepts(name, fp)) {
        if m.files
            .iter()
            .any(|e| e.path == name && e.fingerprint == fp && e.single)
        {
            return Ok(Seen::File(fp));
        }
        return Err(OutputError::refused(
            target,
            "is part of an esosmc output folder written by another command; \
             esosmc does not replace one file of it: choose another name",
        ));
    }
    let why = if manifest.is_some_and(|m| m.files.iter().any(|e| e.path == name)) {
        "was changed since esosmc wrote it"
    } else {
        "exists and esosmc did not write it"
    };
    Err(OutputError::refused(
        target,
        format!(
            "the file {why}; esosmc never overwrites such a file: move it, or choose another name"
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn staging_names_fit_and_are_recognised() {
        let long = "x".repeat(250);
        let n = staging_name(OsStr::new(&long));
        assert!(n.len() <= 255, "{}", n.len());
        assert!(is_staging_name(&n));
        assert!(is_staging_name(&staging_name(OsStr::new("case1"))));
        assert!(!is_staging_name(OsStr::new(".case1.esosmc-12")));
        assert!(!is_staging_name(OsStr::new(
            "case1.esosmc-0123456789abcdef"
        )));
        assert!(!is_staging_name(OsStr::new(MANIFEST)));
        assert_ne!(staging_name(OsStr::new("a")), staging_name(OsStr::new("a")));
    }

    #[test]
    fn plain_names_only() {
        for bad in [".", "..", "/", "a/.", "a/b/..", ""] {
            assert!(
                matches!(
                    split_target(Path::new(bad)),
                    Err(OutputError::Refused { .. })
                ),
                "{bad:?} accepted"
            );
        }
        let (p, b) = split_target(Path::new("a/b")).unwrap();
        assert_eq!(
            (p.as_path(), b.as_os_str()),
            (Path::new("a"), OsStr::new("b"))
        );
        let (p, _) = split_target(Path::new("b")).unwrap();
        assert_eq!(p, Path::new("."));
    }
}
