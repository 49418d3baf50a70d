//! The workspace's module structure, checked from its source. In every crate (proto, worker,
//! runfile, plot, coordinator) no two modules use each other, directly or around a loop, and neither do
//! its top-level folders. In the coordinator, a module may use modules of its own layer or of
//! the layers below, never of a layer above. The layers, top to bottom
//! (docs/architecture.md#the-coordinators-layers):
//!
//! | layer | folders |
//! | --- | --- |
//! | 3 | `cli/` |
//! | 2 | `ops/` |
//! | 1 | `runtime/` |
//!
//! (The run file and its domain types are the `runfile` crate below the coordinator.)
//!
//! A module's uses are read from its text: every `crate::…`, `super::…` and `self::…` path,
//! and every path through a child module it declares (`mod engine;` then `engine::Engine`), in
//! `use`, `pub use`, grouped and nested imports and expressions alike, outside comments and
//! outside its `#[cfg(test)] mod …` blocks (tests may use anything); each is resolved to the
//! file that defines the longest prefix of the path. A child's use of its parent counts (the
//! parent's shared items belong in a leaf module both use), a parent's declaration of its
//! children does not.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const LAYERS: &[(&str, u8)] = &[("cli", 3), ("ops", 2), ("runtime", 1)];

/// A source file and its module path (`ops/report/mod.rs` → `["ops", "report"]`).
struct Module {
    file: String,
    path: Vec<String>,
    text: String,
}

fn modules(src: &Path) -> Vec<Module> {
    let mut out = Vec::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                if p.file_name().unwrap() != "bin" {
                    stack.push(p);
                }
                continue;
            }
            if p.extension().and_then(|e| e.to_str()) != Some("rs") {
                continue;
            }
            let rel = p.strip_prefix(src).unwrap().to_path_buf();
            let mut path: Vec<String> = rel
                .iter()
                .map(|s| s.to_string_lossy().trim_end_matches(".rs").to_string())
                .collect();
            if matches!(path.last().map(String::as_str), Some("mod" | "lib")) {
                path.pop();
            }
            // test-only modules (`#[cfg(test)] mod tests;`) may use anything
            if path.last().map(String::as_str) == Some("tests") {
                continue;
            }
            out.push(Module {
                file: rel.to_string_lossy().into_owned(),
                path,
                text: code_of(&std::fs::read_to_string(&p).unwrap()),
            });
        }
    }
    out.sort_by(|a, b| a.file.cmp(&b.file));
    out
}

/// The text without comments and without its inline test modules (`#[cfg(test)] mod x { … }`,
/// any name, removed through their closing brace).
fn code_of(text: &str) -> String {
    let code: String = text
        .lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n");
    let mut out = String::new();
    let mut rest = code.as_str();
    while let Some(i) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..i]);
        let after = rest[i + "#[cfg(test)]".len()..].trim_start();
        let Some(m) = after.strip_prefix("mod ") else {
            out.push_str("#[cfg(test)]");
            rest = &rest[i + "#[cfg(test)]".len()..];
            continue;
        };
        let Some(open) = m.find(['{', ';']) else {
            break;
        };
        if m.as_bytes()[open] == b';' {
            rest = &m[open + 1..];
            continue;
        }
        let mut depth = 0usize;
        let mut end = m.len();
        for (k, c) in m[open..].char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = open + k + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        rest = &m[end..];
    }
    out.push_str(rest);
    out
}

