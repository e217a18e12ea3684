//! README.md's reference tables name every subcommand `biped --help` lists and every long
//! flag that `biped --help` and each `biped <command> --help` list, and no flag a command
//! does not take. Only table rows count (lines starting with `|`), not the prose.
//!
//! The tables: a row of the command table starts with `` `biped NAME `` in its first cell; a
//! row of a flag table has its flags (`` `--flag ...` ``, `` `-h`, `--help` ``) in its first cell and, in its
//! second, the commands that take them: `` `biped` `` for the global flags, `` `NAME` `` for
//! a command, or the words "every command".

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// What `every command` in a flag row stands for: every subcommand but clap's `help`.
const EVERY_COMMAND: &str = "every command";
/// The name the global flags are listed under.
const TOP: &str = "biped";

fn help(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_biped"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "biped {} failed: {}",
        args.join(" "),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// The lines of one section (`Commands:`, `Options:`) of a clap help text.
fn section<'a>(help: &'a str, title: &str) -> Vec<&'a str> {
    help.lines()
        .skip_while(|l| l.trim_end() != title)
        .skip(1)
        .take_while(|l| l.is_empty() || l.starts_with(' '))
        .collect()
}

/// The subcommands `biped --help` lists.
fn subcommands(top_help: &str) -> Vec<String> {
    section(top_help, "Commands:")
        .iter()
        .filter(|l| l.starts_with("  ") && !l.starts_with("   "))
        .filter_map(|l| l.split_whitespace().next())
        .map(str::to_string)
        .collect()
}

/// The long flags an `Options:` section lists: each option line starts with `-x, --long` or
/// `--long` (the lines of its description never start with `--`).
fn long_flags(help: &str) -> BTreeSet<String> {
    section(help, "Options:")
        .iter()
        .filter_map(|l| {
            let t = l.trim_start();
            let t = match t.strip_prefix('-') {
                Some(rest) if !rest.starts_with('-') => {
                    // `-h, --help`: a short flag, then its long one.
                    rest.split_once(", ").map(|(_, long)| long)?
                }
                Some(_) => t,
                None => return None,
            };
            t.starts_with("--").then(|| flag_at(t))
        })
        .collect()
}

/// The `--flag` at the start of `s`.
fn flag_at(s: &str) -> String {
    let end = s[2..]
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '-'))
        .map_or(s.len(), |i| i + 2);
    s[..end].to_string()
}

/// Every `--flag` in a text.
fn flags_in(s: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut rest = s;
    while let Some(i) = rest.find("--") {
        let f = flag_at(&rest[i..]);
        if f.len() > 2 {
            out.insert(f.clone());
        }
        rest = &rest[i + f.len().max(2)..];
    }
    out
}

/// The cells of README.md's table rows (a `\|` inside a cell is not a separator).
fn table_rows(readme: &str) -> Vec<Vec<String>> {
    readme
        .lines()
        .filter(|l| l.starts_with('|'))
        .map(|l| {
            let mut cells = vec![String::new()];
            let mut chars = l.trim().trim_start_matches('|').chars().peekable();
            while let Some(c) = chars.next() {
                match c {
                    '\\' if chars.peek() == Some(&'|') => {
                        cells.last_mut().unwrap().push('|');
                        chars.next();
                    }
                    '|' => cells.push(String::new()),
                    _ => cells.last_mut().unwrap().push(c),
                }
            }
            if cells.last().is_some_and(|c| c.trim().is_empty()) {
                cells.pop();
            }
            cells.into_iter().map(|c| c.trim().to_string()).collect()
        })
        .collect()
}

/// The commands a flag row's second cell names.
fn commands_named(cell: &str, all: &[String]) -> BTreeSet<String> {
    let mut named = BTreeSet::new();
    if cell.contains(EVERY_COMMAND) {
        named.extend(all.iter().filter(|c| *c != "help").cloned());
    }
    for quoted in cell.split('`').skip(1).step_by(2) {
        named.insert(quoted.trim().to_string());
    }
    named
}

