//! Writing outputs without harm to anything else.
//!
//! - No output may be one of the command's inputs: [`Inputs`] compares files by identity
//!   (device and inode on Unix), so a hard link or a symbolic link to an input counts as the
//!   input, not only an equal path.
//! - A file is replaced by writing a new file beside it and renaming it over ([`replace`]): a
//!   symbolic link in the way is replaced, never followed, and a hard link's other names keep
//!   their data. A streamed file ([`create_fresh`]) is created exclusively after the entry in
//!   its place is removed, so that it is not written through a link either.
//! - A folder eda writes into may not be a symbolic link ([`create_dir`]).

use std::io::Write;
use std::path::{Path, PathBuf};

/// What identifies a file, whatever its name: device and inode on Unix; elsewhere its
/// canonical path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FileId {
    #[cfg(unix)]
    dev_ino: (u64, u64),
    #[cfg(not(unix))]
    canonical: PathBuf,
}

impl FileId {
    /// The identity of the file at `path` (links followed), `None` when there is none.
    pub fn of(path: &Path) -> Option<Self> {
        let meta = std::fs::metadata(path).ok()?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            Some(Self {
                dev_ino: (meta.dev(), meta.ino()),
            })
        }
        #[cfg(not(unix))]
        {
            let _ = meta;
            Some(Self {
                canonical: std::fs::canonicalize(path).ok()?,
            })
        }
    }
}

/// The files a command reads: no output may be one of them.
#[derive(Clone, Debug, Default)]
pub struct Inputs {
    files: Vec<(FileId, PathBuf)>,
}

impl Inputs {
    /// No inputs yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Inputs at `paths` (paths to nothing are left out: they cannot be overwritten).
    pub fn of<P: AsRef<Path>>(paths: impl IntoIterator<Item = P>) -> Self {
        let mut this = Self::new();
        for p in paths {
            this.add(p.as_ref());
        }
        this
    }

    /// Add the file at `path`, when there is one.
    pub fn add(&mut self, path: &Path) {
        if let Some(id) = FileId::of(path) {
            self.insert(id, path);
        }
    }

    /// Add every input of `other`.
    pub fn extend(&mut self, other: &Inputs) {
        for (id, path) in &other.files {
            self.insert(id.clone(), path);
        }
    }

    /// Keep `id` (named `path`) unless a file of that identity is kept already.
    fn insert(&mut self, id: FileId, path: &Path) {
        if !self.files.iter().any(|(f, _)| *f == id) {
            self.files.push((id, path.to_owned()));
        }
    }

    /// The input that `output` is (the same file by identity), if any.
    pub fn find(&self, output: &Path) -> Option<&Path> {
        let id = FileId::of(output)?;
        self.files
            .iter()
            .find(|(f, _)| *f == id)
            .map(|(_, p)| p.as_path())
    }

    /// Refuse `output` when it is one of the inputs (`what` names the option, e.g. `-o`).
    pub fn check(&self, what: &str, output: &Path) -> std::io::Result<()> {
        let same = match self.find(output) {
            None => return Ok(()),
            Some(input) if input == output => String::new(),
            Some(input) => format!(" (the same file as {})", input.display()),
        };
        Err(refused(format!(
            "{what} {}{same} is one of this command's inputs: choose another path (eda never overwrites its inputs)",
            output.display()
        )))
    }
}

/// An error of kind `InvalidInput` saying `why`.
fn refused(why: String) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidInput, why)
}

/// Create the folder `dir` (and its parents) when it is not there; refuse it when it is a
/// symbolic link or not a folder.
pub fn create_dir(dir: &Path) -> std::io::Result<()> {
    match std::fs::symlink_metadata(dir) {
        Ok(m) if m.file_type().is_symlink() => Err(refused(format!(
            "{} is a symbolic link: eda writes only into folders, never through a link",
            dir.display()
        ))),
        Ok(m) if !m.is_dir() => Err(refused(format!("{} is not a folder", dir.display()))),
        Ok(_) => Ok(()),
        Err(_) => std::fs::create_dir_all(dir),
    }
}

/// A name beside `path` for a file being written (hidden, unique to this process and call).
fn temporary(path: &Path) -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNT: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(
        ".{name}.{}-{}.eda-partial",
        std::process::id(),
        COUNT.fetch_add(1, Ordering::Relaxed)
    ))
}

/// Write `bytes` as the file `path`: into a new file beside it, then renamed over it. What was
/// at `path` (a file, a link) is replaced, not written through; a folder there is refused.
pub fn replace(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if std::fs::symlink_metadata(path).is_ok_and(|m| m.is_dir()) {
        return Err(refused(format!("{} is a folder", path.display())));
    }
    let tmp = temporary(path);
    let result = (|| {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        f.write_all(bytes)?;
        f.flush()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Create the file `path` anew for streaming: the entry there (a file or a link) is removed
/// first and the new file created exclusively, so that nothing is written through a link.
pub fn create_fresh(path: &Path) -> std::io::Result<std::fs::File> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => return Err(refused(format!("{} is a folder", path.display()))),
        Ok(_) => std::fs::remove_file(path)?,
        Err(_) => {}
    }
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
}

/// Replace the file `path` by its gzip-compressed copy `path.gz` (created fresh, as
/// [`create_fresh`] does, and synced before `path` is removed); returns the new path.
pub fn gzip_replace(path: &Path) -> std::io::Result<PathBuf> {
    let mut name = path.as_os_str().to_owned();
    name.push(".gz");
    let gz = PathBuf::from(name);
    let mut source = std::fs::File::open(path)?;
    let mut encoder = flate2::write::GzEncoder::new(
        std::io::BufWriter::new(create_fresh(&gz)?),
        flate2::Compression::default(),
    );
    std::io::copy(&mut source, &mut encoder)?;
    let mut file = encoder.finish()?;
    file.flush()?;
    file.get_ref().sync_all()?;
    std::fs::remove_file(path)?;
    Ok(gz)
}

/// Whether two output paths name the same file: the same file by identity when both exist,
/// else the same name in the same folder (the folder by identity).
pub fn same_output(a: &Path, b: &Path) -> bool {
    if let (Some(x), Some(y)) = (FileId::of(a), FileId::of(b)) {
        return x == y;
    }
    let folder = |p: &Path| {
        let dir = p.parent().filter(|d| !d.as_os_str().is_empty());
        FileId::of(dir.unwrap_or(Path::new(".")))
    };
    a.file_name() == b.file_name() && folder(a).is_some() && folder(a) == folder(b)
}

/// Refuse two outputs of one command that name the same file (`what` names each option).
pub fn distinct_outputs(outputs: &[(&str, &Path)]) -> std::io::Result<()> {
    for (i, (what, a)) in outputs.iter().enumerate() {
        if let Some((other, _)) = outputs[..i].iter().find(|(_, b)| same_output(a, b)) {
            return Err(refused(format!(
                "{what} {} is the same file as {other}: each output needs a file of its own",
                a.display()
            )));
        }
    }
    Ok(())
}