/// Every path a module's text names, as absolute segments (grouped imports
/// `crate::{a, b::{c, d}}` expanded): `crate::…`, `super::…` (any depth), `self::…`, and paths
/// that start with the name of a child module the file declares (`mod engine;` then
/// `engine::Engine` or `use engine::{…}`), in `use`, `pub use` and expressions alike.
fn used_paths(m: &Module) -> Vec<Vec<String>> {
    let t = &m.text;
    let children = child_modules(t);
    let mut out = Vec::new();
    let mut i = 0;
    while i < t.len() {
        let Some(off) = t[i..].find(|c: char| c.is_alphabetic() || c == '_') else {
            break;
        };
        let at = i + off;
        let word: String = t[at..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        i = at + word.len();
        let before = t[..at].chars().next_back();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let rest = &t[at..];
        let (mut base, tail) = if let Some(r) = rest.strip_prefix("crate::") {
            (Vec::new(), r)
        } else if rest.starts_with("super::") {
            let mut base = m.path.clone();
            let mut r = rest;
            while let Some(x) = r.strip_prefix("super::") {
                base.pop();
                r = x;
            }
            (base, r)
        } else if let Some(r) = rest.strip_prefix("self::") {
            (m.path.clone(), r)
        } else if children.contains(&word) && rest[word.len()..].starts_with("::") {
            (m.path.clone(), rest)
        } else {
            continue;
        };
        expand(&mut base, tail, &mut out);
    }
    out
}

/// The child modules a file declares (`mod x;`, `pub mod x;`, `pub(crate) mod x;`).
fn child_modules(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in text.lines() {
        let l = line.trim_start();
        let l = l
            .strip_prefix("pub(crate) ")
            .or_else(|| l.strip_prefix("pub(super) "))
            .or_else(|| l.strip_prefix("pub "))
            .unwrap_or(l);
        if let Some(r) = l.strip_prefix("mod ") {
            let name: String = r
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() && r[name.len()..].trim_start().starts_with(';') {
                out.insert(name);
            }
        }
    }
    out
}

/// Appends the paths `prefix` + the path tree at the start of `tail` to `out`.
fn expand(prefix: &mut Vec<String>, tail: &str, out: &mut Vec<Vec<String>>) {
    let tail = tail.trim_start();
    if let Some(group) = tail.strip_prefix('{') {
        let mut depth = 0;
        let mut start = 0;
        for (k, c) in group.char_indices() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => {
                    expand(prefix, &group[start..k], out);
                    return;
                }
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    expand(prefix, &group[start..k], out);
                    start = k + 1;
                }
                _ => {}
            }
        }
        return;
    }
    let seg: String = tail
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect();
    if seg.is_empty() || seg == "self" {
        out.push(prefix.clone());
        return;
    }
    prefix.push(seg.clone());
    let rest = &tail[seg.len()..];
    match rest.strip_prefix("::") {
        Some(r) => expand(prefix, r, out),
        None => out.push(prefix.clone()),
    }
    prefix.pop();
}

fn layer(path: &[String]) -> Option<u8> {
    let top = path.first()?;
    LAYERS.iter().find(|(n, _)| n == top).map(|&(_, l)| l)
}

/// The module (file) a path lands in: its longest prefix that is a module.
fn resolve<'a>(by_path: &'a BTreeMap<Vec<String>, usize>, path: &[String]) -> Option<&'a usize> {
    (0..=path.len()).rev().find_map(|k| by_path.get(&path[..k]))
}

struct Graph {
    files: Vec<String>,
    layers: Vec<Option<u8>>,
    edges: Vec<BTreeSet<usize>>,
}

fn graph(src: &Path) -> Graph {
    let mods = modules(src);
    let by_path: BTreeMap<Vec<String>, usize> = mods
        .iter()
        .enumerate()
        .map(|(i, m)| (m.path.clone(), i))
        .collect();
    let mut edges = vec![BTreeSet::new(); mods.len()];
    for (i, m) in mods.iter().enumerate() {
        for p in used_paths(m) {
            if let Some(&j) = resolve(&by_path, &p) {
                // every use counts, a child's of its parent (`super::X` defined in mod.rs)
                // and a parent's of its child (`engine::Engine`, `pub use engine::…`) too;
                // a parent declaring its children (`mod engine;`) does not
                if j != i {
                    edges[i].insert(j);
                }
            }
        }
    }
    Graph {
        files: mods.iter().map(|m| m.file.clone()).collect(),
        layers: mods.iter().map(|m| layer(&m.path)).collect(),
        edges,
    }
}

/// Uses that point to a higher layer: "from → to (layer a → b)".
fn upward(g: &Graph) -> Vec<String> {
    let mut bad = Vec::new();
    for (i, es) in g.edges.iter().enumerate() {
        for &j in es {
            if let (Some(a), Some(b)) = (g.layers[i], g.layers[j])
                && b > a
            {
                bad.push(format!(
                    "{} (layer {a}) uses {} (layer {b})",
                    g.files[i], g.files[j]
                ));
            }
        }
    }
    bad
}

