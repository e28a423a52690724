//! The estimator's import layers as ARCHITECTURE.md states them, checked against the code.
//!
//! ARCHITECTURE.md's table under "Which file owns what" gives each file of `src/estimator/`
//! a layer (its first column). A file may import only from its own layer or below, never
//! from the `mod.rs` of a folder it is in, and the imports form no circle, neither among the
//! files nor among the folders (with `rack/` using `aukf/`, `aukf/` may not use `rack/`).
//! The imports read are the `use` statements and the inline `crate::estimator::`, `super::`
//! and `self::` paths outside comments. Also: no file in `src/` is over [`MAX_LINES`] lines,
//! and the table lists every file of `src/estimator/` and no other.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::Path;

/// Longest file in `src/` (CONTRIBUTING.md: a file that needs more is two jobs).
const MAX_LINES: usize = 600;

/// A module path inside `src/estimator/` (`[]` is `mod.rs`, `["rack", "observer"]` is
/// `rack/observer.rs`).
type Module = Vec<String>;

/// One file of `src/estimator/`: its path there (`rack/observer.rs`) and its text.
struct File {
    path: String,
    text: String,
}

/// One import of one file: the file imported and the line that imports it.
#[derive(Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Import {
    from: String,
    to: String,
    line: usize,
}

fn module_of(path: &str) -> Module {
    let stem = path.strip_suffix(".rs").expect("a .rs file");
    let mut m: Module = stem.split('/').map(str::to_string).collect();
    if m.last().is_some_and(|s| s == "mod") {
        m.pop();
    }
    m
}

/// Expands `a::{b, c::{d, self}}` into `a::b`, `a::c::d`, `a::c`.
fn expand(tree: &str, prefix: &str, out: &mut Vec<String>) {
    let tree = tree.trim();
    let Some(open) = tree.find('{') else {
        let path = match (prefix.is_empty(), tree) {
            (_, "self") => prefix.to_string(),
            (true, _) => tree.to_string(),
            (false, _) => format!("{prefix}::{tree}"),
        };
        // `x as y` imports x.
        out.push(path.split(" as ").next().unwrap_or("").trim().to_string());
        return;
    };
    let head = tree[..open].trim_end_matches("::").trim();
    let prefix = match (prefix.is_empty(), head.is_empty()) {
        (_, true) => prefix.to_string(),
        (true, false) => head.to_string(),
        (false, false) => format!("{prefix}::{head}"),
    };
    let inner = &tree[open + 1..tree.rfind('}').expect("a closing brace")];
    let (mut depth, mut start) = (0, 0);
    for (i, c) in inner.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                expand(&inner[start..i], &prefix, out);
                start = i + 1;
            }
            _ => {}
        }
    }
    if !inner[start..].trim().is_empty() {
        expand(&inner[start..], &prefix, out);
    }
}

/// The module `path` names from inside module `base`, if it is one of `modules` (the longest
/// prefix that is); `Err` for a path that leaves the estimator for the FMI boundary.
fn resolve(
    base: &[String],
    path: &str,
    modules: &BTreeSet<Module>,
) -> Result<Option<Module>, String> {
    let segs: Vec<&str> = path.split("::").map(str::trim).collect();
    let mut abs: Module = match segs[0] {
        "crate" => match segs.get(1) {
            Some(&"estimator") => segs[2..].iter().map(|s| s.to_string()).collect(),
            Some(&"fmi2") => return Err(format!("`{path}`: the estimator knows nothing of FMI")),
            _ => return Ok(None),
        },
        "super" | "self" => {
            let mut m = base.to_vec();
            let mut rest = &segs[..];
            while let Some((&first, tail)) = rest.split_first() {
                match first {
                    "super" if m.is_empty() => return Ok(None),
                    "super" => {
                        m.pop();
                    }
                    "self" => {}
                    _ => break,
                }
                rest = tail;
            }
            m.extend(rest.iter().map(|s| s.to_string()));
            m
        }
        first => {
            let mut child = base.to_vec();
            child.push(first.to_string());
            if !modules.contains(&child) {
                return Ok(None);
            }
            let mut m = base.to_vec();
            m.extend(segs.iter().map(|s| s.to_string()));
            m
        }
    };
    while !abs.is_empty() && !modules.contains(&abs) {
        abs.pop();
    }
    Ok(Some(abs).filter(|m| modules.contains(m)))
}

