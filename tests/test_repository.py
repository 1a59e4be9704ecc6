"""The repository stands on its own: every file or link its documents name is in it."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")  # a Markdown link's target, less its anchor
# A repository path in backticks, e.g. `benchmarks/results/x.json` or `tools/refresh_readme_tables.py:42`.
PATH = re.compile(r"`((?:src|tests|benchmarks|tools|docs|configs|\.ci)/[^`\s*{}<>]+?)`")


def test_every_link_and_path_in_the_documents_is_a_file_of_the_repository():
    missing = []
    for doc in DOCUMENTS:
        text = doc.read_text()
        for target in LINK.findall(text):
            if re.match(r"[a-z]+:", target):  # https:, mailto:
                continue
            path = (doc.parent / target).resolve()
            if not path.exists() or not path.is_relative_to(ROOT):
                missing.append(f"{doc.name}: link {target}")
        for named in PATH.findall(text):
            if not (ROOT / named.rstrip(".,;").split(":")[0]).exists():
                missing.append(f"{doc.name}: {named}")
    assert not missing, missing


def test_design_document_exists_and_names_its_sections():
    design = (ROOT / "docs" / "design.md").read_text()
    for heading in ("Architecture and data flow", "Conventions", "The humanoid", "Evaluation protocol",
                    "What we learned"):
        assert heading in design, heading