/// The strongly connected components with more than one module (Tarjan).
fn cycles(g: &Graph) -> Vec<Vec<String>> {
    struct T<'a> {
        g: &'a Graph,
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        on: Vec<bool>,
        stack: Vec<usize>,
        next: usize,
        out: Vec<Vec<String>>,
    }
    fn visit(t: &mut T, v: usize) {
        t.index[v] = Some(t.next);
        t.low[v] = t.next;
        t.next += 1;
        t.stack.push(v);
        t.on[v] = true;
        for &w in &t.g.edges[v] {
            match t.index[w] {
                None => {
                    visit(t, w);
                    t.low[v] = t.low[v].min(t.low[w]);
                }
                Some(iw) if t.on[w] => t.low[v] = t.low[v].min(iw),
                _ => {}
            }
        }
        if Some(t.low[v]) == t.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = t.stack.pop() {
                t.on[w] = false;
                comp.push(t.g.files[w].clone());
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                t.out.push(comp);
            }
        }
    }
    let n = g.files.len();
    let mut t = T {
        g,
        index: vec![None; n],
        low: vec![0; n],
        on: vec![false; n],
        stack: Vec::new(),
        next: 0,
        out: Vec::new(),
    };
    for v in 0..n {
        if t.index[v].is_none() {
            visit(&mut t, v);
        }
    }
    t.out
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

#[test]
fn every_module_is_in_a_layer() {
    let g = graph(&src());
    let loose: Vec<&String> = g
        .files
        .iter()
        .zip(&g.layers)
        .filter(|(f, l)| l.is_none() && f.as_str() != "lib.rs")
        .map(|(f, _)| f)
        .collect();
    assert!(loose.is_empty(), "modules outside every layer: {loose:?}");
}

#[test]
fn no_module_uses_a_layer_above_its_own() {
    let bad = upward(&graph(&src()));
    assert!(bad.is_empty(), "upward uses:\n  {}", bad.join("\n  "));
}

/// The uses between the modules of one cycle, "a -> b, …" (what to cut to break it).
fn edges_within(g: &Graph, comp: &[String]) -> String {
    let inside = |i: usize| comp.contains(&g.files[i]);
    let mut out = Vec::new();
    for (i, es) in g.edges.iter().enumerate().filter(|(i, _)| inside(*i)) {
        for &j in es.iter().filter(|&&j| inside(j)) {
            out.push(format!("{} -> {}", g.files[i], g.files[j]));
        }
    }
    out.join(", ")
}

/// No two modules of any crate of the workspace use each other, directly or around a loop.
#[test]
fn no_modules_use_each_other_in_a_cycle() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut found = Vec::new();
    for krate in ["proto", "worker", "runfile", "plot", "coordinator"] {
        let g = graph(&root.join(krate).join("src"));
        for c in cycles(&g) {
            found.push(format!(
                "{krate}: {}\n    uses: {}",
                c.join(" <-> "),
                edges_within(&g, &c)
            ));
        }
    }
    assert!(found.is_empty(), "import cycles:\n  {}", found.join("\n  "));
}

/// The folders of one crate (`runtime/`, `ops/`, …) do not use each other in a cycle
/// either: the file graph folded onto its top-level folders has no cycle.
#[test]
fn no_folders_use_each_other_in_a_cycle() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut found = Vec::new();
    for krate in ["proto", "worker", "runfile", "plot", "coordinator"] {
        let g = folders(&graph(&root.join(krate).join("src")));
        for c in cycles(&g) {
            found.push(format!(
                "{krate}: {}\n    uses: {}",
                c.join(" <-> "),
                edges_within(&g, &c)
            ));
        }
    }
    assert!(found.is_empty(), "folder cycles:\n  {}", found.join("\n  "));
}

/// The graph of the top-level folders (a file at the top is its own node).
fn folders(g: &Graph) -> Graph {
    let top = |f: &str| {
        f.split('/')
            .next()
            .unwrap_or(f)
            .trim_end_matches(".rs")
            .to_string()
    };
    let mut names: Vec<String> = g.files.iter().map(|f| top(f)).collect();
    names.sort();
    names.dedup();
    let at = |f: &str| names.iter().position(|n| *n == top(f)).unwrap();
    let mut edges = vec![BTreeSet::new(); names.len()];
    for (i, es) in g.edges.iter().enumerate() {
        for &j in es {
            let (a, b) = (at(&g.files[i]), at(&g.files[j]));
            if a != b {
                edges[a].insert(b);
            }
        }
    }
    Graph {
        layers: vec![None; names.len()],
        files: names,
        edges,
    }
}

