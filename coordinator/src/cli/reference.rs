//! The command-line reference as Markdown (`docs/cli.md`), rendered from the clap definitions
//! themselves: every subcommand, its usage, and every argument with its help, default and
//! possible values. `coordinator/tests/cli_reference.rs` fails when the committed page differs
//! from this rendering, so a flag cannot be added, removed or renamed without the page.

use crate::cli::args::Cli;
use clap::{Arg, ArgAction, Command, CommandFactory};
use std::fmt::Write;

/// The whole reference page.
pub fn markdown() -> String {
    let mut cmd = Cli::command();
    cmd.build();
    let mut out = String::new();
    out.push_str(
        "# Command-line reference\n\n\
         Generated from the command-line definitions (`coordinator/src/cli/reference.rs`); do \
         not edit by hand. After changing a flag, regenerate it with\n\
         `GRANULAR_BLESS=1 cargo test -p granular --test cli_reference` (the test fails while \
         this page and the program disagree). Every command also prints this text with \
         `--help`.\n\n",
    );
    // an index of the commands
    let mut index = Vec::new();
    walk(&cmd, &mut Vec::new(), &mut |path, _| {
        index.push(path.join(" "))
    });
    for name in &index {
        let _ = writeln!(out, "- [`{name}`](#{})", anchor(name));
    }
    out.push('\n');
    walk(&cmd, &mut Vec::new(), &mut |path, c| {
        section(&mut out, path, c)
    });
    out
}

/// Visits `cmd` and its visible subcommands depth first, with the command path.
fn walk<'a>(cmd: &'a Command, path: &mut Vec<&'a str>, f: &mut dyn FnMut(&[&str], &Command)) {
    path.push(cmd.get_name());
    f(path, cmd);
    for sub in cmd.get_subcommands().filter(|s| !s.is_hide_set()) {
        if sub.get_name() != "help" {
            walk(sub, path, f);
        }
    }
    path.pop();
}

/// GitHub's anchor of a heading made of `name` (lowercase, spaces to hyphens).
fn anchor(name: &str) -> String {
    name.to_lowercase().replace(' ', "-")
}

fn section(out: &mut String, path: &[&str], cmd: &Command) {
    let name = path.join(" ");
    let _ = writeln!(out, "## {name}\n");
    if let Some(about) = cmd.get_long_about().or(cmd.get_about()) {
        let _ = writeln!(out, "{}\n", about.to_string().trim_end());
    }
    let mut usage = cmd.clone().bin_name(&name).render_usage().to_string();
    if let Some(rest) = usage.strip_prefix("Usage: ") {
        usage = rest.to_string();
    }
    let _ = writeln!(out, "```text\n{}\n```\n", usage.trim_end());
    let subs: Vec<&Command> = cmd
        .get_subcommands()
        .filter(|s| !s.is_hide_set() && s.get_name() != "help")
        .collect();
    if !subs.is_empty() {
        out.push_str("Subcommands:\n\n");
        for s in subs {
            let about = s.get_about().map(|a| a.to_string()).unwrap_or_default();
            let sub = format!("{name} {}", s.get_name());
            let _ = writeln!(
                out,
                "- [`{}`](#{}): {}",
                s.get_name(),
                anchor(&sub),
                one_line(&about)
            );
        }
        out.push('\n');
    }
    let args: Vec<&Arg> = cmd
        .get_arguments()
        .filter(|a| !a.is_hide_set() && !matches!(a.get_id().as_str(), "help" | "version"))
        .collect();
    if !args.is_empty() {
        out.push_str("Arguments:\n\n");
        for a in args {
            argument(out, a);
        }
        out.push('\n');
    }
}

fn argument(out: &mut String, a: &Arg) {
    let value = || {
        a.get_value_names()
            .map(|v| {
                v.iter()
                    .map(|n| format!("<{n}>"))
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .unwrap_or_else(|| format!("<{}>", a.get_id().as_str().to_uppercase()))
    };
    let takes_value = !matches!(
        a.get_action(),
        ArgAction::SetTrue
            | ArgAction::SetFalse
            | ArgAction::Count
            | ArgAction::Help
            | ArgAction::Version
    );
    let mut form = match (a.get_short(), a.get_long()) {
        (Some(s), Some(l)) => format!("-{s}, --{l}"),
        (None, Some(l)) => format!("--{l}"),
        (Some(s), None) => format!("-{s}"),
        (None, None) => value(),
    };
    if takes_value && a.get_long().or(a.get_short().map(|_| "")).is_some() {
        form = format!("{form} {}", value());
    }
    let help = a
        .get_long_help()
        .or(a.get_help())
        .map(|h| h.to_string())
        .unwrap_or_default();
    let _ = write!(out, "- `{form}`: {}", one_line(&help));
    let defaults: Vec<String> = a
        .get_default_values()
        .iter()
        .map(|d| d.to_string_lossy().into_owned())
        .collect();
    if !defaults.is_empty() && takes_value {
        let _ = write!(out, " Default: `{}`.", defaults.join(","));
    }
    let possible: Vec<String> = a
        .get_possible_values()
        .iter()
        .filter(|p| !p.is_hide_set())
        .map(|p| p.get_name().to_string())
        .collect();
    if !possible.is_empty() && takes_value {
        let _ = write!(out, " Values: `{}`.", possible.join("`, `"));
    }
    if a.is_required_set() {
        out.push_str(" Required.");
    }
    out.push('\n');
}

/// A help text on one Markdown line: paragraphs joined, whitespace collapsed.
fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}
