"""Every document or repository path the repository cites exists in the repository.

The model brief the toolkit was written from is not shipped, so nothing may send a reader
to it: a citation of a Markdown file, or of a path under ``docs/``, ``examples/``,
``benchmarks/``, ``tests/`` or ``.ci/``, in any tracked text file (README, docs, code,
docstrings, CLI help, tests, CHANGELOG) must resolve inside the repository.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

#: files the toolkit *writes* (named as outputs, not as documents to read here)
GENERATED = {"report.md"}
#: what building the documentation site writes (docs/site.md)
BUILT = ("docs/_build", "docs/auto_examples", "docs/sg_execution_times")

_MD = re.compile(r"(?<![\w/.-])([\w./-]*[\w-]\.md)\b")
_PATH = re.compile(r"(?<![\w/.-])((?:docs|examples|benchmarks|tests|\.ci)/[\w./-]*[\w-])")
#: documents of the model brief that must never be cited (they are not shipped)
_BRIEF = re.compile(r"\b(MODEL|MODEL_FLEX|OUTPUTS|STYLE|ARCHITECTURE)\.md\b")


def _tracked_text_files() -> list[Path]:
    try:
        out = subprocess.run(
            ["git", "ls-files", "-co", "--exclude-standard"],
            cwd=ROOT, capture_output=True, text=True, check=True,
        ).stdout.split()  # fmt: skip
        files = [ROOT / f for f in out]
    except (OSError, subprocess.CalledProcessError):  # not a git checkout: walk the tree
        skip = {".git", ".venv", "build", "_build", "__pycache__"}
        files = [p for p in ROOT.rglob("*") if not skip & set(p.relative_to(ROOT).parts)]
    keep = {".py", ".md", ".toml", ".txt", ".cfg", ".ini", ".csv", ".rst", ".html", ""}
    return [f for f in files if f.is_file() and f.suffix in keep and "_build" not in f.parts]


def _resolves(ref: str, source: Path) -> bool:
    ref = ref.rstrip(".")
    bases = (ROOT, source.parent, ROOT / "docs", ROOT / "src")
    return any((base / ref).exists() for base in bases)


def _citations() -> list[tuple[str, int, str]]:
    found = []
    for path in _tracked_text_files():
        if path.resolve() == Path(__file__).resolve() or path.name == ".gitignore":
            continue  # this file names missing files on purpose; .gitignore names outputs
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        rel = str(path.relative_to(ROOT))
        for n, line in enumerate(text.splitlines(), 1):
            matches = [*_MD.finditer(line), *_PATH.finditer(line)]
            refs = [m.group(1) for m in matches if line[m.end(1) : m.end(1) + 1] != "*"]
            for ref in dict.fromkeys(refs):
                if "X_Y" in ref or Path(ref).name in GENERATED or ref.startswith(BUILT):
                    continue
                if not _resolves(ref, path):
                    found.append((rel, n, ref))
    return found


def test_every_cited_document_and_path_is_in_the_repository():
    missing = _citations()
    assert not missing, "citations that do not resolve in the repository:\n" + "\n".join(
        f"  {f}:{n}: {ref}" for f, n, ref in missing
    )


def test_the_unshipped_model_brief_is_never_cited():
    hits = []
    for path in _tracked_text_files():
        if path.resolve() == Path(__file__).resolve():
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        for n, line in enumerate(text.splitlines(), 1):
            if _BRIEF.search(line):
                hits.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not hits, "\n".join(hits)


@pytest.mark.parametrize(
    ("line", "expected"),
    [
        ("see NOTES.md §3", ["NOTES.md"]),
        ("(docs/models.md §5.4)", ["docs/models.md"]),
        ("run examples/train_on_flexible_spans.toml", ["examples/train_on_flexible_spans.toml"]),
    ],
)
def test_the_scanner_finds_citations(line, expected):
    """The patterns catch what they are meant to (so the tests above can fail)."""
    assert _MD.findall(line) + [p for p in _PATH.findall(line) if not p.endswith(".md")] == expected
    assert not _resolves("NOTES.md", ROOT / "README.md")
