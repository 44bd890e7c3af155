//! What a command writes and where: output paths checked before any work, the progress
//! spinner, the human-readable lines (stdout, or stderr when stdout carries the JSON report),
//! and atomic writes of the JSON report and other files (`-` as a JSON path is stdout).
//!
//! Every check here runs before the input is read, so that a run that cannot write its
//! results fails at once instead of after the work.

use std::fs;
use std::io::{self, Write as _};
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use alof::io::GltfContainer;

use crate::error::BadInput;

/// True for `-`, the path that means standard output (`--json -`).
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Default output path: `NAME.uv.obj` beside the input (`.gz` and the format extension dropped).
pub fn default_output(input: &Path) -> PathBuf {
    let name = input
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut stem = name.as_str();
    for _ in 0..2 {
        if let Some((s, ext)) = stem.rsplit_once('.')
            && ["gz", "obj", "off", "ply", "stl", "glb", "gltf"]
                .contains(&ext.to_ascii_lowercase().as_str())
        {
            stem = s;
        }
    }
    input.with_file_name(format!("{stem}.uv.obj"))
}

/// The file format of a UV-mapped mesh output, from its file name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshOutput {
    /// `.obj`: Wavefront OBJ with `vt` (the input's vertex numbering kept).
    Obj,
    /// `.glb` or `.gltf`: glTF 2.0 (vertices split at seams, v flipped; docs/output.md).
    Gltf(GltfContainer),
}

/// The format `path` (given with `flag`) asks for: `.obj`, `.glb` or `.gltf`, in any case;
/// anything else is bad input, reported before any work.
pub fn mesh_output(flag: &str, path: &Path) -> Result<MeshOutput> {
    if let Some(container) = GltfContainer::from_path(path) {
        return Ok(MeshOutput::Gltf(container));
    }
    match path.extension() {
        Some(e) if e.eq_ignore_ascii_case("obj") => Ok(MeshOutput::Obj),
        _ => Err(BadInput(format!(
            "{flag} {}: unknown output format: give a file name ending in .obj (OBJ), .glb \
             (binary glTF) or .gltf (glTF JSON, buffer embedded)",
            path.display()
        ))
        .into()),
    }
}

/// The folder a file path writes into (`.` for a bare file name).
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Creates and removes a file in `folder`: the one sure test that a file can be written
/// there (permission bits say nothing for root, read-only mounts, /proc).
fn probe_folder(folder: &Path) -> io::Result<()> {
    for n in 0..100 {
        let probe = folder.join(format!(".alof-write-check-{}-{n}", std::process::id()));
        match fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&probe)
        {
            Ok(file) => {
                drop(file);
                let _ = fs::remove_file(&probe);
                return Ok(());
            }
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    // No free probe name: leave the verdict to the write itself.
    Ok(())
}

/// Fails, before any work, where `path` cannot be written: it is a directory, or its folder
/// is missing, not a folder, or refuses new files.
pub fn check_output_path(path: &Path) -> Result<()> {
    let folder = folder_of(path);
    let problem = if path.is_dir() {
        Some("it is a directory; give a file name".to_string())
    } else if !folder.exists() {
        Some(format!(
            "folder {} does not exist (create it first)",
            folder.display()
        ))
    } else if !folder.is_dir() {
        Some(format!("{} is not a folder", folder.display()))
    } else if let Err(e) = probe_folder(folder) {
        Some(format!(
            "cannot create a file in folder {}: {e}",
            folder.display()
        ))
    } else {
        None
    };
    match problem {
        Some(p) => Err(BadInput(format!("cannot write {}: {p}", path.display())).into()),
        None => Ok(()),
    }
}

/// `path` with its folder resolved (symbolic links, `..`), whether or not the file exists.
fn resolved(path: &Path) -> Option<PathBuf> {
    if let Ok(p) = fs::canonicalize(path) {
        return Some(p);
    }
    let name = path.file_name()?;
    Some(fs::canonicalize(folder_of(path)).ok()?.join(name))
}

/// True when both paths name the same file (also through symbolic or hard links).
fn same_file(a: &Path, b: &Path) -> bool {
    let (Some(x), Some(y)) = (resolved(a), resolved(b)) else {
        return false;
    };
    if x == y {
        return true;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(ma), Ok(mb)) = (fs::metadata(a), fs::metadata(b)) {
            return ma.dev() == mb.dev() && ma.ino() == mb.ino();
        }
    }
    false
}

