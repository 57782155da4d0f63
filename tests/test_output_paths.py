"""Every path a user names for output: checked before the work, one line and exit 2 when it cannot be
used, nothing overwritten and nothing half-written left behind."""

import os
from pathlib import Path

import pytest

from hrc.cli import main

ROOT = Path(__file__).resolve().parents[1]
EKET = ROOT / "data" / "trees" / "eket.yaml"
HEAD = ROOT / "docs" / "head_camera.png"


@pytest.fixture
def read_only(tmp_path) -> Path:
    """A folder nobody may write in: permission bits for a user, sysfs for root (who ignores the bits)."""
    if os.geteuid() == 0:
        yield Path("/sys")
        return
    folder = tmp_path / "read_only"
    folder.mkdir()
    folder.chmod(0o555)
    yield folder
    folder.chmod(0o755)


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


DRAWERS = {
    "tree show": lambda out: ["tree", "show", str(EKET), "--out", str(out)],
    "dialogue draw": lambda out: ["dialogue", "draw", "missed", "--out", str(out)],
    "perception detect": lambda out: ["perception", "detect", str(HEAD), "--out", str(out)],
}


@pytest.mark.parametrize("command", sorted(DRAWERS))
def test_an_existing_picture_is_never_overwritten(tmp_path, capsys, command):
    out = tmp_path / "picture.png"
    out.write_bytes(b"keep me")
    assert main(DRAWERS[command](out)) == 2
    assert "already exists; nothing is overwritten" in one_line(capsys)
    assert out.read_bytes() == b"keep me" and sorted(p.name for p in tmp_path.iterdir()) == ["picture.png"]


@pytest.mark.parametrize("command", sorted(DRAWERS))
@pytest.mark.parametrize("where, expected", [
    (lambda tmp, ro: tmp, "is a folder"),
    (lambda tmp, ro: tmp / "picture.txt", "give a file name ending in"),
    (lambda tmp, ro: ro / "picture.png", "cannot write in"),
    (lambda tmp, ro: tmp / "nowhere" / "picture.png", "does not exist"),
])
def test_an_unusable_picture_path_is_one_line_and_leaves_nothing(tmp_path, read_only, capsys, command, where, expected):
    out = where(tmp_path, read_only)
    before = sorted(tmp_path.rglob("*"))
    assert main(DRAWERS[command](out)) == 2
    err = one_line(capsys)
    assert str(out) in err and expected in err
    assert sorted(tmp_path.rglob("*")) == before           # no .tmp, no .part, no folder


def test_dialogue_run_record_must_be_a_folder_it_can_write(tmp_path, read_only, capsys):
    a_file = tmp_path / "prompts.wav"
    a_file.write_bytes(b"")
    base = ["dialogue", "run", "missed", "--object", "blue_leg", "--answers", str(ROOT / "audio_fixtures/yes_us_150.wav")]
    assert main(base + ["--record", str(a_file)]) == 2
    assert f"--record {a_file}: is a file; give a folder" in one_line(capsys)
    assert main(base + ["--record", str(read_only / "prompts")]) == 2
    assert f"--record {read_only / 'prompts'}: cannot create the folder" in one_line(capsys)


def test_hrc_run_out_in_a_read_only_folder_is_one_line(read_only, capsys):
    assert main(["run", "--out", str(read_only / "report")]) == 2
    assert f"{read_only / 'report'}: cannot create the report folder in {read_only}" in one_line(capsys)


@pytest.mark.parametrize("args, expected", [
    (["--hold", "red_chair"], "--hold red_chair: no such part"),
    (["--noise", "-1"], "--noise: -1.0 is outside 0..100"),
    (["--noise", "nan"], "--noise: nan is not a finite number; give a number in 0..100"),
    (["--noise", "1e12"], "--noise: 1000000000000.0 is outside 0..100"),
])
def test_sim_view_checks_everything_before_it_creates_out(tmp_path, capsys, args, expected):
    out = tmp_path / "view"
    assert main(["sim", "view", "--out", str(out), *args]) == 2
    assert expected in one_line(capsys)
    assert not out.exists()
