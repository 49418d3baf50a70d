//! The coordinator's layers, checked from its source: a module may use modules of its own
//! layer or of the layers below, never of a layer above, and no modules use each other in a
//! cycle. The layers, top to bottom (README, "Workspace"):
//!
//! | layer | folders |
//! | --- | --- |
//! | 3 | `cli/` |
//! | 2 | `ops/` |
//! | 1 | `runtime/`, `runfile/` |
//! | 0 | `domain/` |
//!
//! A module's uses are read from its text: every `crate::…` and `super::…` path outside
//! comments and outside its `#[cfg(test)] mod tests` (tests may use anything), resolved to the
//! file that defines the longest prefix of the path.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const LAYERS: &[(&str, u8)] = &[
    ("cli", 3),
    ("ops", 2),
    ("runtime", 1),
    ("runfile", 1),
    ("domain", 0),
];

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

/// The text without comments and without the inline test module.
fn code_of(text: &str) -> String {
    let body = match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => text,
    };
    body.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every path a module's text names through `crate::` or `super::`, as absolute segments
/// (grouped imports `crate::{a, b::{c, d}}` expanded).
fn used_paths(m: &Module) -> Vec<Vec<String>> {
    let t = &m.text;
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(off) = t[i..].find(['c', 's']) {
        let at = i + off;
        i = at + 1;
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
        } else {
            continue;
        };
        expand(&mut base, tail, &mut out);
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
                // a module naming its own ancestors (`super::X` defined in mod.rs) is not a
                // use of another concern; a parent declaring its children is not either
                if j != i && !m.path.starts_with(&mods[j].path) {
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

#[test]
fn no_modules_use_each_other_in_a_cycle() {
    let c = cycles(&graph(&src()));
    assert!(c.is_empty(), "import cycles: {c:?}");
}

/// The checker itself: it sees grouped, nested and `super::` uses, skips comments and tests,
/// and finds a planted upward use and a planted cycle.
#[test]
fn the_check_finds_planted_violations() {
    let dir = std::env::temp_dir().join(format!("granular-layers-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for d in ["cli", "ops", "domain"] {
        std::fs::create_dir_all(dir.join(d)).unwrap();
    }
    let write = |f: &str, s: &str| std::fs::write(dir.join(f), s).unwrap();
    write("lib.rs", "pub mod cli;\npub mod ops;\npub mod domain;\n");
    write("cli/mod.rs", "pub mod args;\nuse crate::ops::run::go;\n");
    write("cli/args.rs", "pub struct A;\n");
    write("ops/mod.rs", "pub mod run;\npub mod fit;\n");
    // upward, inside a nested group; the comment and the test module must not count
    write(
        "ops/run.rs",
        "use crate::{domain::n::N, cli::{args::A}};\n// crate::cli::x\npub fn go() {}\n\
         #[cfg(test)]\nmod tests { use crate::cli::args::A; }\n",
    );
    // a cycle within a layer, one side through super::
    write("ops/fit.rs", "use super::run::go;\n");
    write("domain/mod.rs", "pub mod n;\n");
    write(
        "domain/n.rs",
        "pub struct N;\nfn f() { let _ = crate::ops::fit::x; }\n",
    );
    let g = graph(&dir);
    assert_eq!(
        upward(&g),
        [
            "domain/n.rs (layer 0) uses ops/fit.rs (layer 2)",
            "ops/run.rs (layer 2) uses cli/args.rs (layer 3)"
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
