import os
import stat

import pytest

from deixis.errors import DeixisError
from deixis.fileio import atomic_path, atomic_paths, check_output_file, load_yaml, staged_files, write_text_atomic


def test_atomic_path_leaves_nothing_on_failure_and_keeps_the_old_file(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("interrupted")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def test_atomic_output_has_the_usual_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        write_text_atomic(tmp_path / "a" / "b.txt", "x")
    finally:
        os.umask(old)
    mode = stat.S_IMODE((tmp_path / "a" / "b.txt").stat().st_mode)
    assert mode == 0o644


def test_a_set_of_outputs_is_moved_in_together_or_not_at_all(tmp_path):
    a, b = tmp_path / "sweep.json", tmp_path / "sweep.png"
    a.write_text("old json")
    b.write_text("old png")
    with pytest.raises(RuntimeError):
        with atomic_paths([a, b]) as (ta, tb):
            ta.write_text("new json")  # the first is complete, the second never comes
            raise RuntimeError("interrupted")
    assert (a.read_text(), b.read_text()) == ("old json", "old png")
    with atomic_paths([a, b]) as (ta, tb):
        ta.write_text("new json")
        tb.write_text("new png")
    assert (a.read_text(), b.read_text()) == ("new json", "new png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.json", "sweep.png"]


def test_an_output_checked_as_new_that_another_command_wrote_meanwhile_is_refused(tmp_path):
    out = check_output_file(tmp_path / "cc.bvh")  # free when the command starts
    with pytest.raises(DeixisError, match="was written by another command while this one ran"):
        with atomic_path(out) as tmp:
            tmp.write_text("mine")
            out.write_text("theirs")  # the other command commits first
    assert out.read_text() == "theirs"
    check_output_file(out, force=True)  # --force: replacing it is what was asked
    write_text_atomic(out, "mine")
    assert out.read_text() == "mine"


def test_staged_files_replace_a_runs_files_together_and_keep_others(tmp_path):
    (tmp_path / "tables.md").write_text("old")
    (tmp_path / "notes.txt").write_text("the user's")
    with pytest.raises(KeyboardInterrupt):
        with staged_files(tmp_path) as stage:
            write_text_atomic(stage / "tables.md", "new")
            raise KeyboardInterrupt
    assert (tmp_path / "tables.md").read_text() == "old"
    with staged_files(tmp_path) as stage:
        write_text_atomic(stage / "tables.md", "new")
        write_text_atomic(stage / "tables.md", (stage / "tables.md").read_text() + " and appended")
        write_text_atomic(stage / "results.json", "{}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "results.json", "tables.md"]
    assert (tmp_path / "tables.md").read_text() == "new and appended"


def test_yaml_keys_are_unique_and_merges_still_work():
    import yaml

    with pytest.raises(yaml.YAMLError, match=r"duplicate key 'b' \(first on line 2\)"):
        load_yaml("a: 1\nb: 2\nc: {d: 1}\nb: 3\n")
    with pytest.raises(yaml.YAMLError, match="duplicate key 'd'"):
        load_yaml("c: {d: 1, d: 2}\n")
    assert load_yaml("base: &b {x: 1, y: 2}\nderived:\n  <<: *b\n  y: 3\n")["derived"] == {"x": 1, "y": 3}
