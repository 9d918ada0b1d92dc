"""Files are written whole or not at all."""

import os
from pathlib import Path

import pytest

from biped.files import write_atomic


def test_write_atomic_writes_whole_file_with_normal_mode(tmp_path: Path) -> None:
    target = write_atomic(tmp_path / "a.csv", "t,x\n0,1\n")
    assert target.read_text() == "t,x\n0,1\n"
    assert target.stat().st_mode & 0o644 == 0o644
    assert [p.name for p in tmp_path.iterdir()] == ["a.csv"]


def test_failed_write_leaves_no_partial_file(tmp_path: Path) -> None:
    with pytest.raises(TypeError):
        write_atomic(tmp_path / "b.csv", 42)  # type: ignore[arg-type]
    assert list(tmp_path.iterdir()) == []


def test_existing_file_is_replaced_not_truncated_in_place(tmp_path: Path) -> None:
    target = tmp_path / "c.html"
    target.write_text("old")
    inode = target.stat().st_ino
    write_atomic(target, "new")
    assert target.read_text() == "new" and target.stat().st_ino != inode
    assert os.listdir(tmp_path) == ["c.html"]
