//! The layering rules of ARCHITECTURE.md, checked on the source of the whole of `src/`: no
//! import cycle between modules (beyond the known ones listed here, each with its reason),
//! every use between top-level modules allowed by the layer table of ARCHITECTURE.md
//! ("Which layer may use which"), the window's leaves and state kept apart from its views,
//! no egui in `ui/state/` or `render/`, and no GUI or GPU crate in the core. Reads the files;
//! builds nothing.
//!
//! A module is a file or a directory module (`mod.rs`). `A → B` when A's code, outside its
//! `#[cfg(test)]` items, comments and strings, names a path that resolves to B: `crate::…`,
//! `super::…`, `self::…`, `hexcal::…` in the binary, a child module by its name, or a name
//! a `use` brought in. A path that goes through a module to a name that module imports (a
//! `pub use` re-export, say) is followed to where the name comes from, so `super::Pose` in
//! `model::robot` is a use of `model::pose`, not of `model`. Declaring a child (`mod x;`) is
//! no use; a parent that uses its child is fine as long as the child does not use it back.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A module: the crate (`hexcal` for the library, `main` for the binary) and the path in it.
type Module = Vec<String>;
type Graph = BTreeMap<Module, BTreeSet<Module>>;

const LIB: &str = "hexcal";
const BIN: &str = "main";

/// Cycles in today's code, each a strongly connected component of the graph with the
/// reason it is tolerated (none is left: the report's was the last). A component found must
/// lie inside one of these; one not found any more must be taken off the list.
const KNOWN_CYCLES: &[(&[&str], &str)] = &[];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// `src/ui/state/jog.rs` → `[hexcal, ui, state, jog]`; `src/ui/state/mod.rs` →
/// `[hexcal, ui, state]`; `src/main.rs` and `src/cli/…` belong to the binary.
fn module_of(src: &Path, file: &Path) -> Module {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut m: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if m.last().is_some_and(|l| l == "mod") {
        m.pop();
    }
    match m.first().map(String::as_str) {
        Some("lib") if m.len() == 1 => vec![LIB.to_string()],
        Some("main") if m.len() == 1 => vec![BIN.to_string()],
        Some("cli") => [vec![BIN.to_string()], m].concat(),
        _ => [vec![LIB.to_string()], m].concat(),
    }
}

/// How a module is written in messages and in the tables: `io::features`, `cli::plan`, and
/// the crate roots as `hexcal` and `main`.
fn name(m: &Module) -> String {
    if m.len() == 1 {
        m[0].clone()
    } else {
        m[1..].join("::")
    }
}

/// The top-level module a module belongs to: its layer.
fn layer(m: &Module) -> &str {
    m.get(1).unwrap_or(&m[0])
}