/// Paths of the form `crate::…`, `super::…` or `self::…` in one line of code.
fn inline_paths(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    let ident = |b: u8| b.is_ascii_alphanumeric() || b == b'_';
    let mut i = 0;
    while i < code.len() {
        let starts = ["crate::", "super::", "self::"]
            .iter()
            .any(|s| bytes[i..].starts_with(s.as_bytes()));
        let boundary = i == 0 || !(ident(bytes[i - 1]) || bytes[i - 1] == b':');
        if starts && boundary {
            let mut j = i;
            while j < code.len() && (ident(bytes[j]) || bytes[j..].starts_with(b"::")) {
                j += if bytes[j] == b':' { 2 } else { 1 };
            }
            out.push(code[i..j].trim_end_matches("::").to_string());
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

/// Every import of every file, and the errors met on the way (a path into the FMI boundary).
fn imports(files: &[File]) -> (Vec<Import>, Vec<String>) {
    let modules: BTreeSet<Module> = files.iter().map(|f| module_of(&f.path)).collect();
    let path_of: BTreeMap<Module, &str> = files
        .iter()
        .map(|f| (module_of(&f.path), f.path.as_str()))
        .collect();
    let (mut found, mut errors) = (Vec::new(), Vec::new());
    for f in files {
        let own = module_of(&f.path);
        // An inline module (`mod tests {`) opens at column 0 and closes at a `}` there.
        let mut inline: Option<String> = None;
        let mut statement: Option<(usize, String)> = None;
        for (n, raw) in f.text.lines().enumerate() {
            let code = raw.split("//").next().unwrap_or("");
            let trimmed = code.trim();
            if let Some(name) = code
                .strip_prefix("mod ")
                .and_then(|r| r.strip_suffix('{'))
                .map(str::trim)
            {
                inline = Some(name.to_string());
                continue;
            }
            if inline.is_some() && code.starts_with('}') {
                inline = None;
                continue;
            }
            let mut base = own.clone();
            base.extend(inline.clone());
            let mut paths = Vec::new();
            let is_use = ["use ", "pub use ", "pub(crate) use ", "pub(super) use "]
                .iter()
                .any(|p| trimmed.starts_with(p));
            if is_use || statement.is_some() {
                let (line, mut text) = statement.take().unwrap_or((n + 1, String::new()));
                text.push_str(trimmed);
                text.push(' ');
                if !trimmed.ends_with(';') {
                    statement = Some((line, text));
                    continue;
                }
                let tree = text.trim().trim_end_matches(';');
                let tree = tree[tree.find("use ").expect("a use") + 4..].to_string();
                let mut expanded = Vec::new();
                expand(&tree, "", &mut expanded);
                paths.extend(expanded.into_iter().map(|p| (line, p)));
            } else {
                paths.extend(inline_paths(code).into_iter().map(|p| (n + 1, p)));
            }
            for (line, path) in paths {
                match resolve(&base, path.trim_end_matches("::*"), &modules) {
                    Ok(Some(target)) if target != own => found.push(Import {
                        from: f.path.clone(),
                        to: path_of[&target].to_string(),
                        line,
                    }),
                    Ok(_) => {}
                    Err(e) => errors.push(format!("{}:{line}: {e}", f.path)),
                }
            }
        }
    }
    // One statement naming a module and an item of it is one import.
    found.sort();
    found.dedup();
    (found, errors)
}

/// The folder a file is in (`""` for the estimator's own).
fn folder(path: &str) -> &str {
    path.rfind('/').map_or("", |i| &path[..i])
}

/// Every circle among `edges` (node → nodes), each as its nodes in order.
fn circles(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    fn visit(
        node: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        stack: &mut Vec<String>,
        done: &mut BTreeSet<String>,
        out: &mut Vec<Vec<String>>,
    ) {
        if let Some(at) = stack.iter().position(|n| n == node) {
            out.push(stack[at..].to_vec());
            return;
        }
        if !done.insert(node.to_string()) {
            return;
        }
        stack.push(node.to_string());
        for next in edges.get(node).into_iter().flatten() {
            visit(next, edges, stack, done, out);
        }
        stack.pop();
    }
    let (mut out, mut done) = (Vec::new(), BTreeSet::new());
    for node in edges.keys() {
        visit(node, edges, &mut Vec::new(), &mut done, &mut out);
    }
    out
}

/// Everything wrong with `files` against `layers` (file → layer): imports against the layer
/// order or into an enclosing folder's `mod.rs`, circles of files and of folders, and table
/// rows without a file or files without a row.
fn violations(files: &[File], layers: &BTreeMap<String, u32>) -> Vec<String> {
    let (found, mut out) = imports(files);
    for f in files {
        if !layers.contains_key(&f.path) {
            out.push(format!("{}: not in ARCHITECTURE.md's layer table", f.path));
        }
    }
    for path in layers.keys() {
        if !files.iter().any(|f| &f.path == path) {
            out.push(format!(
                "ARCHITECTURE.md lists {path}, which does not exist"
            ));
        }
    }
    let mut file_edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    // Folder circles per enclosing folder: the units are that folder's entries.
    let mut unit_edges: BTreeMap<String, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
    for i in &found {
        let (from, to) = (layers.get(&i.from), layers.get(&i.to));
        if let (Some(from), Some(to)) = (from, to) {
            if to > from {
                out.push(format!(
                    "{}:{}: imports {} (layer {to}) from layer {from}",
                    i.from, i.line, i.to
                ));
            }
        }
        let enclosing = match folder(&i.to) {
            "" => String::new(),
            f => format!("{f}/"),
        };
        if i.to.ends_with("mod.rs") && i.from.starts_with(&enclosing) {
            out.push(format!(
                "{}:{}: imports {}, its own folder's mod.rs",
                i.from, i.line, i.to
            ));
        }
        file_edges
            .entry(i.from.clone())
            .or_default()
            .insert(i.to.clone());
        let (a, b): (Vec<&str>, Vec<&str>) =
            (i.from.split('/').collect(), i.to.split('/').collect());
        let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
        if common + 1 < a.len() || common + 1 < b.len() {
            let scope = a[..common].join("/");
            unit_edges
                .entry(scope)
                .or_default()
                .entry(a[common].to_string())
                .or_default()
                .insert(b[common].to_string());
        }
    }
    for c in circles(&file_edges) {
        out.push(format!("import circle of files: {}", c.join(" -> ")));
    }
    for (scope, edges) in &unit_edges {
        for c in circles(edges) {
            let names: Vec<String> = c
                .iter()
                .map(|u| match scope.as_str() {
                    "" => u.clone(),
                    s => format!("{s}/{u}"),
                })
                .collect();
            out.push(format!("import circle of folders: {}", names.join(" -> ")));
        }
    }
    out
}

/// Files of `text` over [`MAX_LINES`] lines.
fn too_long<'a>(files: impl IntoIterator<Item = (&'a str, &'a str)>) -> Vec<String> {
    files
        .into_iter()
        .filter(|(_, text)| text.lines().count() > MAX_LINES)
        .map(|(path, text)| format!("{path}: {} lines", text.lines().count()))
        .collect()
}

/// The layer table of ARCHITECTURE.md: the rows whose file is in `src/estimator/`.
fn layer_table(doc: &str) -> BTreeMap<String, u32> {
    let mut out = BTreeMap::new();
    for line in doc.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() < 4 {
            continue;
        }
        let (Ok(layer), Some(path)) = (
            cells[1].parse::<u32>(),
            cells[2]
                .strip_prefix("`src/estimator/")
                .and_then(|p| p.strip_suffix('`')),
        ) else {
            continue;
        };
        out.insert(path.to_string(), layer);
    }
    out
}

fn read_tree(root: &Path, dir: &Path, out: &mut Vec<File>) {
    for entry in fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            read_tree(root, &path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(File {
                path: path.strip_prefix(root).unwrap().display().to_string(),
                text: fs::read_to_string(&path).unwrap(),
            });
        }
    }
}

