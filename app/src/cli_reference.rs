//! The CLI reference of the manual (`docs/book/src/cli-reference.md`), written from the clap
//! definitions themselves: every visible command, its help, usage and options with their
//! values and defaults. `fabco cli-reference` prints it; a test compares it with the file, so an
//! option added without regenerating the page fails the tests.

use std::fmt::Write as _;

use clap::Command;

/// Where the page lives, from the repository's root.
pub const PAGE: &str = "docs/book/src/cli-reference.md";

/// The whole page for `root` (the `fabco` command).
pub fn markdown(root: &Command) -> String {
    let mut out = String::from(
        "# CLI reference\n\nGenerated from the binary's own definitions by `fabco cli-reference > \
         docs/book/src/cli-reference.md`; `scripts/test` checks that it matches. `fabco --help` and \
         `fabco COMMAND --help` print the same.\n",
    );
    let mut root = root.clone();
    root.build();
    write_command(&mut out, &root, "", 2);
    out
}

fn write_command(out: &mut String, cmd: &Command, parent: &str, level: usize) {
    let path = if parent.is_empty() {
        cmd.get_name().to_owned()
    } else {
        format!("{parent} {}", cmd.get_name())
    };
    let _ = write!(out, "\n{} `{path}`\n\n", "#".repeat(level.min(6)));
    let about = cmd
        .get_long_about()
        .or_else(|| cmd.get_about())
        .map(ToString::to_string)
        .unwrap_or_default();
    if !about.is_empty() {
        let _ = writeln!(out, "{}\n", about.trim());
    }
    let mut usage_cmd = cmd.clone();
    let usage = usage_cmd.render_usage().to_string();
    let usage = usage.trim_start_matches("Usage: ").trim();
    let _ = writeln!(out, "```text\n{usage}\n```\n");
    let args: Vec<_> = cmd
        .get_arguments()
        .filter(|a| !a.is_hide_set() && a.get_id() != "help" && a.get_id() != "version")
        .collect();
    for a in args {
        let name = match (a.get_long(), a.get_short()) {
            (Some(l), Some(s)) => format!("-{s}, --{l}"),
            (Some(l), None) => format!("--{l}"),
            (None, Some(s)) => format!("-{s}"),
            (None, None) => format!("<{}>", a.get_id().as_str().to_uppercase()),
        };
        let takes_value = a.get_num_args().is_some_and(|n| n.takes_values());
        let value = match (a.get_long().is_some() || a.get_short().is_some(), takes_value) {
            (true, true) => a
                .get_value_names()
                .map(|v| {
                    format!(
                        " <{}>",
                        v.iter().map(ToString::to_string).collect::<Vec<_>>().join("> <")
                    )
                })
                .unwrap_or_else(|| format!(" <{}>", a.get_id().as_str().to_uppercase())),
            _ => String::new(),
        };
        let help = a
            .get_long_help()
            .or_else(|| a.get_help())
            .map(|h| h.to_string().replace('\n', " "))
            .unwrap_or_default();
        let help = escape_outside_code(help.trim());
        let help = help.as_str();
        let stop = if help.is_empty() || help.ends_with(['.', ')', ':']) {
            ""
        } else {
            "."
        };
        let _ = write!(out, "- `{name}{value}`: {help}{stop}");
        let possible: Vec<String> = a
            .get_possible_values()
            .iter()
            .filter(|p| !p.is_hide_set())
            .map(|p| format!("`{}`", p.get_name()))
            .collect();
        if !possible.is_empty() && takes_value {
            let _ = write!(out, " Values: {}.", possible.join(", "));
        }
        let defaults: Vec<String> = a
            .get_default_values()
            .iter()
            .map(|d| d.to_string_lossy().into_owned())
            .collect();
        if !defaults.is_empty() && takes_value {
            let _ = write!(out, " Default: `{}`.", defaults.join(","));
        }
        if a.is_global_set() && !parent.is_empty() {
            let _ = write!(out, " (global)");
        }
        out.push('\n');
    }
    for sub in cmd
        .get_subcommands()
        .filter(|s| !s.is_hide_set() && s.get_name() != "help")
    {
        write_command(out, sub, &path, level + 1);
    }
}

/// `text` with `<` and `>` outside backtick spans written as HTML entities, so that a help's
/// `<out>/dynamics` is text in the book and not a tag.
fn escape_outside_code(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut in_code = false;
    for c in text.chars() {
        match c {
            '`' => {
                in_code = !in_code;
                out.push(c);
            }
            '<' if !in_code => out.push_str("&lt;"),
            '>' if !in_code => out.push_str("&gt;"),
            c => out.push(c),
        }
    }
    out
}
