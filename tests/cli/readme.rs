//! The README's flag tables against the binary: every flag a command's `--help` lists has a row in
//! that command's section (a sweep takes `train`'s flags too, documented there).

use crate::common::*;

#[test]
fn every_flag_in_help_is_in_the_readme_tables() {
    let readme = std::fs::read_to_string(repo("README.md")).expect("README.md");
    let mut missing = Vec::new();
    for (command, sections) in [
        ("train", &["train"][..]),
        ("sweep", &["sweep", "train"]),
        ("table", &["table"]),
        ("plot", &["plot"]),
        ("evaluate", &["evaluate"]),
        ("report", &["report"]),
        ("render", &["render"]),
        ("verify-env", &["verify-env"]),
        ("bench", &["bench"]),
    ] {
        let rows: Vec<&str> = sections.iter().flat_map(|s| table_rows(&readme, s)).collect();
        assert!(!rows.is_empty(), "the README has no flag table for {command}");
        let o = run(&[command, "--help"]);
        assert!(o.status.success(), "{command} --help: {}", stderr(&o));
        for flag in flags(&stdout(&o)) {
            // A row names the flag in code: `--flag`, `--flag VALUE`, `--flag a|b` or `--a, --flag`.
            let named = rows.iter().any(|row| {
                row.match_indices(&flag).any(|(i, m)| {
                    let before = row[..i].chars().next_back();
                    let after = row[i + m.len()..].chars().next();
                    matches!(before, Some('`' | ' ')) && matches!(after, Some('`' | ' ' | '='))
                })
            });
            if !named {
                missing.push(format!("{command} {flag}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "flags of --help with no row in the README's table: {missing:?}"
    );
}

/// The table rows of the README's section `### \`pgrad COMMAND…`, up to the next heading.
fn table_rows<'a>(readme: &'a str, command: &str) -> Vec<&'a str> {
    let heading = format!("### `pgrad {command}");
    readme
        .lines()
        .skip_while(|l| !l.starts_with(&heading))
        .skip(1)
        .take_while(|l| !l.starts_with('#'))
        .filter(|l| l.starts_with('|'))
        .collect()
}

/// The long flags a `--help` text defines: those before the description on each option line.
fn flags(help: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for line in help.lines().map(str::trim_start).filter(|l| l.starts_with('-')) {
        let head = line.split("  ").next().unwrap_or(line);
        for word in head.split([' ', ',']) {
            let flag: String = word
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '-')
                .collect();
            if flag.starts_with("--") && flag != "--help" && flag != "--version" && !out.contains(&flag) {
                out.push(flag);
            }
        }
    }
    out
}
