"""The repository stands on its own: no test, doc, recipe or script reaches outside it.

A fresh clone has nothing beside it (no `../shared`), so a path that climbs out of the
repository works only on the machines of whoever wrote it. Read from the text, not from a run:
a path used only on a failure branch would otherwise go unnoticed.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# What is read by people or run from the repository root.
TEXTS = sorted([*ROOT.glob("tests/**/*.py"), *ROOT.glob("docs/**/*.md"), ROOT / "README.md",
                ROOT / "Makefile", ROOT / ".ci" / "run", ROOT / "pyproject.toml",
                *(p for p in ROOT.glob("deploy/**/*") if p.is_file()),
                *ROOT.glob("data/**/README.md")])
TEXTS.remove(Path(__file__).resolve())  # (its examples of ways out are meant to be caught)

_LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")  # a markdown link, and its target
_UP = re.compile(r"(?<![.\w])((?:\.\./)+[\w.\-/]*)")  # ../x, not the ellipsis of `.../key`
_PARENTS = re.compile(
    r"Path\(__file__\)(?:\.resolve\(\))?((?:\.parent(?!s))*)(?:\.parents\[(\d+)\])?")
_ROOT_UP = re.compile(r"\b(?:ROOT|REPO)\.parent\b")  # the repository root's parent
_ABSOLUTE = re.compile(r"""["'`\s(](/(?:work|home|root|opt|srv|mnt|media)/[^\s"'`)]*)""")
_DESIGN = re.compile(r"\bshared/(?:bench|docs|seeds)\b")


def _inside(path: Path) -> bool:
    return path.resolve().is_relative_to(ROOT)


def escapes(file: Path, text: str) -> list[str]:
    """Every way `text` (the contents of `file`) refers to something outside the repository."""
    found = []
    for target in _LINK.findall(text):  # links resolve from the document's own folder
        if "://" not in target and not target.startswith("#") \
                and not _inside(file.parent / target.split("#")[0]):
            found.append(f"link {target}")
    rest = _LINK.sub("", text)
    # Commands run from the root; Python and compose files resolve paths from their folder.
    base = file.parent if file.suffix in (".py", ".yaml") else ROOT
    found += [f"path {p}" for p in _UP.findall(rest) if not _inside(base / p)]
    for m in _PARENTS.finditer(rest):
        up = len(m.group(1)) // len(".parent") + (int(m.group(2)) + 1 if m.group(2) else 0)
        if up > len(file.relative_to(ROOT).parts):  # (that many steps up is the root)
            found.append(f"{m.group(0)} (above the repository)")
    found += [f"{m} (above the repository)" for m in _ROOT_UP.findall(rest)]
    found += [f"absolute path {m}" for m in _ABSOLUTE.findall(rest)]
    found += [f"{m} (the team's shared folder)" for m in _DESIGN.findall(rest)]
    return found


@pytest.mark.parametrize("file", TEXTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_refers_to_repository_paths_only(file: Path) -> None:
    assert escapes(file, file.read_text(encoding="utf-8")) == []


@pytest.mark.parametrize("where, text, kind", [
    ("tests/x/t.py", "J30 = Path(__file__).resolve().parents[3] / 'shared'", "above"),
    ("tests/t.py", "J30 = Path(__file__).parent.parent.parent / 'shared'", "above"),
    ("tests/x/t.py", "PSPLIB = REPO.parent / 'bench'", "above"),
    ("README.md", "muster bench quality --suite ../shared/bench/psplib/j30", "path"),
    ("tests/x/t.py", "open('../../../x.sm')", "path"),
    ("docs/x.md", "see [the design](../../docs/architecture.md)", "link"),
    ("Makefile", "cp /work/shared/seeds/x .", "absolute"),
    ("docs/x.md", "data in shared/bench/psplib", "shared"),
])
def test_each_way_out_is_caught(where: str, text: str, kind: str) -> None:
    assert any(kind in e for e in escapes(ROOT / where, text))


def test_paths_inside_are_fine() -> None:
    doc = ROOT / "docs" / "x.md"
    assert escapes(doc, "[readme](../README.md), keys `.../alive/*`, data/psplib/j30") == []
    assert escapes(ROOT / "tests" / "x" / "t.py",
                   "Path(__file__).resolve().parents[2] / 'data'; Path(__file__).parent") == []