/// Checks every output file of a run before any work: none is one of the `inputs` (what,
/// path) or another output, and each can be written ([`check_output_path`]). Outputs are
/// (flag, path), without a `--json -` (stdout).
pub fn check_outputs(inputs: &[(&str, &Path)], outputs: &[(&str, &Path)]) -> Result<()> {
    for (i, &(flag, path)) in outputs.iter().enumerate() {
        for &(what, input) in inputs {
            if same_file(path, input) {
                return Err(BadInput(format!(
                    "{flag} {} is the {what} {}: refusing to overwrite it (give another output path)",
                    path.display(),
                    input.display()
                ))
                .into());
            }
        }
        for &(other_flag, other) in &outputs[..i] {
            if same_file(path, other) {
                return Err(BadInput(format!(
                    "{other_flag} {} and {flag} {} are the same file: give each output its own path",
                    other.display(),
                    path.display()
                ))
                .into());
            }
        }
        check_output_path(path)?;
    }
    Ok(())
}

/// The two picture paths of `--png PREFIX`: PREFIX-layout.png and PREFIX-checker.png.
pub fn png_paths(prefix: &Path) -> (PathBuf, PathBuf) {
    let name = prefix
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    (
        prefix.with_file_name(format!("{name}-layout.png")),
        prefix.with_file_name(format!("{name}-checker.png")),
    )
}

/// The two picture paths of `--png PREFIX`, after checking that PREFIX has a file name part.
pub fn png_prefix_paths(prefix: &Path) -> Result<(PathBuf, PathBuf)> {
    if prefix.file_name().is_none() || prefix.as_os_str().to_string_lossy().ends_with('/') {
        return Err(BadInput(format!(
            "--png {}: give a file name prefix such as out/face (writes out/face-layout.png and out/face-checker.png)",
            prefix.display()
        ))
        .into());
    }
    Ok(png_paths(prefix))
}

/// Writes `value` as pretty JSON: atomically to a file, or to stdout for `-` (with a final
/// newline there).
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<()> {
    let json = serde_json::to_vec_pretty(value).context("serializing the report")?;
    if is_stdout(path) {
        let mut out = io::stdout().lock();
        out.write_all(&json)?;
        out.write_all(b"\n")?;
        out.flush()?;
    } else {
        alof::io::write_atomic(path, |w| w.write_all(&json))?;
    }
    Ok(())
}

/// Writes `text` to a file atomically (a reader never sees half of it).
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    alof::io::write_atomic(path, |w| w.write_all(text.as_bytes()))?;
    Ok(())
}

/// Where a command's human-readable lines go: stdout, or stderr when stdout carries the JSON
/// report (`--json -`), or nowhere with `--quiet`.
#[derive(Clone, Copy, Debug)]
pub struct Console {
    quiet: bool,
    to_stderr: bool,
}

impl Console {
    /// The console of a run with `--quiet` as given and `--json` at `json`.
    pub fn new(quiet: bool, json: Option<&Path>) -> Console {
        Console {
            quiet,
            to_stderr: json.is_some_and(is_stdout),
        }
    }

    /// Prints `text` as is (a write error, such as a closed pipe, is returned).
    pub fn print(&self, text: &str) -> io::Result<()> {
        if self.quiet {
            return Ok(());
        }
        if self.to_stderr {
            let mut err = io::stderr().lock();
            err.write_all(text.as_bytes())?;
            err.flush()
        } else {
            let mut out = io::stdout().lock();
            out.write_all(text.as_bytes())?;
            out.flush()
        }
    }

