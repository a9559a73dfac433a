"""The physics reference docs/physics.md: every section the code cites exists, and nothing cites
a document outside the repository (an index file or an issue tracker)."""
from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CITED = ("src", "scripts", "workflow", "templates", "tests", "Snakefile", "config.yaml", "README.md")
SUFFIXES = {".py", ".smk", ".yaml", ".yml", ".tmpl", ".cpp", ".h", ".md", ".txt", ".sh", ""}


def _sources():
    for name in CITED:
        p = ROOT / name
        files = [p] if p.is_file() else sorted(q for q in p.rglob("*") if q.is_file())
        for f in files:
            if f.suffix in SUFFIXES and "__pycache__" not in f.parts and f.name != Path(__file__).name:
                yield f


def _sections():
    text = (ROOT / "docs" / "physics.md").read_text()
    return {int(m) for m in re.findall(r"^## §(\d+) ", text, flags=re.M)}


def test_cited_sections_exist():
    have = _sections()
    assert have == set(range(1, len(have) + 1)), f"sections of docs/physics.md not numbered 1..n: {sorted(have)}"
    cited = {}
    for f in _sources():
        for line in f.read_text(errors="replace").splitlines():
            for m in re.finditer(r"docs/physics\.md §(\d+)((?:-§?\d+|, ?§\d+| and §\d+)*)", line):
                for n in re.findall(r"\d+", m.group(0).split("§", 1)[1]):
                    cited.setdefault(int(n), f.relative_to(ROOT))
    assert cited, "no citation of docs/physics.md found"
    missing = {n: str(f) for n, f in cited.items() if n not in have}
    assert not missing, f"cited sections missing from docs/physics.md: {missing}"


def test_no_citation_outside_the_repository():
    bad = []
    for f in _sources():
        for i, line in enumerate(f.read_text(errors="replace").splitlines(), 1):
            if re.search(r"\bSPEC\b|SPEC\.md|\bissue \d+|\bissue #\d+", line):
                bad.append(f"{f.relative_to(ROOT)}:{i}: {line.strip()}")
    assert not bad, "citations of documents outside the repository:\n" + "\n".join(bad)
