//! The documentation names the tests that hold each claim as `path/to/file.rs::test_name`
//! (docs/*.md, the figures' READMEs, README.md). This test fails when such a reference points
//! to a file that does not exist or that defines no function of that name, so a moved or
//! renamed test cannot leave its claim unbacked.

use std::path::{Path, PathBuf};

/// The Markdown files that cite tests.
fn pages(root: &Path) -> Vec<PathBuf> {
    let mut out = vec![root.join("README.md")];
    let mut dirs = vec![root.join("docs"), root.join("figures")];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d)
            .expect("a documentation folder")
            .flatten()
        {
            let p = e.path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Every `file.rs::a::b::name` in `text`: (file, name).
fn references(text: &str) -> Vec<(String, String)> {
    let path_char = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '/' | '.' | '-');
    let name_char = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | ':');
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(i) = text[from..].find(".rs::") {
        let at = from + i;
        let start = text[..at]
            .char_indices()
            .rev()
            .take_while(|&(_, c)| path_char(c))
            .last()
            .map_or(at, |(j, _)| j);
        let rest = &text[at + 5..];
        let len = rest.find(|c: char| !name_char(c)).unwrap_or(rest.len());
        let file = format!("{}.rs", &text[start..at]);
        let name = rest[..len].trim_end_matches(':');
        if let Some(last) = name.rsplit("::").next().filter(|n| !n.is_empty()) {
            out.push((file, last.to_string()));
        }
        from = at + 5;
    }
    out
}

#[test]
fn every_test_the_documentation_names_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut checked = 0;
    let mut broken = Vec::new();
    for page in pages(&root) {
        let text = std::fs::read_to_string(&page).expect("a readable page");
        for (file, name) in references(&text) {
            checked += 1;
            let source = std::fs::read_to_string(root.join(&file)).unwrap_or_default();
            let defined = source.match_indices(&format!("fn {name}")).any(|(i, m)| {
                !source[i + m.len()..].starts_with(|c: char| c.is_ascii_alphanumeric() || c == '_')
            });
            if !defined {
                let page = page
                    .strip_prefix(&root)
                    .unwrap_or(&page)
                    .display()
                    .to_string();
                broken.push(format!("{page}: {file}::{name}"));
            }
        }
    }
    assert!(
        checked > 100,
        "only {checked} references found: the scan is broken"
    );
    assert!(
        broken.is_empty(),
        "references to tests that do not exist (moved or renamed?):\n  {}",
        broken.join("\n  ")
    );
}

#[test]
fn the_scan_reads_nested_names_and_paths() {
    let refs = references(
        "see `worker/tests/rsa.rs::same_seed_same_series` and \
         worker/src/models/tapping/engine/mod.rs::tests::cell_moves (x)",
    );
    assert_eq!(
        refs,
        vec![
            ("worker/tests/rsa.rs".into(), "same_seed_same_series".into()),
            (
                "worker/src/models/tapping/engine/mod.rs".into(),
                "cell_moves".into()
            ),
        ]
    );
}
