#!/usr/bin/env python3
"""results/INDEX.md from results/status.json: each directory and top-level file of results/
(and of results/archive/), what it holds, the command that made it, the commit that made it,
and its status, `current` or `superseded` (by the directory that replaces it, or why).

    python3 scripts/results_index.py           # write results/INDEX.md
    python3 scripts/results_index.py --check   # fail if results/INDEX.md is stale, or any check fails

results/status.json is the one hand-edited source. Its "entries" map a path under results/
("bench-final", "archive/paper", "README.md") to:

    status         "current" or "superseded"
    holds          one line: what the directory holds
    command        the command that made it (from results/README.md or the archive's README)
    superseded_by  a superseded entry: the entry that replaces it, or null
    reason         a superseded entry: why it is superseded (superseded_by, reason or both)
    commit         the commit that made it (see below); null for a document
    document       true for a hand-written file (README.md, ...): no command run, no commit

Both modes check, and exit 1 naming the path when a check fails:

- every directory (and file) directly under results/ and results/archive/ that git tracks
  (`git ls-files results`) has an entry; directories git does not track (a run still being
  written, say) are ignored, and so is results/runs/;
- every entry exists;
- an entry under archive/ is superseded, one outside it current (documents aside); a
  superseded entry says by what or why, and its superseded_by is an entry;
- a directory with a run manifest (.biped-run.json) names that command (`biped ... CMD`);
- every relative link in results/README.md, results/archive/README.md, the index itself and
  the repository's README.md, ARCHITECTURE.md and RUNNING.md
  points to an existing path (and a #fragment into a Markdown file to one of its headings).

The commit column cannot make the check fail after a later commit. It is the commit that
made the directory, recorded in status.json when the entry is added; --check compares
INDEX.md with what status.json gives and never asks git for a commit, so a later commit
touching a directory (or moving it into archive/, which would otherwise become its last
commit) changes nothing the check compares. Without --check, an entry whose commit is
missing is filled in from `git log -1 --format=%h -- results/<path>` (so commit a new
directory first, then add its entry and run this), and status.json is written back; an
entry's recorded commit is never replaced. `git log -- results/<path>` gives a directory's
later history.

Without git (not a checkout) the directories are listed from the file system instead, with a
warning. Python 3 standard library only.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# Files whose relative links are checked, besides the index itself: under results/, and the
# repository's own documents, which link into results/ (a moved directory or a renamed
# heading there breaks them).
LINKED_DOCS = ["README.md", "archive/README.md"]
ROOT_DOCS = ["README.md", "ARCHITECTURE.md", "RUNNING.md"]

FIELDS = {"status", "holds", "command", "superseded_by", "reason", "commit", "document"}


class Failure(Exception):
    pass


def tracked_children(root: Path) -> tuple[set[str], bool]:
    """The paths directly under results/ and results/archive/ that git tracks (or, without
    git, that exist), relative to results/; and whether git answered."""
    results = root / "results"
    try:
        out = subprocess.run(
            ["git", "ls-files", "-z", "--", "results"],
            cwd=root,
            capture_output=True,
            check=True,
        ).stdout.decode()
        files = [f for f in out.split("\0") if f]
        used_git = True
    except (OSError, subprocess.CalledProcessError):
        files = []
        for dirpath, _dirs, names in os.walk(results):
            for n in names:
                files.append(os.path.relpath(os.path.join(dirpath, n), root).replace(os.sep, "/"))
        used_git = False
    children = set()
    for f in files:
        parts = f.split("/")[1:]  # drop "results"
        if not parts or parts[0] == "runs":
            continue
        if parts[0] == "archive" and len(parts) > 1:
            children.add("archive/" + parts[1])
        else:
            children.add(parts[0])
    children.discard("archive")
    return children, used_git


def git_commit(root: Path, path: str) -> str:
    try:
        out = subprocess.run(
            ["git", "log", "-1", "--format=%h", "--", f"results/{path}"],
            cwd=root,
            capture_output=True,
            check=True,
            text=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError) as e:
        raise Failure(f"results/{path}: no commit recorded, and git cannot give one ({e})")
    if not out:
        raise Failure(f"results/{path}: no commit recorded, and git has none: commit it first")
    return out


def slug(heading: str) -> str:
    """GitHub's anchor for a Markdown heading: lower case, punctuation dropped, spaces to -."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading.strip().lower())
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(md: str) -> set[str]:
    seen: dict[str, int] = {}
    out = set()
    in_code = False
    for line in md.splitlines():
        if line.startswith("```"):
            in_code = not in_code
            continue
        m = None if in_code else re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if m:
            s = slug(m.group(1))
            n = seen.get(s, 0)
            seen[s] = n + 1
            out.add(s if n == 0 else f"{s}-{n}")
    return out


