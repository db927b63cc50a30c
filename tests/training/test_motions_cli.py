"""``python -m training.motions``: the show command writes a PNG; bad input is refused."""

from __future__ import annotations

from training.motions.__main__ import main


def test_show_writes_a_png(tmp_path, capsys):
    out = tmp_path / "clip.png"
    assert main(["show", "forehand_drive", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "wrote" in capsys.readouterr().out


def test_bad_arguments(tmp_path, capsys):
    assert main(["show", str(tmp_path / "nope.npz")]) == 1
    assert "no clip file" in capsys.readouterr().err
    assert main(["synthesize", "--out", str(tmp_path), "--only", "no_such_clip"]) == 2
    assert "unknown clip names" in capsys.readouterr().err