/// What the help texts list and README.md's tables miss, and what the tables claim that the
/// help texts do not list. `helps` maps `biped` and every subcommand to its flags.
fn compare(
    readme: &str,
    commands: &[String],
    helps: &BTreeMap<String, BTreeSet<String>>,
) -> (Vec<String>, Vec<String>) {
    let rows = table_rows(readme);
    let mut missing = Vec::new();
    for c in commands {
        let listed = rows.iter().any(|r| {
            r.first().is_some_and(|cell| {
                let rest = cell.strip_prefix(&format!("`{TOP} {c}"));
                rest.is_some_and(|rest| rest.starts_with([' ', '`']))
            })
        });
        if !listed {
            missing.push(format!(
                "subcommand `{c}` (no row starting with `{TOP} {c}`)"
            ));
        }
    }
    // (flag, command) pairs the flag tables list.
    let mut documented: BTreeSet<(String, String)> = BTreeSet::new();
    let mut untrue = Vec::new();
    for r in &rows {
        let (Some(first), Some(second)) = (r.first(), r.get(1)) else {
            continue;
        };
        if !first.starts_with("`-") {
            continue;
        }
        let names = commands_named(second, commands);
        for f in flags_in(first) {
            for c in &names {
                match helps.get(c) {
                    Some(flags) if flags.contains(&f) => {}
                    Some(_) => untrue.push(format!("`{f}` for `{c}`: its --help lists no {f}")),
                    None => untrue.push(format!("`{f}` for `{c}`: no such command")),
                }
                documented.insert((f.clone(), c.clone()));
            }
        }
    }
    for (c, flags) in helps {
        for f in flags {
            if !documented.contains(&(f.clone(), c.clone())) {
                let whose = if c == TOP {
                    "a global flag".to_string()
                } else {
                    format!("a flag of `{TOP} {c}`")
                };
                missing.push(format!("`{f}`, {whose}"));
            }
        }
    }
    (missing, untrue)
}

/// `biped --help` and every `biped <command> --help`, parsed.
fn the_binarys_helps() -> (Vec<String>, BTreeMap<String, BTreeSet<String>>) {
    let top = help(&["--help"]);
    let commands = subcommands(&top);
    let mut helps = BTreeMap::new();
    helps.insert(TOP.to_string(), long_flags(&top));
    for c in &commands {
        // clap's own `help` command has no --help of its own.
        if c != "help" {
            helps.insert(c.clone(), long_flags(&help(&[c, "--help"])));
        }
    }
    (commands, helps)
}

fn readme() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap()
}

#[test]
fn the_help_texts_parse() {
    // If clap's layout changed and the parser found nothing, the other tests would pass on
    // nothing: check that it finds what we know is there.
    let (commands, helps) = the_binarys_helps();
    for c in ["sim", "learn", "eval", "merge", "export", "help"] {
        assert!(commands.contains(&c.to_string()), "{c} not in {commands:?}");
    }
    assert!(commands.len() >= 12, "{commands:?}");
    let flags = |c: &str| helps[c].iter().map(String::as_str).collect::<Vec<_>>();
    assert_eq!(flags(TOP), ["--help", "--quiet", "--version"]);
    for f in [
        "--sim",
        "--hw",
        "--from",
        "--pretrain",
        "--quiet",
        "--help",
        "--baud",
    ] {
        assert!(flags("learn").contains(&f), "learn: {:?}", flags("learn"));
    }
    // The sim help's "possible values" lines (`- stand: ...`) are not flags.
    assert!(flags("sim").contains(&"--controller"));
    assert!(flags("sim")
        .iter()
        .all(|f| f.starts_with("--") && f.len() > 2));
}

#[test]
fn the_readme_tables_list_every_subcommand_and_flag() {
    let (commands, helps) = the_binarys_helps();
    let (missing, _) = compare(&readme(), &commands, &helps);
    assert!(
        missing.is_empty(),
        "README.md's tables miss {} of what --help lists:\n  {}",
        missing.len(),
        missing.join("\n  ")
    );
}

#[test]
fn the_readme_tables_list_no_flag_a_command_does_not_take() {
    let (commands, helps) = the_binarys_helps();
    let (_, untrue) = compare(&readme(), &commands, &helps);
    assert!(
        untrue.is_empty(),
        "README.md's flag tables say what --help does not:\n  {}",
        untrue.join("\n  ")
    );
}

#[test]
fn a_missing_row_is_named() {
    let commands: Vec<String> = ["sim", "eval", "help"].map(String::from).to_vec();
    let mut helps = BTreeMap::new();
    let set = |fs: &[&str]| fs.iter().map(|f| f.to_string()).collect::<BTreeSet<_>>();
    helps.insert(TOP.to_string(), set(&["--help", "--quiet"]));
    helps.insert("sim".to_string(), set(&["--help", "--quiet", "--duration"]));
    helps.insert(
        "eval".to_string(),
        set(&["--help", "--quiet", "--duration", "--hw"]),
    );
    let readme = "\
The prose says --hw and `biped eval`, which does not count.\n\
| command | what |\n|---|---|\n| `biped sim [--duration S]` | runs |\n| `biped help` | help |\n\
| flag | commands | what |\n|---|---|---|\n\
| `--help`, `--quiet` | `biped`, every command | help; no bars |\n\
| `--duration S` | `sim`, `eval` | seconds |\n| `--seed N` | `sim` | not a sim flag |\n";
    let (missing, untrue) = compare(readme, &commands, &helps);
    assert_eq!(
        missing,
        [
            "subcommand `eval` (no row starting with `biped eval`)",
            "`--hw`, a flag of `biped eval`",
        ]
    );
    assert_eq!(untrue, ["`--seed` for `sim`: its --help lists no --seed"]);
}
