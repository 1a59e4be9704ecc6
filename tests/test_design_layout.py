"""docs/design.md's "Where things live" (section 2.3) matches the folders: every path it names exists, every
module named beside a folder is in that folder, and every package, top-level module and data folder of
``src/deixis/`` and every folder at the repository's root has a row, so the map cannot go stale."""

import fnmatch
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "deixis"
DESIGN = ROOT / "docs" / "design.md"
ROW = re.compile(r"^\| `([^`]+)` \| (.*) \|$")
#: A backticked name in a folder's row that names something in that folder: a file with a suffix or a folder.
ENTRY = re.compile(r"^[\w.-]+\.(?:py|xml|yaml)$|^[\w-]+/$")


def section(text: str) -> str:
    start = text.index("### 2.3 Where things live")
    end = re.compile(r"^##", re.M).search(text, start + 4)
    return text[start:end.start() if end else len(text)]


def tables(text: str) -> dict[str, dict[str, str]]:
    """{"package" | "root": {path: what it is for}} from the section's two tables."""
    out: dict[str, dict[str, str]] = {"package": {}, "root": {}}
    current = None
    for line in text.splitlines():
        if line.startswith("**The package"):
            current = "package"
        elif line.startswith("**The repository's root"):
            current = "root"
        elif current and (m := ROW.match(line)):
            out[current][m[1]] = m[2]
    return out


def ignored(name: str) -> bool:
    """Whether the repository's .gitignore keeps a top-level folder out of git."""
    for pattern in (ROOT / ".gitignore").read_text().split():
        if fnmatch.fnmatch(name, pattern.strip("/")):
            return True
    return False


def problems(text: str, package: Path = PACKAGE, root: Path = ROOT) -> list[str]:
    rows = tables(section(text))
    found = []
    for table, base in (("package", package), ("root", root)):
        for path, what in rows[table].items():
            target = base / path
            if not (target.is_dir() if path.endswith("/") else target.is_file()):
                found.append(f"{table} row `{path}` names nothing")
                continue
            if target.is_dir():
                for name in re.findall(r"`([^`]+)`", what):
                    if ENTRY.match(name) and not (target / name).exists():
                        found.append(f"`{path}` names `{name}`, which is not in it")
    named = set(rows["package"])
    for child in sorted(package.iterdir()):
        if child.name.startswith((".", "_")):  # __init__.py, __pycache__
            continue
        key = child.name + "/" if child.is_dir() else child.name
        if (child.is_dir() or child.suffix == ".py") and key not in named:
            found.append(f"src/deixis/{key} has no row")
    for init in sorted(package.glob("*/*/**/__init__.py")):  # packages inside packages: named in the parent's row
        sub = init.parent
        parent = sub.parent.relative_to(package).as_posix() + "/"
        if f"`{sub.name}/`" not in rows["package"].get(parent, ""):
            found.append(f"src/deixis/{parent}{sub.name}/ is not named in `{parent}`'s row")
    for child in sorted(root.iterdir()):
        if child.is_dir() and not child.name.startswith(".") and not ignored(child.name):
            if child.name + "/" not in rows["root"]:
                found.append(f"{child.name}/ at the root has no row")
    return found


def test_the_map_matches_the_folders():
    assert problems(DESIGN.read_text()) == []


def test_the_check_catches_a_missing_row_a_stale_name_and_a_wrong_module():
    text = DESIGN.read_text()
    body = section(text)
    without_outputs = "\n".join(line for line in body.splitlines() if not line.startswith("| `outputs/` |"))
    assert problems(text.replace(body, without_outputs)) == ["src/deixis/outputs/ has no row"]
    stale = body.replace("| `multirun.py` |", "| `multiruns.py` |")
    assert problems(text.replace(body, stale)) == ["package row `multiruns.py` names nothing",
                                                   "src/deixis/multirun.py has no row"]
    wrong = body.replace("`live.py` (`LiveSession`", "`session.py` (`LiveSession`")
    assert problems(text.replace(body, wrong)) == ["`outputs/` names `session.py`, which is not in it"]
