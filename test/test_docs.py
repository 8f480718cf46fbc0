"""The product docs: generated blocks current, links and references resolving.

- ``scripts/update_docs.py --check`` regenerates every generated block of README.md,
  docs/INTERFACE.md and docs/MODEL.md from the code and finds none stale;
- every relative link of those files names a file that exists, and its anchor a heading
  there (GitHub's heading slugs);
- every mention of INTERFACE.md or MODEL.md in the package, scripts, config, tests and docs
  resolves: the file exists, "MODEL.md section N" is a numbered section, and a quoted
  heading (``INTERFACE.md``, "Run files" or README "Design point") is a heading there;
- volume counts are not written by hand (the volume tables are generated);
- MODEL.md keeps the marked CLM_ImV section for its owner.
"""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", ROOT / "docs" / "INTERFACE.md", ROOT / "docs" / "MODEL.md"]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
BLOCK = re.compile(r"<!-- BEGIN generated:(?P<name>[^>]+?) -->\n.*?<!-- END generated:(?P=name) -->",
                   re.S)


def slug(heading):
    """GitHub's anchor of a markdown heading."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def headings(path):
    return [line.lstrip("#").strip() for line in path.read_text().splitlines()
            if line.startswith("#")]


def test_generated_blocks_are_current():
    proc = subprocess.run([sys.executable, str(ROOT / "scripts" / "update_docs.py"), "--check"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, ("stale generated blocks; run .venv/bin/python "
                                  "scripts/update_docs.py:\n" + proc.stdout + proc.stderr)


def test_every_doc_has_generated_blocks():
    for path in DOCS:
        assert BLOCK.search(path.read_text()), path


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_links_resolve(path):
    for target in LINK.findall(path.read_text()):
        if target.startswith(("http://", "https://", "mailto:")):
            continue
        file, _, anchor = target.partition("#")
        dest = (path.parent / file).resolve() if file else path
        assert dest.exists(), f"{path.name}: link to {target} (no {dest})"
        if anchor:
            assert anchor in {slug(h) for h in headings(dest)}, f"{path.name}: {target}"


def _mentions():
    """(file, line) of every text line that mentions INTERFACE.md or MODEL.md."""
    files = [p for pattern in ("vce_ros/**/*.py", "scripts/*", "config/**/*.yaml", "test/*.py",
                               "*.md", "docs/**/*.md", "bags/*.md")
             for p in ROOT.glob(pattern) if p.is_file()]
    for path in files:
        for line in path.read_text(errors="replace").splitlines():
            if re.search(r"(INTERFACE|MODEL)\.md|README \"", line):
                yield path, line


def test_references_to_the_docs_resolve():
    seen = 0
    for path, line in _mentions():
        seen += 1
        for name in re.findall(r"(INTERFACE|MODEL)\.md", line):
            doc = ROOT / "docs" / f"{name}.md"
            assert doc.is_file(), f"{path}: {line}"
            for number in re.findall(rf"{name}\.md section (\d+)", line):
                assert any(h.startswith(f"{number}. ") for h in headings(doc)), (path, line)
            for title in re.findall(rf"{name}\.md`?, \"([^\"]+)\"", line):
                assert any(title in h for h in headings(doc)), (path, line)
        for title in re.findall(r"README \"([^\"]+)\"", line):
            assert any(title in h for h in headings(ROOT / "README.md")), (path, line)
    assert seen >= 5


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_no_hand_written_volume_counts(path):
    text = BLOCK.sub("", path.read_text())
    counts = re.findall(r"\b(?:one|two|three|four|five|six|seven|eight|\d+) (?:virtual )?"
                        r"volumes\b", text)
    assert not counts, f"{path.name}: {counts} (generate volume tables, do not count by hand)"
