//! The source revision of the build (`git describe --always --dirty`), for `--version` and the
//! run files' `run` metadata (`source_revision`): "unknown" outside a git checkout.

use std::process::Command;

fn main() {
    let rev = Command::new("git")
        .args(["describe", "--always", "--dirty", "--abbrev=12"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=GRANULAR_REVISION={rev}");
    // a new commit, a staged change, or an edit of any crate's source changes the revision
    for path in [
        "../.git/HEAD",
        "../.git/index",
        "../.git/refs",
        "src",
        "../worker/src",
        "../proto/src",
        "../runfile/src",
        "../plot/src",
    ] {
        println!("cargo:rerun-if-changed={path}");
    }
}
