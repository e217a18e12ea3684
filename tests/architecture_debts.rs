//! ARCHITECTURE.md's "Known debts" lists the long functions that `scripts/long_functions.py`
//! finds. The list sits between two markers; this test counts the functions again, with a
//! port of the script's rule, and fails when the list differs, printing the list to paste.
//! Where `python3` runs (`.ci/run` needs it for the Python tests), it also runs the script
//! itself and checks that the port finds what the script finds.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

const BEGIN: &str = "<!-- long-functions: begin (python3 scripts/long_functions.py) -->";
const END: &str = "<!-- long-functions: end -->";
/// The script's threshold: it prints functions of more lines than this.
const OVER_LINES: usize = 80;

/// One long function as the script prints it: lines, path (from `.`), first line, name.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Long {
    lines: usize,
    path: String,
    line: usize,
    name: String,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.rs` file the script reads, as the script names it (`./crates/...`). The script
/// walks `.` with `os.walk` (which does not follow links to directories) and skips every
/// directory whose path contains `target` or `/.git`, and every file whose path contains
/// `/tests/`, `/benches/` or `/examples/`. (The script walks into a skipped directory and
/// reads nothing there; every path below it contains the same word, so this does not walk in.)
fn rust_files(dir: &Path, rel: &str, out: &mut Vec<(String, PathBuf)>) {
    if rel.contains("target") || rel.contains("/.git") {
        return;
    }
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap())
        .collect();
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        let name = e.file_name().to_string_lossy().into_owned();
        let child_rel = format!("{rel}/{name}");
        let ty = e.file_type().unwrap();
        if ty.is_dir() {
            rust_files(&e.path(), &child_rel, out);
        } else if name.ends_with(".rs") && e.path().is_file() {
            let skipped = ["/tests/", "/benches/", "/examples/"];
            if !skipped.iter().any(|s| child_rel.contains(s)) {
                out.push((child_rel, e.path()));
            }
        }
    }
}

/// Python's `re.match(r'(\s*)(pub(\([a-z]+\))? )?(const )?(async )?fn (\w+)', line)`: the
/// indentation and the function's name, or None.
fn fn_line(line: &str) -> Option<(&str, &str)> {
    let rest = line.trim_start_matches(char::is_whitespace);
    let indent = &line[..line.len() - rest.len()];
    let mut r = rest;
    if let Some(after) = r.strip_prefix("pub") {
        let after_vis = match after.strip_prefix('(') {
            Some(inner) => {
                let close = inner.find(')');
                match close {
                    Some(c) if c > 0 && inner[..c].chars().all(|ch| ch.is_ascii_lowercase()) => {
                        Some(&inner[c + 1..])
                    }
                    _ => None,
                }
            }
            None => Some(after),
        };
        if let Some(v) = after_vis.and_then(|v| v.strip_prefix(' ')) {
            r = v;
        }
    }
    if let Some(v) = r.strip_prefix("const ") {
        r = v;
    }
    if let Some(v) = r.strip_prefix("async ") {
        r = v;
    }
    let r = r.strip_prefix("fn ")?;
    let end = r
        .char_indices()
        .find(|&(_, c)| !(c.is_alphanumeric() || c == '_'))
        .map_or(r.len(), |(i, _)| i);
    (end > 0).then(|| (indent, &r[..end]))
}

/// Python's `re.match(r'\s*#\[cfg\(test\)\]', line)`.
fn cfg_test_line(line: &str) -> bool {
    line.trim_start_matches(char::is_whitespace)
        .starts_with("#[cfg(test)]")
}

/// The script's count: from each `fn` line that does not end in `;` to the first later line
/// that is exactly its indentation and `}`; a file is read up to its first `#[cfg(test)]` at
/// column 0.
fn long_functions(repo: &Path) -> Vec<Long> {
    let mut files = Vec::new();
    rust_files(repo, ".", &mut files);
    let mut found = Vec::new();
    for (rel, path) in files {
        let text = std::fs::read_to_string(&path).unwrap();
        // Python reads text files with universal newlines.
        let text = text.replace("\r\n", "\n").replace('\r', "\n");
        let lines: Vec<&str> = text.split('\n').collect();
        for (i, l) in lines.iter().enumerate() {
            if cfg_test_line(l) && l.len() == l.trim_start_matches(char::is_whitespace).len() {
                break;
            }
            let Some((indent, name)) = fn_line(l) else {
                continue;
            };
            if l.trim_end().ends_with(';') {
                continue;
            }
            let close = format!("{indent}}}");
            if let Some(j) = (i + 1..lines.len()).find(|&j| lines[j] == close) {
                let n = j - i + 1;
                if n > OVER_LINES {
                    found.push(Long {
                        lines: n,
                        path: rel.clone(),
                        line: i + 1,
                        name: name.to_string(),
                    });
                }
            }
        }
    }
    found.sort();
    found.reverse();
    found
}