/// The checker itself: it sees grouped, nested and `super::` uses, skips comments and tests,
/// and finds a planted upward use and a planted cycle.
#[test]
fn the_check_finds_planted_violations() {
    let dir = std::env::temp_dir().join(format!("granular-layers-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for d in ["cli", "ops", "runtime"] {
        std::fs::create_dir_all(dir.join(d)).unwrap();
    }
    let write = |f: &str, s: &str| std::fs::write(dir.join(f), s).unwrap();
    write("lib.rs", "pub mod cli;\npub mod ops;\npub mod runtime;\n");
    write("cli/mod.rs", "pub mod args;\nuse crate::ops::run::go;\n");
    write("cli/args.rs", "pub struct A;\n");
    write("ops/mod.rs", "pub mod run;\npub mod fit;\n");
    // upward, inside a nested group; the comment and the test module must not count
    write(
        "ops/run.rs",
        "use crate::{runtime::n::N, cli::{args::A}};\n// crate::cli::x\npub fn go() {}\n\
         #[cfg(test)]\nmod tests { use crate::cli::args::A; }\n",
    );
    // a cycle within a layer, one side through super::
    write("ops/fit.rs", "use super::run::go;\n");
    write("runtime/mod.rs", "pub mod n;\n");
    write(
        "runtime/n.rs",
        "pub struct N;\nfn f() { let _ = crate::ops::fit::x; }\n",
    );
    let g = graph(&dir);
    assert_eq!(
        upward(&g),
        [
            "ops/run.rs (layer 2) uses cli/args.rs (layer 3)",
            "runtime/n.rs (layer 1) uses ops/fit.rs (layer 2)"
        ]
    );
    std::fs::write(dir.join("ops/run.rs"), "use crate::ops::fit::y;\n").unwrap();
    let c = cycles(&graph(&dir));
    assert_eq!(
        c,
        [vec!["ops/fit.rs".to_string(), "ops/run.rs".to_string()]]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The forms the checker must see: a parent's `pub use` of a child and a child's `super::`
/// use of its parent make a cycle; so do `self::` and a path through a declared child in an
/// expression; a test module of any name, a comment and a mere `mod x;` do not count.
#[test]
fn the_check_sees_every_use_form() {
    let dir = std::env::temp_dir().join(format!("granular-layers-forms-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("m")).unwrap();
    let write = |f: &str, s: &str| std::fs::write(dir.join(f), s).unwrap();
    let cycle_of = |dir: &Path| cycles(&graph(dir));
    write(
        "lib.rs",
        "pub mod m;
",
    );
    write(
        "m/a.rs",
        "pub struct A;
#[cfg(test)]
mod checks { use super::super::P; }
",
    );
    write(
        "m/b.rs",
        "// super::P
pub struct B;
",
    );
    // the parent only declares its children: no use, no cycle
    write(
        "m/mod.rs",
        "pub mod a;
pub mod b;
pub struct P;
",
    );
    assert!(cycle_of(&dir).is_empty(), "{:?}", cycle_of(&dir));
    // a parent's `pub use` of a child and the child's `super::` use of the parent
    write(
        "m/mod.rs",
        "pub mod a;
pub mod b;
pub struct P;
pub use a::A;
",
    );
    write(
        "m/a.rs",
        "use super::P;
pub struct A;
",
    );
    assert_eq!(
        cycle_of(&dir),
        [vec!["m/a.rs".to_string(), "m/mod.rs".to_string()]]
    );
    // `self::` in the parent, a grouped `crate::` in the child
    write(
        "m/mod.rs",
        "pub mod a;
pub mod b;
pub struct P;
use self::b::B;
",
    );
    write(
        "m/a.rs",
        "pub struct A;
",
    );
    write(
        "m/b.rs",
        "use crate::{m::{P, a::A}};
pub struct B;
",
    );
    assert_eq!(
        cycle_of(&dir),
        [vec!["m/b.rs".to_string(), "m/mod.rs".to_string()]]
    );
    // a path through a declared child in an expression
    write(
        "m/mod.rs",
        "pub mod a;
pub mod b;
pub struct P;
fn f() { let _ = a::A; }
",
    );
    write(
        "m/a.rs",
        "pub struct A;
fn g() { let _ = crate::m::P; }
",
    );
    write(
        "m/b.rs",
        "pub struct B;
",
    );
    assert_eq!(
        cycle_of(&dir),
        [vec!["m/a.rs".to_string(), "m/mod.rs".to_string()]]
    );
    let _ = std::fs::remove_dir_all(&dir);
}
