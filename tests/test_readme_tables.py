"""The README's result tables are what their commands print: Tables I-II (`deixis analyze` of the default
dataset), Tables III-IV (`deixis evaluate` of the bundled policies on the synthetic test split), Table V
(`deixis evaluate ... --referential`) and the table of bundled policies (`tools/training_table.py`). `tools/refresh_readme_tables.py` regenerates them.

The tables are made from the default dataset, the shipped copy (``default_dataset()``), as the commands make them:
the generator's own output differs in its last bits between CPU types and MuJoCo versions, and a rollout
amplifies them (regenerated on an AMD EPYC with MuJoCo 4.2, dm16's jerk moved 17%).

Every digit must match, on every CPU. Why exact is right for each block:
- Tables I-II: numpy and scipy over the shipped takes (filters, speeds, thresholds), no torch and no
  simulation; nothing in them depends on the CPU beyond the last bits, far below the printed digits.
- Tables III-IV and V: fixed episodes from the shipped split, MuJoCo stepped on one thread, the policy's
  forward pass on one torch thread (``Policy.act``). The one CPU-dependent step is float32 rounding in the
  policy's matrix products (AVX2 and AVX-512 kernels may differ in the last bit); measured, it does not reach
  a printed digit: on an AMD EPYC with AVX-512 kernels all 780 numbers of these blocks, made on AVX2 kernels,
  came out identical.
- The table of bundled policies: its policy rows are read from the bundled summary files; the one simulated row
  (standing still, action 0) uses no network at all. Identical on the same AVX-512 machine (106 numbers).
Training itself is what does drift across CPU types (the README's "What reproduces exactly" section), and no
block here retrains anything. A failure on a CPU other than the one a block names is therefore a finding to
report (with the machine), not noise: this test does not widen the comparison for it."""

import importlib.util
import re
from pathlib import Path

import pytest
import torch

from deixis.default_data import default_dataset
from deixis.evaluation.runner import evaluate
from deixis.provenance import cpu_model
from deixis.rl.policy import bundled_policies, load_policy

ROOT = Path(__file__).resolve().parents[1]


def load_script(relative: str):
    spec = importlib.util.spec_from_file_location(Path(relative).stem, ROOT / relative)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# The blocks as the tool that writes them reads them (a body never reaches into the next block).
BLOCK = load_script("tools/refresh_readme_tables.py").BLOCK
NUMBER = re.compile(r"-?\d+\.\d+|-?\d+")


#: Where the generated blocks stand: the README (Tables III-IV) and the documentation pages (the others).
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def readme_blocks() -> dict[str, tuple[str, str]]:
    blocks = {}
    for path in DOCUMENTS:
        for m in BLOCK.finditer(path.read_text()):
            assert m["command"] not in blocks, f"two generated blocks for {m['command']!r}"
            blocks[m["command"]] = (m["machine"], m["body"])
    return blocks


def this_machine() -> str:
    return f"{cpu_model()}, torch kernels {torch.backends.cpu.get_cpu_capability()}"


def assert_same_table(produced: str, machine: str, expected: str) -> None:
    if produced.strip() == expected.strip():
        return
    changed = [(got, want) for got, want in zip(NUMBER.findall(produced), NUMBER.findall(expected)) if got != want]
    where = "" if machine == this_machine() else f" (the block was made on {machine}; this is {this_machine()})"
    detail = f"first changed numbers (got, README): {changed[:8]}" if changed else "rows or words differ"
    raise AssertionError(f"the table differs from the README's{where}; {detail}")


@pytest.fixture(scope="module")
def shipped():
    """The default dataset, as ``deixis evaluate`` and ``deixis analyze`` open it (the shipped copy)."""
    return default_dataset(progress=False)


def block_for(prefix: str, referential: bool = False) -> tuple[str, str]:
    blocks = readme_blocks()
    found = [k for k in blocks if k.startswith(prefix) and ("--referential" in k) == referential]
    assert len(found) == 1, f"README has no single generated block for {prefix!r}: {list(blocks)}"
    return blocks[found[0]]


@pytest.mark.pinned  # fast (seconds): runs first, with tests/test_pinned_formulas.py
def test_tables_iii_iv_are_what_deixis_evaluate_prints(tmp_path, shipped):
    names = bundled_policies()
    machine, expected = block_for(f"deixis evaluate {' '.join(names)}")
    result = evaluate([load_policy(n) for n in names], shipped, tmp_path)
    assert_same_table(result.paths["markdown"].read_text(), machine, expected)


@pytest.mark.slow  # 30 s: the referential evaluation; its observer constants are pinned fast in test_pinned_formulas.py
def test_table_v_is_what_deixis_evaluate_referential_prints(shipped):
    tool = load_script("tools/refresh_readme_tables.py")
    command = next(k for k in readme_blocks() if "--referential" in k)
    names = tool.referential_names(command)
    assert names and set(names) <= set(bundled_policies())
    machine, expected = block_for(f"deixis evaluate {' '.join(names)}", referential=True)
    assert_same_table(tool.table_v(names), machine, expected)  # on the default dataset, as the tool makes it


@pytest.mark.pinned  # fast (seconds): runs first, with tests/test_pinned_formulas.py
def test_training_table_is_what_its_script_prints(tmp_path, capsys, shipped):
    script = load_script("tools/training_table.py")
    assert script.main(["--out", str(tmp_path / "t.json")]) == 0
    machine, expected = block_for(".venv/bin/python tools/training_table.py")
    assert_same_table(capsys.readouterr().out, machine, expected)


@pytest.mark.pinned  # fast (seconds): runs first, with tests/test_pinned_formulas.py
def test_tables_i_ii_are_what_deixis_analyze_prints(shipped):
    from deixis.analysis import tables as tb
    from deixis.analysis.report import analyze_dataset

    data = tb.build_tables(analyze_dataset(shipped, progress=False))
    machine, expected = block_for("deixis analyze")
    assert_same_table(tb.tables_i_ii_markdown(data), machine, expected)


def test_the_check_catches_a_changed_digit():
    machine, expected = block_for("deixis evaluate")
    changed = expected.replace("0.56 ± 0.05", "0.57 ± 0.05", 1)
    assert changed != expected
    for machine in (this_machine(), "another CPU, torch kernels DEFAULT"):  # no CPU widens the comparison
        with pytest.raises(AssertionError, match=r"\('0\.57', '0\.56'\)"):
            assert_same_table(changed, machine, expected)
