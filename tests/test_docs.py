"""Every reference in the repository's code and docs points inside the repository:
documents it names exist, the docs/DESIGN.md sections it cites exist, and the
local links of README.md and docs/*.md lead to files."""
from __future__ import annotations

import re
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCANNED = ("live", "tests", "docs")
TOP_FILES = ("README.md", "CONTRIBUTING.md", "config.yaml", "pyproject.toml")
TEXT_SUFFIXES = {".py", ".md", ".yaml", ".yml", ".toml", ".sh", ".txt", ".cfg"}
SKIP_DIRS = {"data", "__pycache__", "node_modules"}   # third-party files as shipped
DESIGN = ROOT / "docs" / "DESIGN.md"

# Documents that live outside the repository, and ways of citing them.
# Each pattern is split so that this file does not match itself.
OUTSIDE = [
    (re.compile("ENVIRON" + r"MENT\.md"), "a document outside the repository"),
    (re.compile("PAP" + r"ER\.txt"), "a document outside the repository"),
    (re.compile("STY" + r"LE\.md"), "a document outside the repository"),
    (re.compile(r"\bsha" + r"red/"), "a directory outside the repository"),
    (re.compile(r"\biss" + r"ues? #?\d+", re.IGNORECASE), "an issue number, not a document"),
    (re.compile(r"(?<!docs/)\bDES" + r"IGN\b(?!\.md)"), "the design without its path (docs/DESIGN.md)"),
]
SECTION_CITE = re.compile(r"docs/DESIGN\.md((?:\s*(?:,|and|/)?\s*§\d+(?:\.\d+)*)+)")
SECTION_NUMBER = re.compile(r"§(\d+(?:\.\d+)*)")
HEADING = re.compile(r"^#{1,6}\s+§(\d+(?:\.\d+)*)\s", re.MULTILINE)
DOCS_PATH = re.compile(r"(?<![\w./-])docs/[\w./-]*[\w/]")
CODE_PATH = re.compile(r"(?<![\w./-])(?:live|tests|rigs)/[\w/.-]*\.(?:py|yaml|sh|tsv)\b")
MD_PATH = re.compile(r"(?<![\w./:-])([\w.-]+(?:/[\w.-]+)*\.md)\b")
MD_LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


@cache
def text_files() -> tuple[Path, ...]:
    files = [ROOT / name for name in TOP_FILES if (ROOT / name).is_file()]
    for top in SCANNED:
        for path in sorted((ROOT / top).rglob("*")):
            rel = path.relative_to(ROOT)
            if (path.is_file() and path.suffix in TEXT_SUFFIXES
                    and not SKIP_DIRS.intersection(rel.parts[:-1])
                    and path != Path(__file__).resolve()):
                files.append(path)
    return tuple(files)


@cache
def lines_of(path: Path) -> tuple[tuple[str, str], ...]:
    """(file:line, text) of every line of ``path``."""
    text = path.read_text(encoding="utf-8")
    return tuple((f"{path.relative_to(ROOT)}:{n}", line)
                 for n, line in enumerate(text.splitlines(), 1))


def design_sections() -> set[str]:
    return set(HEADING.findall(DESIGN.read_text(encoding="utf-8")))


def test_the_scan_sees_the_code_and_the_docs():
    names = {str(p.relative_to(ROOT)) for p in text_files()}
    assert {"README.md", "config.yaml", "docs/DESIGN.md", "live/midi/notes.py",
            "tests/support/jack.py"} <= names
    assert not any(n.startswith(("tests/data/", "live/data/")) for n in names)


def test_no_reference_to_a_document_outside_the_repository():
    any_outside = re.compile("|".join(f"(?:{p.pattern})" for p, _ in OUTSIDE), re.IGNORECASE)
    found = [f"{where}: {why}: {line.strip()}"
             for path in text_files() for where, line in lines_of(path)
             if any_outside.search(line)      # one pass first: the lines are many
             for pattern, why in OUTSIDE if pattern.search(line)]
    assert not found, "\n".join(found)


def test_the_checks_catch_what_they_are_for():
    """Each pattern flags the kind of line it exists for, and passes its fix."""
    flagged = ["see DES" + "IGN §3", "(iss" + "ue 4)", "ENVIRON" + "MENT.md", "/work/sha" + "red/x",
               "PAP" + "ER.txt", "DES" + "IGN's L1 cap"]
    for line in flagged:
        assert any(p.search(line) for p, _ in OUTSIDE), line
    for line in ["docs/DESIGN.md §3.2", "[design](DESIGN.md)", "a shared mailbox"]:
        assert not any(p.search(line) for p, _ in OUTSIDE), line
    assert SECTION_NUMBER.findall(SECTION_CITE.search("(docs/DESIGN.md §3.2, §7)").group(1)) \
        == ["3.2", "7"]


def test_every_cited_design_section_exists():
    sections = design_sections()
    assert {"1", "2", "3", "4", "5", "6", "7", "8"} <= sections
    missing = []
    cited = 0
    for path in text_files():
        for where, line in lines_of(path):
            for match in SECTION_CITE.finditer(line):
                for number in SECTION_NUMBER.findall(match.group(1)):
                    cited += 1
                    if number not in sections:
                        missing.append(f"{where}: §{number}: {line.strip()}")
    assert cited > 30          # the code cites the design throughout
    assert not missing, "no such section in docs/DESIGN.md:\n" + "\n".join(missing)


def test_every_named_docs_path_code_path_and_markdown_file_exists():
    missing = []
    for path in text_files():
        for where, line in lines_of(path):
            code = CODE_PATH.finditer(line) if path.suffix != ".toml" else ()  # wheel targets
            for match in [*DOCS_PATH.finditer(line), *code]:
                if not (ROOT / match.group(0)).exists():
                    missing.append(f"{where}: {match.group(0)}")
            for match in MD_PATH.finditer(line):
                name = match.group(1)
                if name.startswith("docs/") or "//" in line[max(0, match.start() - 40):match.start()]:
                    continue    # docs/ paths are checked above; URLs are not files here
                if not ((path.parent / name).exists() or (ROOT / name).exists()):
                    missing.append(f"{where}: {name}")
    assert not missing, "\n".join(missing)


@pytest.mark.parametrize("doc", [ROOT / "README.md", ROOT / "CONTRIBUTING.md", *sorted((ROOT / "docs").glob("*.md"))],
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_local_markdown_links_lead_to_files(doc):
    broken = []
    for where, line in lines_of(doc):
        for target in MD_LINK.findall(line):
            if re.match(r"[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
                continue    # a URL or an anchor on the same page
            if not (doc.parent / target.split("#", 1)[0]).exists():
                broken.append(f"{where}: {target}")
    assert not broken, "\n".join(broken)


def test_every_picture_in_motion_md_has_a_recipe_in_docs_figures_py():
    """docs/figures.py remakes each PNG docs/MOTION.md shows (its KEPT ones
    aside), and has no recipe for a picture the page does not show."""
    import importlib.util
    import sys
    spec = importlib.util.spec_from_file_location("docs_figures", ROOT / "docs" / "figures.py")
    figures = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = figures       # its dataclasses look their module up
    try:
        spec.loader.exec_module(figures)
    finally:
        del sys.modules[spec.name]
    shown = set(re.findall(r"!\[[^\]]*\]\(([\w.-]+)\.png\)",
                           (ROOT / "docs" / "MOTION.md").read_text(encoding="utf-8")))
    assert shown == set(figures.FIGURES) | set(figures.KEPT)
    assert not set(figures.FIGURES) & set(figures.KEPT)
