//! Paths as the window shows them: relative to the directory hexcal was started in, so the
//! status bar, the panels and every message built from a path (a file error names its file)
//! say `data/run3.csv` or `../shared/robot.toml`, never a machine's absolute path, and a
//! screenshot can be shared as it is. Dialogs and drag and drop give absolute paths; they
//! pass through [`from_start`] once, where they enter the window.

use std::path::{Component, Path, PathBuf};

/// `path` relative to the current directory (which the window never changes, so it still
/// names the same file); as it is when it is relative already or the current directory is
/// unknown.
pub fn from_start(path: &Path) -> PathBuf {
    match std::env::current_dir() {
        Ok(start) if path.is_absolute() => relative(path, &start),
        _ => path.to_path_buf(),
    }
}

/// `path` from `start`, both absolute: up out of what they do not share, then down.
fn relative(path: &Path, start: &Path) -> PathBuf {
    let (p, s): (Vec<Component>, Vec<Component>) =
        (path.components().collect(), start.components().collect());
    // Another root or drive (Windows): no relative path joins them.
    if p.first() != s.first() {
        return path.to_path_buf();
    }
    let common = p.iter().zip(&s).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..s.len() {
        out.push("..");
    }
    for c in &p[common..] {
        out.push(c.as_os_str());
    }
    if out.as_os_str().is_empty() {
        out.push(".");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_are_told_from_the_start_directory() {
        let start = Path::new("/home/ann/cal");
        for (path, shown) in [
            ("/home/ann/cal/data/m.csv", "data/m.csv"),
            ("/home/ann/shared/robot.toml", "../shared/robot.toml"),
            ("/tmp/x.csv", "../../../tmp/x.csv"),
            ("/home/ann/cal", "."),
        ] {
            assert_eq!(
                relative(Path::new(path), start),
                PathBuf::from(shown),
                "{path}"
            );
        }
        assert_eq!(
            from_start(Path::new("rel/m.csv")),
            PathBuf::from("rel/m.csv")
        );
        let here = std::env::current_dir().unwrap().join("a.csv");
        assert_eq!(from_start(&here), PathBuf::from("a.csv"));
    }
}