/// The text with comments and the contents of string and character literals blanked, so
/// that neither a path in a doc comment nor one in a message counts as a use.
fn strip_comments_and_literals(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < c.len() {
        let at = |k: usize| c.get(k).copied();
        let prev_ident = i > 0 && ident(c[i - 1]);
        if c[i] == '/' && at(i + 1) == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && at(i + 1) == Some('*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && at(i + 1) == Some('*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && at(i + 1) == Some('/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if !prev_ident && (c[i] == 'r' || (c[i] == 'b' && at(i + 1) == Some('r'))) && {
            let j = if c[i] == 'r' { i + 1 } else { i + 2 };
            let hashes = c[j..].iter().take_while(|&&h| h == '#').count();
            at(j + hashes) == Some('"')
        } {
            let j = if c[i] == 'r' { i + 1 } else { i + 2 };
            let hashes = c[j..].iter().take_while(|&&h| h == '#').count();
            let mut k = j + hashes + 1;
            while k < c.len()
                && !(c[k] == '"'
                    && c[k + 1..]
                        .iter()
                        .take(hashes)
                        .filter(|&&h| h == '#')
                        .count()
                        == hashes)
            {
                k += 1;
            }
            out.push_str("\"\"");
            i = k + 1 + hashes;
        } else if c[i] == '"' {
            let mut k = i + 1;
            while k < c.len() && c[k] != '"' {
                k += if c[k] == '\\' { 2 } else { 1 };
            }
            out.push_str("\"\"");
            i = k + 1;
        } else if c[i] == '\'' && at(i + 1) == Some('\\') {
            let mut k = i + 3;
            while k < c.len() && c[k] != '\'' {
                k += 1;
            }
            out.push_str("' '");
            i = k + 1;
        } else if c[i] == '\'' && at(i + 2) == Some('\'') {
            out.push_str("' '");
            i += 3;
        } else {
            // A lifetime's quote, or any other character.
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// The text without its `#[cfg(test)]` items (unit tests and their helpers use whatever
/// they test, which is no dependency of the module).
fn strip_test_items(text: &str) -> String {
    let mut out = text.to_string();
    while let Some(start) = out.find("#[cfg(test)]") {
        let bytes = out.as_bytes();
        let mut k = start + "#[cfg(test)]".len();
        let mut depth = 0i32;
        let end = loop {
            match bytes.get(k) {
                None => break out.len(),
                Some(b'(' | b'[') => depth += 1,
                Some(b')' | b']') => depth -= 1,
                Some(b';') if depth == 0 => break k + 1,
                Some(b'{') if depth == 0 => {
                    let mut braces = 0;
                    while let Some(&b) = bytes.get(k) {
                        braces += i32::from(b == b'{') - i32::from(b == b'}');
                        k += 1;
                        if braces == 0 {
                            break;
                        }
                    }
                    break k;
                }
                _ => {}
            }
            k += 1;
        };
        out.replace_range(start..end, "");
    }
    out
}

/// The code of a file that can name other modules.
fn code(file: &Path) -> String {
    strip_test_items(&strip_comments_and_literals(
        &std::fs::read_to_string(file).unwrap(),
    ))
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Id(String),
    /// `::`
    Sep,
    P(char),
}

fn tokens(code: &str) -> Vec<Tok> {
    let c: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < c.len() {
        let ch = c[i];
        if ch.is_whitespace() {
            i += 1;
        } else if ch.is_alphanumeric() || ch == '_' {
            let start = i;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            if ch.is_ascii_digit() {
                out.push(Tok::P('0'));
            } else {
                out.push(Tok::Id(c[start..i].iter().collect()));
            }
        } else if ch == ':' && c.get(i + 1) == Some(&':') {
            out.push(Tok::Sep);
            i += 2;
        } else {
            out.push(Tok::P(ch));
            i += 1;
        }
    }
    out
}

/// One leaf of a `use` tree: its full path and the name it binds (`None` for a glob).
type UseLeaf = (Vec<String>, Option<String>);

/// Reads one `use` tree from `t[*i]` on, groups nested to any depth.
fn use_tree(t: &[Tok], i: &mut usize, mut prefix: Vec<String>, out: &mut Vec<UseLeaf>) {
    loop {
        match t.get(*i) {
            Some(Tok::Sep) => *i += 1,
            Some(Tok::Id(s)) => {
                prefix.push(s.clone());
                *i += 1;
                if t.get(*i) == Some(&Tok::Sep) {
                    *i += 1;
                    continue;
                }
                let mut bound = prefix.last().cloned();
                if t.get(*i) == Some(&Tok::Id("as".into())) {
                    *i += 1;
                    if let Some(Tok::Id(a)) = t.get(*i) {
                        bound = Some(a.clone());
                        *i += 1;
                    }
                }
                if prefix.last().is_some_and(|l| l == "self") {
                    prefix.pop();
                    if bound.as_deref() == Some("self") {
                        bound = prefix.last().cloned();
                    }
                }
                out.push((prefix, bound));
                return;
            }
            Some(Tok::P('*')) => {
                *i += 1;
                out.push((prefix, None));
                return;
            }
            Some(Tok::P('{')) => {
                *i += 1;
                loop {
                    match t.get(*i) {
                        None => return,
                        Some(Tok::P('}')) => {
                            *i += 1;
                            return;
                        }
                        Some(Tok::P(',')) => *i += 1,
                        _ => {
                            let before = *i;
                            use_tree(t, i, prefix.clone(), out);
                            if *i == before {
                                *i += 1;
                            }
                        }
                    }
                }
            }
            _ => return,
        }
    }
}

/// What one file names: the leaves of its `use` declarations, and every other path of two
/// or more segments (`a::b…`, which is how a module is named in code).
#[derive(Debug, Default)]
struct Names {
    uses: Vec<UseLeaf>,
    paths: Vec<Vec<String>>,
}

fn names(code: &str) -> Names {
    let t = tokens(code);
    let mut n = Names::default();
    let mut i = 0;
    while i < t.len() {
        let after_sep_or_dot = i > 0 && matches!(t[i - 1], Tok::Sep | Tok::P('.'));
        match &t[i] {
            Tok::Id(s) if s == "use" && !after_sep_or_dot => {
                i += 1;
                use_tree(&t, &mut i, Vec::new(), &mut n.uses);
            }
            // The name after `mod` declares a child.
            Tok::Id(s) if s == "mod" => i += 2,
            Tok::Id(first) if !after_sep_or_dot => {
                let mut segs = vec![first.clone()];
                i += 1;
                while let (Some(Tok::Sep), Some(Tok::Id(s))) = (t.get(i), t.get(i + 1)) {
                    segs.push(s.clone());
                    i += 2;
                }
                if segs.len() >= 2 {
                    n.paths.push(segs);
                }
            }
            _ => i += 1,
        }
    }
    n
}

/// The sources read: each module's names, and the names each module imports.
struct Crate {
    modules: BTreeMap<Module, Names>,
    /// Per module, what each name a `use` binds stands for (`None`: outside the crates).
    imports: BTreeMap<Module, BTreeMap<String, Option<Vec<String>>>>,
}

impl Crate {
    fn read(src: &Path) -> Crate {
        let mut files = Vec::new();
        rust_files(src, &mut files);
        let modules: BTreeMap<Module, Names> = files
            .iter()
            .map(|f| (module_of(src, f), names(&code(f))))
            .collect();
        Crate::new(modules)
    }

    fn new(modules: BTreeMap<Module, Names>) -> Crate {
        let mut c = Crate {
            modules,
            imports: BTreeMap::new(),
        };
        for m in c.modules.keys() {
            let mut imports = BTreeMap::new();
            for (path, bound) in &c.modules[m].uses {
                if let Some(b) = bound {
                    imports.insert(b.clone(), c.absolute(m, path, &BTreeMap::new()));
                }
            }
            // A second pass for names imported through names imported above (`use x; use x::y`).
            let again: BTreeMap<String, Option<Vec<String>>> = c.modules[m]
                .uses
                .iter()
                .filter_map(|(path, bound)| Some((bound.clone()?, c.absolute(m, path, &imports))))
                .collect();
            c.imports.insert(m.clone(), again);
        }
        c
    }

    /// The path from the crate's root, or `None` for a path outside both crates.
    fn absolute(
        &self,
        from: &Module,
        path: &[String],
        imports: &BTreeMap<String, Option<Vec<String>>>,
    ) -> Option<Vec<String>> {
        let first = path.first()?;
        let (base, rest): (Vec<String>, &[String]) = match first.as_str() {
            "crate" => (vec![from[0].clone()], &path[1..]),
            "hexcal" if from[0] == BIN => (vec![LIB.to_string()], &path[1..]),
            "self" => (from.clone(), &path[1..]),
            "super" => {
                let mut cur = from.clone();
                let supers = path.iter().take_while(|s| *s == "super").count();
                for _ in 0..supers {
                    cur.pop();
                }
                if cur.is_empty() {
                    return None;
                }
                (cur, &path[supers..])
            }
            s => {
                let child = [from.clone(), vec![s.to_string()]].concat();
                if self.modules.contains_key(&child) {
                    (child, &path[1..])
                } else {
                    (imports.get(s).cloned()??, &path[1..])
                }
            }
        };
        Some([base, rest.to_vec()].concat())
    }

    /// The module a path from the root names: the longest prefix that is a module, or, when
    /// the next name is one that module imports, the module that name comes from.
    fn target(&self, path: &[String], depth: usize) -> Option<Module> {
        let k = (1..=path.len())
            .rev()
            .find(|&k| self.modules.contains_key(&path[..k]))?;
        let m = path[..k].to_vec();
        if depth < 8
            && let Some(next) = path.get(k)
            && let Some(imported) = self.imports.get(&m).and_then(|i| i.get(next))
        {
            let rest = &path[k + 1..];
            return imported
                .as_ref()
                .and_then(|p| self.target(&[p.clone(), rest.to_vec()].concat(), depth + 1));
        }
        Some(m)
    }

    fn graph(&self) -> Graph {
        let mut g = Graph::new();
        for (m, n) in &self.modules {
            let imports = &self.imports[m];
            let named = n
                .uses
                .iter()
                .map(|(p, _)| p)
                .chain(&n.paths)
                .filter_map(|p| self.absolute(m, p, imports))
                .filter_map(|p| self.target(&p, 0))
                .filter(|d| d != m)
                .collect();
            g.insert(m.clone(), named);
        }
        g
    }
}

/// The strongly connected components of more than one module (Tarjan).
fn cycles(g: &Graph) -> Vec<BTreeSet<Module>> {
    struct Tarjan<'a> {
        g: &'a Graph,
        index: BTreeMap<&'a Module, usize>,
        low: BTreeMap<&'a Module, usize>,
        stack: Vec<&'a Module>,
        on_stack: BTreeSet<&'a Module>,
        out: Vec<BTreeSet<Module>>,
    }
    impl<'a> Tarjan<'a> {
        fn visit(&mut self, v: &'a Module) {
            let i = self.index.len();
            self.index.insert(v, i);
            self.low.insert(v, i);
            self.stack.push(v);
            self.on_stack.insert(v);
            for w in self.g.get(v).into_iter().flatten() {
                if !self.index.contains_key(w) {
                    self.visit(w);
                    let lw = self.low[w];
                    let lv = self.low.get_mut(v).unwrap();
                    *lv = (*lv).min(lw);
                } else if self.on_stack.contains(w) {
                    let iw = self.index[w];
                    let lv = self.low.get_mut(v).unwrap();
                    *lv = (*lv).min(iw);
                }
            }
            if self.low[v] == self.index[v] {
                let mut scc = BTreeSet::new();
                while let Some(w) = self.stack.pop() {
                    self.on_stack.remove(w);
                    scc.insert(w.clone());
                    if w == v {
                        break;
                    }
                }
                if scc.len() > 1 {
                    self.out.push(scc);
                }
            }
        }
    }
    let mut t = Tarjan {
        g,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in g.keys() {
        if !t.index.contains_key(v) {
            t.visit(v);
        }
    }
    t.out
}

/// The uses inside one component, for the message.
fn describe(scc: &BTreeSet<Module>, g: &Graph) -> String {
    let mut edges = Vec::new();
    for a in scc {
        for b in g[a].intersection(scc) {
            edges.push(format!("{} → {}", name(a), name(b)));
        }
    }
    edges.join(", ")
}

fn source_graph() -> Graph {
    Crate::read(&root().join("src")).graph()
}

/// The table under "Which layer may use which" in ARCHITECTURE.md: layer → the layers it
/// may use.
fn layer_table() -> BTreeMap<String, BTreeSet<String>> {
    let doc = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    let section = doc
        .split("\n## ")
        .find(|s| s.starts_with("Which layer may use which"))
        .expect("ARCHITECTURE.md has a section \"Which layer may use which\"");
    let cells = |l: &str| -> Vec<String> {
        l.trim()
            .trim_matches('|')
            .split('|')
            .map(|c| c.trim().to_string())
            .collect()
    };
    let words = |cell: &str| -> BTreeSet<String> {
        cell.split(',')
            .map(|w| w.trim().trim_matches('`').to_string())
            .filter(|w| !w.is_empty() && w != "—")
            .collect()
    };
    let table: BTreeMap<String, BTreeSet<String>> = section
        .lines()
        .filter(|l| l.trim_start().starts_with('|'))
        .map(cells)
        .filter(|c| c.len() >= 2 && !c[0].starts_with('-') && c[0] != "layer")
        .map(|c| (c[0].trim_matches('`').to_string(), words(&c[1])))
        .collect();
    assert!(table.len() > 10, "the layer table has {} rows", table.len());
    table
}

#[test]
fn no_new_import_cycle_anywhere_in_src() {
    let g = source_graph();
    assert!(g.len() > 100, "found only {} modules", g.len());
    let known: Vec<BTreeSet<String>> = KNOWN_CYCLES
        .iter()
        .map(|(ms, _)| ms.iter().map(|m| m.to_string()).collect())
        .collect();
    let found = cycles(&g);
    let mut new = Vec::new();
    for scc in &found {
        let names: BTreeSet<String> = scc.iter().map(name).collect();
        if !known.iter().any(|k| names.is_subset(k)) {
            new.push(format!(
                "{{{}}}: {}",
                names.iter().cloned().collect::<Vec<_>>().join(", "),
                describe(scc, &g)
            ));
        }
    }
    assert!(new.is_empty(), "import cycles:\n  {}", new.join("\n  "));
    for k in &known {
        assert!(
            found
                .iter()
                .any(|scc| scc.iter().map(name).collect::<BTreeSet<_>>().is_subset(k)),
            "the known cycle {k:?} is gone: take it off KNOWN_CYCLES"
        );
    }
}

#[test]
fn every_layer_uses_only_what_the_table_allows() {
    let g = source_graph();
    let table = layer_table();
    let mut wrong = BTreeSet::new();
    for (m, deps) in &g {
        // The roots declare the modules; `main` runs `cli`.
        if m.len() == 1 {
            continue;
        }
        let from = layer(m);
        let Some(allowed) = table.get(from) else {
            wrong.insert(format!("{from} has no row in the table"));
            continue;
        };
        for d in deps {
            let to = layer(d);
            if d.len() > 1 && to != from && !allowed.contains(to) {
                wrong.insert(format!(
                    "{} uses {} ({from} may not use {to})",
                    name(m),
                    name(d)
                ));
            }
        }
    }
    for l in table.keys() {
        if !g.keys().any(|m| m.len() > 1 && layer(m) == l) {
            wrong.insert(format!("the table's {l} is no module of src/"));
        }
    }
    assert!(
        wrong.is_empty(),
        "against ARCHITECTURE.md's layer table:\n  {}",
        wrong.into_iter().collect::<Vec<_>>().join("\n  ")
    );
}

#[test]
fn the_window_leaves_and_state_stay_apart_from_the_views() {
    let g = source_graph();
    let ui = |m: &Module| m.len() > 2 && m[0] == LIB && m[1] == "ui";
    assert!(
        g.keys().filter(|m| ui(m)).count() > 15,
        "found too few ui modules"
    );
    // The leaves use nothing else of the window; the command table only the requests.
    for (leaf, allowed) in [
        ("format", &[][..]),
        ("colors", &[]),
        ("request", &[]),
        ("command", &["request"]),
    ] {
        let m = vec![LIB.to_string(), "ui".to_string(), leaf.to_string()];
        let inside: Vec<String> = g[&m]
            .iter()
            .filter(|d| ui(d) && !allowed.contains(&d[2].as_str()))
            .map(name)
            .collect();
        assert!(
            inside.is_empty(),
            "ui::{leaf} is meant to use no more of the window than {allowed:?} but uses {inside:?}"
        );
    }
    // The state knows nothing of the views, the viewport, the scene or the app.
    for (m, deps) in &g {
        if ui(m) && m[2] == "state" {
            for d in deps.iter().filter(|d| ui(d)) {
                assert!(
                    ["state", "format", "request"].contains(&d[2].as_str()),
                    "{} uses {}",
                    name(m),
                    name(d)
                );
            }
        }
    }
}

/// A crate made of files given as text, for the checks' own tests.
fn crate_of(files: &[(&str, &str)]) -> Crate {
    let src = Path::new("src");
    Crate::new(
        files
            .iter()
            .map(|(f, text)| {
                let code = strip_test_items(&strip_comments_and_literals(text));
                (module_of(src, &src.join(f)), names(&code))
            })
            .collect(),
    )
}

fn m(path: &str) -> Module {
    let mut v = vec![if path.starts_with("cli") { BIN } else { LIB }.to_string()];
    v.extend(path.split("::").filter(|s| !s.is_empty()).map(String::from));
    v
}

#[test]
fn the_checks_read_paths_as_the_compiler_does() {
    let c = crate_of(&[
        ("lib.rs", "pub mod a; pub mod model; pub mod io;"),
        (
            "model/mod.rs",
            "mod pose; mod robot; pub use pose::Pose; pub use robot::Robot;",
        ),
        ("model/pose.rs", "pub struct Pose;"),
        // Through the parent's re-export: a use of the sibling, not of the parent.
        ("model/robot.rs", "use super::Pose; pub struct Robot(Pose);"),
        (
            "io/mod.rs",
            "pub mod f; pub struct FileError; pub use f::read;",
        ),
        // The child uses what the parent defines, and the parent re-exports the child.
        ("io/f.rs", "use super::FileError; pub fn read() {}"),
        (
            "a.rs",
            "//! [crate::io::read] in a comment is no use\n\
             use crate::{model::{self, Robot as R}, io};\n\
             const S: &str = \"crate::io\";\n\
             pub(crate) fn f(_: model::Pose) { let _ = '\"'; io::f::read(); }\n\
             #[cfg(test)]\nmod tests { use crate::io::FileError; }",
        ),
        ("main.rs", "mod cli; fn main() { cli::run() }"),
        ("cli/mod.rs", "use hexcal::model::Robot; pub fn run() {}"),
    ]);
    let g = c.graph();
    assert_eq!(g[&m("model::robot")], BTreeSet::from([m("model::pose")]));
    assert_eq!(
        g[&m("a")],
        BTreeSet::from([
            m("model"),
            m("model::pose"),
            m("model::robot"),
            m("io"),
            m("io::f")
        ])
    );
    assert_eq!(g[&m("cli")], BTreeSet::from([m("model::robot")]));
    assert_eq!(g[&vec![BIN.to_string()]], BTreeSet::from([m("cli")]));
    assert_eq!(g[&m("")], BTreeSet::new(), "declarations only");
    let found = cycles(&g);
    assert_eq!(found, vec![BTreeSet::from([m("io"), m("io::f")])]);
}

#[test]
fn use_trees_nest() {
    let mut out = Vec::new();
    let t = tokens("crate::{a::{self, b as c}, d::*, e};");
    use_tree(&t, &mut 0, Vec::new(), &mut out);
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    assert_eq!(
        out,
        vec![
            (s(&["crate", "a"]), Some("a".to_string())),
            (s(&["crate", "a", "b"]), Some("c".to_string())),
            (s(&["crate", "d"]), None),
            (s(&["crate", "e"]), Some("e".to_string())),
        ]
    );
    assert_eq!(
        strip_comments_and_literals("a /* b /* c */ d */ r#\"x\"y\"# 'l: b'q' \"\\\"\" e"),
        "a   \"\" 'l: b' ' \"\" e"
    );
}

/// The files of `dir` whose code (no comments, strings or tests) contains `needle`.
fn files_mentioning(dir: &str, needle: &str) -> Vec<PathBuf> {
    let mut files = Vec::new();
    rust_files(&root().join(dir), &mut files);
    files
        .into_iter()
        .filter(|f| code(f).contains(needle))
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
        "src/present",
        "src/report",
        "src/measure",
        "src/ippdme",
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

/// Prints the graph between top-level modules and every component, to write the table from:
/// `cargo test --test core architecture:: -- --ignored --nocapture`.
#[test]
#[ignore]
fn print_the_layers() {
    let g = source_graph();
    let mut layers: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (m, deps) in &g {
        if m.len() == 1 {
            continue;
        }
        let e = layers.entry(layer(m).to_string()).or_default();
        e.extend(
            deps.iter()
                .filter(|d| d.len() > 1 && layer(d) != layer(m))
                .map(|d| layer(d).to_string()),
        );
    }
    for (l, deps) in &layers {
        println!(
            "{l}: {}",
            deps.iter().cloned().collect::<Vec<_>>().join(", ")
        );
    }
    for scc in cycles(&g) {
        println!("cycle: {}", describe(&scc, &g));
    }
}
