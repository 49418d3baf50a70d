//! `docs/cli.md` is the command-line reference rendered from the clap definitions
//! (`coordinator::cli::reference::markdown`): this test fails when a flag or subcommand is
//! added, removed, renamed or re-documented without the page. `GRANULAR_BLESS=1` rewrites the
//! page instead of comparing.

use std::path::Path;

#[test]
fn docs_cli_md_is_the_rendering_of_the_clap_definitions() {
    let page = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/cli.md");
    let want = coordinator::cli::reference::markdown();
    if std::env::var_os("GRANULAR_BLESS").is_some() {
        std::fs::write(&page, &want).expect("write docs/cli.md");
        return;
    }
    let have = std::fs::read_to_string(&page).unwrap_or_default();
    if have != want {
        let line = have
            .lines()
            .zip(want.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| have.lines().count().min(want.lines().count()));
        panic!(
            "docs/cli.md is stale from line {} on (have {:?}, the program says {:?}); \
             regenerate it: GRANULAR_BLESS=1 cargo test -p granular --test cli_reference",
            line + 1,
            have.lines().nth(line).unwrap_or("<end>"),
            want.lines().nth(line).unwrap_or("<end>")
        );
    }
}

#[test]
fn the_reference_names_every_subcommand_and_model_flag() {
    let md = coordinator::cli::reference::markdown();
    for heading in [
        "## granular run fractional",
        "## granular run rsa",
        "## granular run tapping",
        "## granular fit",
        "## granular watch",
    ] {
        assert!(md.contains(&format!("{heading}\n")), "missing {heading}");
    }
    for flag in [
        "`--gamma <",
        "`--disks <",
        "`--protocol <",
        "`--json`",
        "`--from <",
    ] {
        assert!(md.contains(flag), "missing {flag}");
    }
}
