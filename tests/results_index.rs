//! results/INDEX.md is what `scripts/results_index.py` makes of results/status.json, every
//! directory git tracks under results/ (and results/archive/) has an entry there, every entry
//! exists, and the relative links of results/README.md and results/archive/README.md resolve:
//! the script's `--check`, run from the repository root. It compares no commit with git, so a
//! later commit cannot make it fail (the script's docstring says how).

use std::path::Path;
use std::process::Command;

#[test]
fn results_index_is_current_and_every_results_directory_has_an_entry() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Command::new("python3")
        .args(["scripts/results_index.py", "--check"])
        .current_dir(root)
        .output()
        .expect("python3 runs (the test needs Python 3 on PATH)");
    assert!(
        out.status.success(),
        "python3 scripts/results_index.py --check failed ({}):\n{}{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