/// The block ARCHITECTURE.md holds between the markers.
fn block(found: &[Long]) -> String {
    let mut s = String::from("| lines | function | file |\n|---|---|---|\n");
    for f in found {
        let path = f.path.trim_start_matches("./");
        s += &format!("| {} | `{}` | `{}` |\n", f.lines, f.name, path);
    }
    s
}

fn architecture_block() -> String {
    let path = root().join("ARCHITECTURE.md");
    let text = std::fs::read_to_string(&path).unwrap();
    let start = text
        .find(BEGIN)
        .unwrap_or_else(|| panic!("ARCHITECTURE.md has no line {BEGIN}"));
    let after = &text[start + BEGIN.len()..];
    let end = after
        .find(END)
        .unwrap_or_else(|| panic!("ARCHITECTURE.md has no line {END} after {BEGIN}"));
    after[..end].trim_start_matches('\n').to_string()
}

#[test]
fn known_debts_list_what_long_functions_py_prints() {
    let expected = block(&long_functions(&root()));
    let written = architecture_block();
    assert!(
        written == expected,
        "ARCHITECTURE.md's \"Known debts\" list differs from what scripts/long_functions.py \
         finds; put this between its markers:\n\n{expected}\nThe list now there:\n\n{written}"
    );
}

#[test]
fn the_port_finds_what_the_script_finds() {
    let script = Command::new("python3")
        .arg("scripts/long_functions.py")
        .current_dir(root())
        .output();
    let output = match script {
        Ok(o) => o,
        Err(e) => {
            // `.ci/run` needs python3, so CI always gets here with it; a machine without it
            // still checks ARCHITECTURE.md against the port above.
            eprintln!("python3 not runnable ({e}): the port is not compared with the script");
            return;
        }
    };
    assert!(
        output.status.success(),
        "python3 scripts/long_functions.py failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let printed: BTreeSet<String> = String::from_utf8(output.stdout)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    let ported: BTreeSet<String> = long_functions(&root())
        .iter()
        .map(|f| format!("{} {} {} {}", f.lines, f.path, f.line, f.name))
        .collect();
    assert_eq!(
        printed, ported,
        "the script's lines (left) and the port's (right)"
    );
    assert!(
        !printed.is_empty(),
        "the script found no function over {OVER_LINES} lines"
    );
}

#[test]
fn the_count_follows_the_scripts_rule() {
    assert_eq!(
        fn_line("    pub(crate) fn run_x(a: u8) {"),
        Some(("    ", "run_x"))
    );
    assert_eq!(fn_line("pub const fn k() -> u8 {"), Some(("", "k")));
    assert_eq!(fn_line("    async fn a() {"), Some(("    ", "a")));
    assert_eq!(fn_line("    pub(in crate) fn no() {"), None);
    assert_eq!(fn_line("    unsafe fn no() {"), None);
    assert_eq!(fn_line("/// fn no() {"), None);
    assert!(cfg_test_line("  #[cfg(test)]"));
    // A function of 81 lines is listed, one of 80 is not.
    let dir = std::env::temp_dir().join(format!("biped-long-fns-{}", std::process::id()));
    let src = dir.join("src");
    std::fs::create_dir_all(&src).unwrap();
    let body = |n: usize| "    let _ = 1;\n".repeat(n - 2);
    let text = format!(
        "fn long() {{\n{}}}\n\nfn short() {{\n{}}}\n\n#[cfg(test)]\nfn hidden() {{\n{}}}\n",
        body(81),
        body(80),
        body(90)
    );
    std::fs::write(src.join("lib.rs"), text).unwrap();
    let found = long_functions(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(
        found,
        vec![Long {
            lines: 81,
            path: "./src/lib.rs".into(),
            line: 1,
            name: "long".into()
        }]
    );
}