    /// Prints each line followed by a newline.
    pub fn lines(&self, lines: &[String]) -> io::Result<()> {
        let mut text = String::new();
        for line in lines {
            text.push_str(line);
            text.push('\n');
        }
        self.print(&text)
    }

    /// Prints `alof: warning: …` on stderr for each warning (unless `--quiet`).
    pub fn warnings(&self, warnings: &[String]) {
        if !self.quiet {
            for warning in warnings {
                eprintln!("alof: warning: {warning}");
            }
        }
    }
}

/// A spinner on stderr (hidden with `--quiet` or when stderr is not a terminal).
pub struct Progress(Option<ProgressBar>);

impl Progress {
    /// Starts the spinner unless `quiet`.
    pub fn new(quiet: bool) -> Progress {
        if quiet {
            return Progress(None);
        }
        let bar = ProgressBar::new_spinner();
        bar.set_style(
            ProgressStyle::with_template("{spinner} {elapsed:>4} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_spinner()),
        );
        bar.enable_steady_tick(Duration::from_millis(120));
        Progress(Some(bar))
    }

    /// Shows what is running now.
    pub fn stage(&self, message: impl Into<String>) {
        if let Some(bar) = &self.0 {
            bar.set_message(message.into());
        }
    }

    /// Removes the spinner.
    pub fn finish(&self) {
        if let Some(bar) = &self.0 {
            bar.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_output_drops_format_and_gz_extensions() {
        assert_eq!(
            default_output(Path::new("a/b.off")),
            PathBuf::from("a/b.uv.obj")
        );
        assert_eq!(
            default_output(Path::new("x.stl.gz")),
            PathBuf::from("x.uv.obj")
        );
        assert_eq!(
            default_output(Path::new("m.v2.OBJ")),
            PathBuf::from("m.v2.uv.obj")
        );
        assert_eq!(
            default_output(Path::new("d/scene.glb")),
            PathBuf::from("d/scene.uv.obj")
        );
    }

    #[test]
    fn mesh_output_by_extension() {
        assert_eq!(
            mesh_output("-o", Path::new("a.OBJ")).unwrap(),
            MeshOutput::Obj
        );
        assert_eq!(
            mesh_output("-o", Path::new("d/a.glb")).unwrap(),
            MeshOutput::Gltf(GltfContainer::Binary)
        );
        assert_eq!(
            mesh_output("-o", Path::new("a.Gltf")).unwrap(),
            MeshOutput::Gltf(GltfContainer::Embedded)
        );
        for bad in ["a.txt", "a", "a.obj.gz", "a.ply"] {
            let e = mesh_output("-o", Path::new(bad)).unwrap_err().to_string();
            assert!(e.contains("unknown output format"), "{bad}: {e}");
            assert!(e.starts_with(&format!("-o {bad}: ")), "{e}");
        }
    }

    #[test]
    fn png_prefix_paths() {
        let (a, b) = png_paths(Path::new("out/face"));
        assert_eq!(a, PathBuf::from("out/face-layout.png"));
        assert_eq!(b, PathBuf::from("out/face-checker.png"));
    }

    #[test]
    fn same_file_sees_through_dot_dot_and_missing_files() {
        let dir = std::env::temp_dir().join(format!("alof-output-test-{}", std::process::id()));
        fs::create_dir_all(dir.join("sub")).unwrap();
        let file = dir.join("a.obj");
        fs::write(&file, b"x").unwrap();
        assert!(same_file(&file, &dir.join("sub/../a.obj")));
        assert!(!same_file(&file, &dir.join("b.obj")));
        assert!(same_file(&dir.join("new.obj"), &dir.join("sub/../new.obj")));
        assert!(is_stdout(Path::new("-")) && !is_stdout(Path::new("./-")));
        fs::remove_dir_all(&dir).unwrap();
    }
}