LINK = re.compile(r"\[(?:[^\]\[]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")


def check_links(doc: Path, text: str, root: Path, index: Path) -> list[str]:
    """Every relative link of `text` (the file `doc`) resolves; `index` counts as existing
    (it is the file being written)."""
    problems = []
    in_code = False
    for n, line in enumerate(text.splitlines(), 1):
        if line.startswith("```"):
            in_code = not in_code
            continue
        if in_code:
            continue
        for target in LINK.findall(re.sub(r"`[^`]*`", "", line)):
            if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # http:, mailto:, ...
                continue
            path, _, fragment = target.partition("#")
            dest = (doc.parent / path).resolve() if path else doc
            where = f"{doc.relative_to(root)}:{n}: link {target}"
            if dest == index.resolve() and not fragment:
                continue
            if not dest.exists():
                problems.append(f"{where}: no such path")
            elif fragment and dest.suffix == ".md":
                if fragment not in anchors(dest.read_text()):
                    problems.append(f"{where}: no heading #{fragment} in {dest.relative_to(root)}")
    return problems


def cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def link(path: str, is_dir: bool) -> str:
    shown = path + ("/" if is_dir else "")
    return f"[{shown}]({shown})"


def scenario_of(results: Path, path: str, command: str) -> str:
    """The name in the directory's scenario.json, and its seed unless the command gives the
    seeds (a bench or ablate over seeds records the scenario's own seed, not theirs)."""
    f = results / path / "scenario.json"
    if not f.is_file():
        return "-"
    s = json.loads(f.read_text())
    name = s.get("name", "?")
    return name if "--seeds" in command else f"{name}, seed {s.get('seed', '?')}"


def render(entries: dict, results: Path) -> str:
    def row_common(path: str, e: dict) -> list[str]:
        is_dir = (results / path).is_dir()
        command = "-" if e.get("document") else f"`{e['command']}`"
        commit = e.get("commit") or "-"
        scenario = scenario_of(results, path, e.get("command") or "")
        return [link(path, is_dir), cell(e["holds"]), cell(command), cell(scenario), commit]

    def superseded(e: dict) -> str:
        parts = []
        if e.get("superseded_by"):
            target = e["superseded_by"]
            parts.append("by " + link(target, (results / target).is_dir()))
        if e.get("reason"):
            parts.append(e["reason"])
        return cell("; ".join(parts))

    lines = [
        "# Index of results/",
        "",
        "Generated by `python3 scripts/results_index.py` from [status.json](status.json), which is",
        "edited by hand; do not edit this file. `python3 scripts/results_index.py --check` (run by",
        "`cargo test --workspace --release`, in `tests/results_index.rs`) fails if this file is stale,",
        "if a directory under results/ that git tracks has no entry, or if an entry has no directory.",
        "",
        "What the results show, claim by claim beside the paper: [README.md](README.md). The",
        "history, and how each superseded directory came about: [archive/README.md](archive/README.md).",
        "",
        "*commit* is the commit that made the directory, recorded when its entry was added; later",
        "changes (a move into archive/ among them) are in `git log -- results/PATH`. *scenario* is",
        "the name in the directory's own `scenario.json`, where it has one, and its seed where the",
        "command gives none.",
        "",
    ]
    groups = [
        ("Documents", lambda p, e: e.get("document")),
        ("Current results", lambda p, e: not e.get("document") and e["status"] == "current"),
        ("Superseded results (archive/)", lambda p, e: not e.get("document") and e["status"] == "superseded"),
    ]
    for title, keep in groups:
        chosen = [(p, e) for p, e in entries.items() if keep(p, e)]
        if not chosen:
            continue
        lines += [f"## {title}", ""]
        if title.startswith("Superseded"):
            lines += [
                "| path | holds | made by | scenario | commit | superseded |",
                "|---|---|---|---|---|---|",
            ]
            for p, e in chosen:
                lines.append("| " + " | ".join(row_common(p, e) + [superseded(e)]) + " |")
        elif title == "Documents":
            lines += ["| path | holds |", "|---|---|"]
            for p, e in chosen:
                lines.append(f"| {link(p, (results / p).is_dir())} | {cell(e['holds'])} |")
        else:
            lines += [
                "| path | holds | made by | scenario | commit |",
                "|---|---|---|---|---|",
            ]
            for p, e in chosen:
                lines.append("| " + " | ".join(row_common(p, e)) + " |")
        lines.append("")
    return "\n".join(lines)


