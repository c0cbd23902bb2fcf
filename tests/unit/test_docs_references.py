"""Citations in code, comments and docs point into this repository.

Physics is cited as ``docs/physics.md §N`` (a numbered section of that file), never by a document
outside the repository, and no file cites an internal issue-tracker number: a reader of the
repository alone must be able to follow every reference. Scanned: cpp/, python/, docs/, tests/,
benchmarks/, input/ and README.md (text files only).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PHYSICS = ROOT / "docs" / "physics.md"
SCANNED_DIRS = ("cpp", "python", "docs", "tests", "benchmarks", "input")
SCANNED_FILES = ("README.md",)
BINARY_SUFFIXES = {".so", ".png", ".jpg", ".pdf", ".h5", ".hdf5", ".npz", ".npy", ".gz", ".pyc"}

# The patterns are written so that this file does not match them itself.
EXTERNAL_REFERENCE = re.compile(r"physics\s+ref(?:erence|\.)|shared/+physics", re.IGNORECASE)
ISSUE_NUMBER = re.compile(r"\bissues?\b[\s:]*(?:no\.?\s*)?#?\s*\d+|\(#\d+\)", re.IGNORECASE)
CITATION = re.compile(r"docs/physics\.md\s+(§[\d.]*\d(?:(?:,\s*|\s+and\s+|\s*[-–]\s*)§[\d.]*\d)*)")
SECTION_NUMBER = re.compile(r"§(\d+(?:\.\d+)*)")
HEADING = re.compile(r"^#{2,4}\s+(\d+(?:\.\d+)*)\.?\s", re.MULTILINE)


def scanned_files() -> list[Path]:
    files = [ROOT / name for name in SCANNED_FILES]
    for d in SCANNED_DIRS:
        files += [
            p
            for p in sorted((ROOT / d).rglob("*"))
            if p.is_file()
            and p.suffix not in BINARY_SUFFIXES
            and "__pycache__" not in p.parts
            and not any(part.startswith(".") for part in p.relative_to(ROOT).parts)
        ]
    return files


def read_text(path: Path) -> str | None:
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        return None  # not a text file


def physics_sections(text: str) -> set[str]:
    return set(HEADING.findall(text))


def cited_sections(text: str) -> list[str]:
    """Every section number cited as docs/physics.md §N (also §N, §M lists after one mention)."""
    return [n for group in CITATION.findall(text) for n in SECTION_NUMBER.findall(group)]


def bad_lines(text: str, pattern: re.Pattern[str]) -> list[str]:
    return [f"{i}: {line.strip()}" for i, line in enumerate(text.splitlines(), 1) if pattern.search(line)]


def test_checkers_catch_what_they_should() -> None:
    # (the samples are assembled, so that this file itself stays clean)
    ref, issue = "physics" + " ref", "iss" + "ue"
    assert bad_lines(f"see {ref}. §7 and\nnothing here", EXTERNAL_REFERENCE) == [f"1: see {ref}. §7 and"]
    assert bad_lines(f"({ref.title()}erence §2)", EXTERNAL_REFERENCE)
    assert bad_lines("`shared/" + "physics/README.md` §9", EXTERNAL_REFERENCE)
    samples = [f"({issue} 5)", f"{issue.title()} 7, third round", f"{issue} #13", f"{issue}s 4", f"after {issue} 5's change", "(" + "#12)"]
    for text in samples:
        assert bad_lines(text, ISSUE_NUMBER), text
    for text in ("a known issue", "the issue of stability", "issues; queries", "corpus: issues"):
        assert not bad_lines(text, ISSUE_NUMBER), text
    assert cited_sections("(docs/physics.md §4.4, §5.4; docs/config.md)") == ["4.4", "5.4"]
    assert cited_sections("of docs/physics.md §8.1's J^nu, and §9 of something else") == ["8.1"]
    assert cited_sections("docs/physics.md §10.2). Then §3") == ["10.2"]
    assert physics_sections("## 1. Units\n### 1.2 Metric\n#### 5.10 x\ntext ## 9. no\n") == {"1", "1.2", "5.10"}


def test_physics_md_has_its_numbered_sections() -> None:
    sections = physics_sections(PHYSICS.read_text(encoding="utf-8"))
    # the topics the code cites: every top-level section 1-10 and their subsections
    for n in ("1", "2", "3", "4", "5", "6", "7", "8", "9", "10", "4.1", "4.4", "5.1", "5.3", "5.5", "6.8", "10.4"):
        assert n in sections, n


@pytest.mark.parametrize("pattern", [EXTERNAL_REFERENCE, ISSUE_NUMBER], ids=["external-physics-ref", "issue-number"])
def test_no_external_or_issue_references(pattern: re.Pattern[str]) -> None:
    offenders = []
    for path in scanned_files():
        text = read_text(path)
        if text is None:
            continue
        offenders += [f"{path.relative_to(ROOT)}:{line}" for line in bad_lines(text, pattern)]
    assert not offenders, "cite docs/physics.md §N or what the reference means instead:\n" + "\n".join(offenders)


def test_every_physics_citation_names_an_existing_section() -> None:
    physics_text = PHYSICS.read_text(encoding="utf-8")
    sections = physics_sections(physics_text)
    missing = []
    for path in scanned_files():
        text = read_text(path)
        if text is None:
            continue
        missing += [f"{path.relative_to(ROOT)}: §{n}" for n in cited_sections(text) if n not in sections]
    # physics.md's own cross-references (bare §N)
    missing += [f"docs/physics.md: §{n}" for n in SECTION_NUMBER.findall(physics_text) if n not in sections]
    assert not missing, "no such section in docs/physics.md:\n" + "\n".join(missing)
