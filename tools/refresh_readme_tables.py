"""Regenerate the README's and docs pages' generated result blocks (``<!-- generated: COMMAND; machine: ...; ... -->``) by
running what each block names, on this machine, and writing its output in place with this machine's name:

- ``deixis evaluate NAMES...``: Tables III-IV, the ``tables.md`` of evaluating those bundled policies on the
  default dataset's test split (the block's command is rewritten to name every bundled policy);
- ``tools/training_table.py``: the table of bundled policies;
- ``deixis analyze``: Tables I-II of the default dataset, as the command prints them;
- ``deixis evaluate NAMES... --referential``: Table V, the ``referential.md`` of those policies (as named).

Run from the repository root after bundling or retraining a policy: ``.venv/bin/python tools/refresh_readme_tables.py``
(``--only referential``, ``evaluate``, ``analyze`` or ``training``: that block alone, the others left as they are).
``tests/test_readme_tables.py`` then checks the blocks against what the commands print.
"""

from __future__ import annotations

import contextlib
import io
import re
import tempfile
from pathlib import Path

import torch

from deixis.default_data import default_dataset
from deixis.evaluation.runner import evaluate
from deixis.fileio import write_text_atomic
from deixis.provenance import cpu_model
from deixis.rl.policy import bundled_policies, load_policy

ROOT = Path(__file__).resolve().parents[1]
# A block's body never reaches into the next block (an empty body must not swallow its neighbour).
BLOCK = re.compile(r"<!-- generated: (?P<command>[^;]+); machine: (?P<machine>[^;]+); (?P<rest>[^>]*)-->\n"
                   r"(?P<body>(?:(?!<!-- generated:).)*?)<!-- end generated -->", re.S)


def tables_iii_iv() -> tuple[str, str]:
    names = bundled_policies()
    with tempfile.TemporaryDirectory() as tmp:
        result = evaluate([load_policy(n) for n in names], default_dataset(progress=False), Path(tmp))
        return f"deixis evaluate {' '.join(names)} (its tables.md, verbatim)", result.paths["markdown"].read_text()


def table_v(names: list[str]) -> str:
    from deixis.evaluation.protocol import heldout_episodes
    from deixis.evaluation.referential_report import evaluate_referential

    dataset = default_dataset(progress=False)
    with tempfile.TemporaryDirectory() as tmp:
        paths = evaluate_referential([load_policy(n) for n in names], names, heldout_episodes(dataset), Path(tmp),
                                     synthetic=dataset.synthetic)
        return paths["referential_md"].read_text()


def referential_names(command: str) -> list[str]:
    """The policies a ``deixis evaluate NAMES... --referential`` block names: the words between the two."""
    words = command.split()
    return words[2 : words.index("--referential")]


def tables_i_ii() -> str:
    from deixis.analysis import tables as tb
    from deixis.analysis.report import analyze_dataset

    data = tb.build_tables(analyze_dataset(default_dataset(progress=False), progress=False))
    return tb.tables_i_ii_markdown(data)


def training_table() -> str:
    import training_table as module  # tools/, this script's folder, is on sys.path when it runs

    out = io.StringIO()
    with tempfile.TemporaryDirectory() as tmp, contextlib.redirect_stdout(out):
        module.main(["--out", str(Path(tmp) / "t.json")])
    return out.getvalue()


def block_kind(command: str) -> str | None:
    """Which of the generated blocks a block's command names."""
    if command.startswith("deixis evaluate"):
        return "referential" if "--referential" in command else "evaluate"
    if command.startswith("deixis analyze"):
        return "analyze"
    if command.startswith(".venv/bin/python tools/training_table.py"):
        return "training"
    return None


def main(argv: list[str] | None = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(description="Regenerate the README's generated result blocks.")
    parser.add_argument("--only", choices=("referential", "evaluate", "analyze", "training"), default=None,
                        help="regenerate that block alone")
    args = parser.parse_args(argv)
    machine = f"{cpu_model()}, torch kernels {torch.backends.cpu.get_cpu_capability()}"
    documents = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]  # where the blocks stand

    def replace(m: re.Match) -> str:
        command = m["command"]
        if args.only is not None and block_kind(command) != args.only:
            return m[0]
        if command.startswith("deixis evaluate") and "--referential" in command:
            body = table_v(referential_names(command))
        elif command.startswith("deixis evaluate"):
            command, body = tables_iii_iv()
        elif command.startswith("deixis analyze"):
            body = tables_i_ii()
        elif command.startswith(".venv/bin/python tools/training_table.py"):
            body = training_table()
        else:
            return m[0]
        print(f"refreshed: {command}")
        return f"<!-- generated: {command}; machine: {machine}; {m['rest']}-->\n{body.strip()}\n<!-- end generated -->"

    for path in documents:
        text = path.read_text()
        if BLOCK.search(text):
            write_text_atomic(path, BLOCK.sub(replace, text))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