def validate(entries: dict, root: Path, check: bool) -> list[str]:
    results = root / "results"
    problems = []
    children, used_git = tracked_children(root)
    if not used_git:
        print("results_index: not a git checkout: listing results/ from the file system", file=sys.stderr)
    for c in sorted(children - set(entries)):
        problems.append(f"results/{c}: no entry in results/status.json")
    for p, e in entries.items():
        where = f"results/{p}"
        if p != "INDEX.md" and not (results / p).exists():  # the index: made here, --check compares it
            problems.append(f"{where}: in results/status.json but no such path")
            continue
        unknown = set(e) - FIELDS
        if unknown:
            problems.append(f"{where}: unknown fields {sorted(unknown)}")
        if e.get("status") not in ("current", "superseded"):
            problems.append(f"{where}: status must be current or superseded, not {e.get('status')!r}")
            continue
        if not isinstance(e.get("holds"), str) or not e["holds"].strip():
            problems.append(f"{where}: no 'holds'")
        if e.get("document"):
            if e.get("commit") or e.get("command"):
                problems.append(f"{where}: a document has no command and no commit")
        else:
            if not isinstance(e.get("command"), str) or not e["command"].strip():
                problems.append(f"{where}: no 'command'")
            if not e.get("commit"):
                if check:
                    problems.append(f"{where}: no commit recorded: run python3 scripts/results_index.py")
            elif not re.fullmatch(r"[0-9a-f]{7,40}", e["commit"]):
                problems.append(f"{where}: commit {e['commit']!r} is not a commit hash")
            in_archive = p.startswith("archive/")
            if in_archive and e["status"] != "superseded":
                problems.append(f"{where}: under archive/ but {e['status']}")
            if not in_archive and e["status"] != "current":
                problems.append(f"{where}: superseded, so it belongs under results/archive/")
            manifest = results / p / ".biped-run.json"
            if manifest.is_file():
                name = json.loads(manifest.read_text()).get("command", "")
                if not re.search(rf"\bbiped\b.*\s{re.escape(name)}(\s|$)", e.get("command") or ""):
                    problems.append(f"{where}: its .biped-run.json says `{name}`, its command does not")
        if e["status"] == "superseded":
            by, why = e.get("superseded_by"), e.get("reason")
            if not by and not why:
                problems.append(f"{where}: superseded, but neither superseded_by nor reason says by what")
            if by and by not in entries:
                problems.append(f"{where}: superseded_by {by!r} has no entry")
        elif e.get("superseded_by") or e.get("reason"):
            problems.append(f"{where}: current, yet superseded_by or reason is set")
    return problems


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="write nothing; fail if results/INDEX.md differs")
    ap.add_argument("--root", type=Path, default=ROOT, help="the repository (default: this script's)")
    args = ap.parse_args()
    root = args.root.resolve()
    results = root / "results"
    status_path = results / "status.json"
    index_path = results / "INDEX.md"
    try:
        status = json.loads(status_path.read_text())
        entries = status["entries"]
    except (OSError, ValueError, KeyError) as e:
        print(f"results/status.json: cannot read its entries: {e}", file=sys.stderr)
        return 1
    problems = validate(entries, root, args.check)
    if not args.check and not problems:
        changed = False
        try:
            for p, e in entries.items():
                if not e.get("document") and not e.get("commit"):
                    e["commit"] = git_commit(root, p)
                    changed = True
        except Failure as f:
            problems.append(str(f))
        if changed and not problems:
            status_path.write_text(json.dumps(status, indent=2, ensure_ascii=False) + "\n")
    text = render(entries, results) if not problems else ""
    if not problems:
        problems += check_links(index_path, text, root, index_path)
        for doc in LINKED_DOCS:
            d = results / doc
            if d.is_file():
                problems += check_links(d, d.read_text(), root, index_path)
        for doc in ROOT_DOCS:
            d = root / doc
            if d.is_file():
                problems += check_links(d, d.read_text(), root, index_path)
    if not problems:
        if args.check:
            on_disk = index_path.read_text() if index_path.is_file() else ""
            if on_disk != text:
                problems.append(
                    "results/INDEX.md: stale (not what results/status.json gives): "
                    "run python3 scripts/results_index.py"
                )
        else:
            index_path.write_text(text)
    for p in problems:
        print(p, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
