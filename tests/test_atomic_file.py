"""atomic_write: the target is replaced whole on success and untouched on failure."""

from __future__ import annotations

import pytest

from hb_drake.atomic_file import atomic_write


def test_replaces_whole_file(tmp_path):
    p = tmp_path / "sub" / "f.txt"
    with atomic_write(p, "w") as f:
        f.write("one")
    with atomic_write(p, "w") as f:
        f.write("two")
    assert p.read_text() == "two"
    assert [x.name for x in p.parent.iterdir()] == ["f.txt"]


def test_failure_keeps_old_file_and_leaves_no_temporary(tmp_path):
    p = tmp_path / "f.bin"
    p.write_bytes(b"old")
    with pytest.raises(RuntimeError):
        with atomic_write(p) as f:
            f.write(b"half")
            raise RuntimeError("crash mid-write")
    assert p.read_bytes() == b"old"
    assert [x.name for x in tmp_path.iterdir()] == ["f.bin"]


def test_bad_mode_refused(tmp_path):
    with pytest.raises(ValueError, match="mode"):
        with atomic_write(tmp_path / "x", "a"):
            pass
