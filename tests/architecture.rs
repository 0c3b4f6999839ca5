//! The layering rules of ARCHITECTURE.md, checked on the source: no import cycle among the
//! window's modules (`ui/`), no egui in its state (`ui/state/`), no egui in the renderer
//! (`render/`), and no GUI or GPU crate in the core. Reads the files; builds nothing.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// `src/ui/state/jog.rs` → `["ui", "state", "jog"]`; `src/ui/state/mod.rs` → `["ui", "state"]`.
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut m: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if m.last().is_some_and(|l| l == "mod") {
        m.pop();
    }
    m
}

/// The file's text without its unit tests (whose `super::*` is the file itself).
fn code(file: &Path) -> String {
    let text = std::fs::read_to_string(file).unwrap();
    match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => text[..i].to_string(),
        None => text,
    }
}

/// Every path the code names that starts with `crate::`, `super::` or `self::`, with one
/// level of `{a, b}` groups expanded.
fn paths(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    let starts = ["crate::", "super::", "self::"];
    let mut i = 0;
    while i < code.len() {
        let at = &code[i..];
        let boundary = i == 0
            || !(bytes[i - 1].is_ascii_alphanumeric()
                || bytes[i - 1] == b'_'
                || bytes[i - 1] == b':');
        if boundary && starts.iter().any(|s| at.starts_with(s)) {
            let end = at
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == ':'))
                .unwrap_or(at.len());
            let head = at[..end].trim_end_matches(':').to_string();
            if at[end..].starts_with('{') {
                let close = at[end..].find('}').map_or(at.len(), |c| end + c);
                for item in at[end + 1..close].split(',') {
                    let item = item.split_whitespace().next().unwrap_or("");
                    let item = item.trim_start_matches('{');
                    if !item.is_empty() && item != "self" {
                        out.push(format!("{head}::{item}"));
                    }
                }
                out.push(head);
                i += close;
            } else {
                out.push(head);
                i += end;
            }
        } else {
            i += at.chars().next().map_or(1, char::len_utf8);
        }
    }
    out
}

/// The module a path names, as the longest prefix that is a module of the crate.
fn resolve(from: &[String], path: &str, modules: &BTreeSet<Vec<String>>) -> Option<Vec<String>> {
    let mut cur: Vec<String> = from.to_vec();
    let mut segs = path.split("::").peekable();
    match segs.peek().copied() {
        Some("crate") => {
            cur.clear();
            segs.next();
        }
        Some("self") => {
            segs.next();
        }
        _ => {}
    }
    while segs.peek() == Some(&"super") {
        cur.pop()?;
        segs.next();
    }
    let mut best = modules.contains(&cur).then(|| cur.clone());
    for s in segs {
        cur.push(s.to_string());
        if modules.contains(&cur) {
            best = Some(cur.clone());
        }
    }
    best
}

fn graph() -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src.join("ui"), &mut files);
    let modules: BTreeSet<Vec<String>> = files.iter().map(|f| module_of(&src, f)).collect();
    let mut g = BTreeMap::new();
    for f in &files {
        let m = module_of(&src, f);
        let deps: BTreeSet<Vec<String>> = paths(&code(f))
            .iter()
            .filter_map(|p| resolve(&m, p, &modules))
            .filter(|d| d != &m && d.first().is_some_and(|x| x == "ui"))
            // A module naming its own child is how Rust declares it, not a dependency.
            .filter(|d| !(d.len() == m.len() + 1 && d.starts_with(&m) && !is_use_of_child(f, d)))
            .collect();
        g.insert(m, deps);
    }
    g
}

/// Whether a parent module `use`s (re-exports) a child rather than only declaring it.
fn is_use_of_child(file: &Path, child: &[String]) -> bool {
    let name = child.last().unwrap();
    code(file).lines().any(|l| {
        let l = l.trim();
        (l.starts_with("pub use ") || l.starts_with("use ")) && l.contains(&format!("{name}::"))
    })
}

