"""The documentation is self-contained: it cites only the project's own pages and the thesis.

Every computed fact, inferred value and erratum lives in ``docs/thesis.md`` and the other
pages under ``docs/``; the code, the tests and the docs cite those pages or a thesis chapter,
never a document outside the project, and every page they name exists, down to the section.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCANNED = ("src", "docs", "tests", "benchmarks", "README.md")
SKIP_DIRS = {"__pycache__", ".pytest_cache", ".mypy_cache", ".ruff_cache"}


def joined(*pieces: str) -> str:
    """Pieces glued at run time: neither this file nor its bytecode holds the whole word."""
    return "".join(pieces)


# Names of documents outside the project, and issue numbers; built from pieces, so that this
# file (and the compiler, which folds "a" + "b") does not write them out.
OUTSIDE = re.compile("|".join([joined("SP", "EC"), joined("DES", "IGN", r"\.md"),
                               joined("ST", "YLE"), joined("iss", "ue [0-9]")]))
PAGE = re.compile(r"docs/([A-Za-z0-9_-]+\.md)(#[A-Za-z0-9_-]+)?")
# a page named with the titles of its sections: docs/PAGE, "Title" or (docs/PAGE ("A", "B"))
QUOTE = r"""(?:"[^"\n]+"|'[^'\n]+')"""
TITLES = re.compile(r"docs/([A-Za-z0-9_-]+\.md)`?(?:,\s*|\s*\()"
                    "(" + QUOTE + r"(?:,\s*" + QUOTE + ")*)")
QUOTED = re.compile(r""""([^"\n]+)"|'([^'\n]+)'""")
ANCHOR_LINK = re.compile(r"\]\(#([^)\s]+)\)")
HEADING = re.compile(r"^#{1,6}\s+(.+?)\s*$", re.MULTILINE)


def text_files() -> list[Path]:
    """Every UTF-8 file under the scanned roots (this one too: its pattern is in pieces)."""
    files: list[Path] = []
    for name in SCANNED:
        root = ROOT / name
        candidates = [root] if root.is_file() else sorted(root.rglob("*"))
        for path in candidates:
            if not path.is_file() or SKIP_DIRS.intersection(path.relative_to(ROOT).parts):
                continue
            try:
                path.read_text(encoding="utf-8")
            except UnicodeDecodeError:
                continue                      # figures, compiled caches
            files.append(path)
    return files


def citing_files() -> list[Path]:
    """The files that name pages: all of them but this one, whose examples are made up."""
    return [p for p in text_files() if p != Path(__file__).resolve()]


def markdown_pages() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def slug(title: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    return re.sub(r"[^\w\- ]", "", title.strip().lower()).replace(" ", "-")


def headings(page: Path) -> list[str]:
    """The headings of a Markdown page, code blocks left out."""
    text = re.sub(r"^```.*?^```", "", page.read_text(encoding="utf-8"), flags=re.S | re.M)
    return HEADING.findall(text)


def quoted(text: str) -> list[str]:
    """The strings in double or single quotes in ``text``."""
    return [double or single for double, single in QUOTED.findall(text)]


def test_the_scan_sees_the_tree():
    names = {p.relative_to(ROOT).as_posix() for p in text_files()}
    assert {"README.md", "docs/thesis.md", "src/pendolo/params.py",
            "tests/test_docs.py"} <= names


def test_the_pattern_finds_what_it_must():
    # an independent check that the pattern is not vacuous
    for cited in (joined("see SP", "EC §6"), joined("DES", "IGN.md"), joined("ST", "YLE rule 11"),
                  joined("iss", "ue 5: the promise"), joined("EVENT_ST", "YLE")):
        assert OUTSIDE.search(cited), cited
    for clean in ("docs/thesis.md", "thesis ch. 15", "the design of the loops", "spec_A_B",
                  "an issue with the rail"):
        assert not OUTSIDE.search(clean), clean


def test_no_citation_of_documents_outside_the_project():
    hits = []
    for path in text_files():
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if OUTSIDE.search(line):
                hits.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not hits, "cite docs/thesis.md or a thesis chapter instead:\n" + "\n".join(hits)


def test_every_named_page_exists():
    missing = []
    for path in citing_files():
        for match in PAGE.finditer(path.read_text(encoding="utf-8")):
            if not (ROOT / "docs" / match.group(1)).is_file():
                missing.append(f"{path.relative_to(ROOT)}: {match.group(0)}")
    assert not missing, "no such page:\n" + "\n".join(missing)


def test_every_anchor_and_section_title_exists():
    titles = {page.name: headings(page) for page in markdown_pages()}
    broken = []
    for path in citing_files():
        text = path.read_text(encoding="utf-8")
        where = path.relative_to(ROOT)
        for match in PAGE.finditer(text):
            page, anchor = match.group(1), match.group(2)
            if anchor and page in titles and anchor[1:] not in map(slug, titles[page]):
                broken.append(f"{where}: {match.group(0)}")
        for match in TITLES.finditer(text):
            page = match.group(1)
            for title in quoted(match.group(2)):
                if page in titles and not any(h.startswith(title) for h in titles[page]):
                    broken.append(f'{where}: docs/{page}, "{title}"')
        if path.suffix == ".md":
            own = [slug(h) for h in headings(path)]
            broken += [f"{where}: (#{a})" for a in ANCHOR_LINK.findall(text) if a not in own]
    assert not broken, "no such section:\n" + "\n".join(broken)


@pytest.mark.parametrize("text, page, titles", [
    ('(`docs/thesis.md`, "Inferred values", infers them', "thesis.md", ["Inferred values"]),
    ('`docs/thesis.md` ("Inferred values", "Assumed values")', "thesis.md",
     ["Inferred values", "Assumed values"]),
    ("(docs/thesis.md, 'Errata'); ", "thesis.md", ["Errata"]),
    ('docs/model.md, "The rig\'s linear model")', "model.md", ["The rig's linear model"]),
    ("the errata of docs/thesis.md.", "thesis.md", [])])
def test_section_titles_are_read_from_citations(text, page, titles):
    found = [(m.group(1), quoted(m.group(2))) for m in TITLES.finditer(text)]
    assert found == ([(page, titles)] if titles else [])


@pytest.mark.parametrize("title, anchor", [
    ("Parameters", "parameters"), ("Inferred values", "inferred-values"),
    ("The rig's linear model (ch. 10, 12, 15)", "the-rigs-linear-model-ch-10-12-15"),
    ("Gearbox, pulley and the rotor seen from the cart",
     "gearbox-pulley-and-the-rotor-seen-from-the-cart")])
def test_slug_is_githubs(title, anchor):
    assert slug(title) == anchor


def test_readme_lists_every_page():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    listed = set(PAGE.findall(readme))
    pages = {(p.name, "") for p in (ROOT / "docs").glob("*.md")}
    assert pages <= listed, sorted(pages - listed)