fn manifest() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_estimator_imports_follow_the_layers_of_architecture_md() {
    let doc = fs::read_to_string(manifest().join("ARCHITECTURE.md")).unwrap();
    let layers = layer_table(&doc);
    assert!(layers.len() >= 20, "only {} layer rows found", layers.len());
    let root = manifest().join("src/estimator");
    let mut files = Vec::new();
    read_tree(&root, &root, &mut files);
    let (found, _) = imports(&files);
    // The scan sees the imports: every file but the lowest uses another.
    assert!(found.len() >= 50, "only {} imports found", found.len());
    let v = violations(&files, &layers);
    assert!(v.is_empty(), "{}", v.join("\n"));
}

#[test]
fn no_file_in_src_is_over_the_line_limit() {
    let root = manifest().join("src");
    let mut files = Vec::new();
    read_tree(&root, &root, &mut files);
    assert!(files.len() >= 30, "only {} files found", files.len());
    let long = too_long(files.iter().map(|f| (f.path.as_str(), f.text.as_str())));
    assert!(long.is_empty(), "{}", long.join("\n"));
}

fn synthetic(files: &[(&str, &str)]) -> Vec<File> {
    files
        .iter()
        .map(|(path, text)| File {
            path: path.to_string(),
            text: text.to_string(),
        })
        .collect()
}