fn cycle(g: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>) -> Option<Vec<Vec<String>>> {
    fn visit(
        n: &Vec<String>,
        g: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
        state: &mut BTreeMap<Vec<String>, u8>,
        stack: &mut Vec<Vec<String>>,
    ) -> Option<Vec<Vec<String>>> {
        state.insert(n.clone(), 1);
        stack.push(n.clone());
        for d in g.get(n).into_iter().flatten() {
            match state.get(d).copied().unwrap_or(0) {
                1 => {
                    let i = stack.iter().position(|s| s == d).unwrap_or(0);
                    let mut c = stack[i..].to_vec();
                    c.push(d.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(d, g, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.clone(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in g.keys() {
        if state.get(n).copied().unwrap_or(0) == 0 {
            let mut stack = Vec::new();
            if let Some(c) = visit(n, g, &mut state, &mut stack) {
                return Some(c);
            }
        }
    }
    None
}

#[test]
fn the_window_modules_import_each_other_without_a_cycle() {
    let g = graph();
    assert!(g.len() > 15, "found only {} ui modules", g.len());
    if let Some(c) = cycle(&g) {
        let names: Vec<String> = c.iter().map(|m| m.join("::")).collect();
        panic!("import cycle in ui/: {}", names.join(" → "));
    }
    // The leaves use nothing else of the window.
    for leaf in ["format", "colors", "shortcuts", "request"] {
        let m = vec!["ui".to_string(), leaf.to_string()];
        assert!(
            g.get(&m).is_some_and(BTreeSet::is_empty),
            "ui::{leaf} is meant to be a leaf but uses {:?}",
            g.get(&m)
        );
    }
    // The state knows nothing of the views, the viewport, the scene or the app.
    for (m, deps) in &g {
        if m.get(1).is_some_and(|s| s == "state") {
            for d in deps {
                let top = d.get(1).map(String::as_str).unwrap_or("");
                assert!(
                    ["state", "format", "request"].contains(&top),
                    "{} uses {}",
                    m.join("::"),
                    d.join("::")
                );
            }
        }
    }
}

#[test]
fn the_cycle_check_finds_a_cycle() {
    let a = vec!["ui".to_string(), "a".to_string()];
    let b = vec!["ui".to_string(), "b".to_string()];
    let g = BTreeMap::from([
        (a.clone(), BTreeSet::from([b.clone()])),
        (b.clone(), BTreeSet::from([a.clone()])),
    ]);
    assert!(cycle(&g).is_some());
    let modules = BTreeSet::from([a.clone(), b.clone(), vec!["ui".to_string()]]);
    assert_eq!(resolve(&a, "super::b::Thing", &modules), Some(b.clone()));
    assert_eq!(resolve(&a, "crate::ui::b", &modules), Some(b));
    assert_eq!(
        paths("use super::super::{colors::WARN, format::um};"),
        vec![
            "super::super::colors::WARN".to_string(),
            "super::super::format::um".to_string(),
            "super::super".to_string()
        ]
    );
}

fn files_mentioning(dir: &str, needle: &str) -> Vec<PathBuf> {
    let mut files = Vec::new();
    rust_files(&Path::new(env!("CARGO_MANIFEST_DIR")).join(dir), &mut files);
    files
        .into_iter()
        .filter(|f| {
            code(f)
                .lines()
                .any(|l| !l.trim_start().starts_with("//") && l.contains(needle))
        })
        .collect()
}

#[test]
fn the_state_and_the_renderer_have_no_egui() {
    for dir in ["src/ui/state", "src/render"] {
        for needle in ["egui", "eframe"] {
            assert_eq!(
                files_mentioning(dir, needle),
                Vec::<PathBuf>::new(),
                "{dir}"
            );
        }
    }
}

#[test]
fn the_core_uses_no_gui_or_gpu_crate() {
    for dir in [
        "src/model",
        "src/calib",
        "src/sim",
        "src/io",
        "src/cmm",
        "src/analysis",
        "src/report",
    ] {
        for krate in ["egui", "eframe", "wgpu", "winit", "rfd", "glam"] {
            assert_eq!(
                files_mentioning(dir, &format!("{krate}::")),
                Vec::<PathBuf>::new(),
                "{dir} uses {krate}"
            );
        }
    }
}