fn layers(rows: &[(&str, u32)]) -> BTreeMap<String, u32> {
    rows.iter().map(|(p, l)| (p.to_string(), *l)).collect()
}

#[test]
fn the_checker_passes_imports_down_the_layers() {
    let files = synthetic(&[
        ("mod.rs", "pub mod low;\npub mod high;\nuse high::Thing;\n"),
        ("low.rs", "pub struct Base;\n"),
        (
            "high.rs",
            "use super::{\n    low::{self, Base},\n};\nfn f() { super::low::g(); }\n",
        ),
    ]);
    let rows = layers(&[("low.rs", 1), ("high.rs", 2), ("mod.rs", 3)]);
    let (found, _) = imports(&files);
    assert_eq!(found.len(), 3, "{found:?}");
    assert_eq!(violations(&files, &rows), Vec::<String>::new());
}

#[test]
fn the_checker_flags_an_upward_import_and_one_from_mod_rs() {
    let files = synthetic(&[
        ("mod.rs", "pub mod low;\npub mod high;\npub mod x;\n"),
        ("low.rs", "// use super::high::Thing; is a comment\nfn f() {\n    crate::estimator::high::g();\n}\n"),
        ("high.rs", "pub fn g() {}\n"),
        ("x/mod.rs", "pub mod a;\npub struct Top;\n"),
        ("x/a.rs", "use super::Top;\n"),
    ]);
    let rows = layers(&[
        ("low.rs", 1),
        ("high.rs", 2),
        ("x/a.rs", 1),
        ("x/mod.rs", 1),
        ("mod.rs", 3),
    ]);
    let v = violations(&files, &rows);
    assert_eq!(v.len(), 2, "{v:?}");
    assert!(
        v[0].starts_with("low.rs:3: imports high.rs (layer 2) from layer 1"),
        "{v:?}"
    );
    assert!(
        v[1].starts_with("x/a.rs:1: imports x/mod.rs, its own folder's mod.rs"),
        "{v:?}"
    );
}

#[test]
fn the_checker_flags_a_circle_of_files_and_of_folders() {
    // a <-> b within one layer; p/one.rs -> q/two.rs and q/three.rs -> p/four.rs: no file
    // circle, but p/ and q/ use each other.
    let files = synthetic(&[
        ("a.rs", "use super::b::B;\npub struct A;\n"),
        ("b.rs", "use super::a::A;\npub struct B;\n"),
        ("p/mod.rs", "pub mod one;\npub mod four;\n"),
        ("p/one.rs", "use crate::estimator::q::two::Two;\n"),
        ("p/four.rs", "pub struct Four;\n"),
        ("q/mod.rs", "pub mod two;\npub mod three;\n"),
        ("q/two.rs", "pub struct Two;\n"),
        ("q/three.rs", "use crate::estimator::p::four::Four;\n"),
    ]);
    let rows = layers(&[
        ("a.rs", 1),
        ("b.rs", 1),
        ("p/mod.rs", 1),
        ("p/one.rs", 1),
        ("p/four.rs", 1),
        ("q/mod.rs", 1),
        ("q/two.rs", 1),
        ("q/three.rs", 1),
    ]);
    let v = violations(&files, &rows);
    assert_eq!(
        v,
        [
            "import circle of files: a.rs -> b.rs",
            "import circle of folders: p -> q",
        ],
        "{v:?}"
    );
}

#[test]
fn the_checker_flags_an_unlisted_file_a_long_file_and_a_path_into_fmi2() {
    let files = synthetic(&[("a.rs", "use crate::fmi2::api;\n"), ("b.rs", "")]);
    let v = violations(&files, &layers(&[("a.rs", 1), ("gone.rs", 1)]));
    assert_eq!(v.len(), 3, "{v:?}");
    assert!(v[0].contains("the estimator knows nothing of FMI"), "{v:?}");
    assert!(v[1].starts_with("b.rs: not in ARCHITECTURE.md"), "{v:?}");
    assert!(v[2].contains("lists gone.rs"), "{v:?}");
    let long = "x\n".repeat(MAX_LINES + 1);
    let exact = "x\n".repeat(MAX_LINES);
    assert_eq!(
        too_long([("long.rs", long.as_str()), ("ok.rs", exact.as_str())]),
        ["long.rs: 601 lines"]
    );
}

#[test]
fn the_layer_table_is_read_from_its_rows() {
    let doc = "| layer | file | owns |\n|---|---|---|\n| 2 | `src/estimator/rack/mu.rs` | the rack μ |\n| | `src/fmi2/api.rs` | C |\n";
    assert_eq!(layer_table(doc), layers(&[("rack/mu.rs", 2)]));
}
