"""How every output file is written: a fresh temporary name beside it, the user's umask, never an overwrite.

Each case was seen: a user's '.NAME.part.png' (or '.partial.png') was overwritten by the temporary file of
an output called NAME.png; 'asr calibrate --out' and 'sim view --out' overwrote existing files, and
'asr calibrate --out' was checked only after all the work.
"""

import os
import stat
from pathlib import Path

import pytest

from hrc.cli import main
from hrc.report import Report
from kit.outputs import umask, write_atomically, write_new_file

ROOT = Path(__file__).resolve().parents[1]
EKET = ROOT / "data" / "trees" / "eket.yaml"


@pytest.fixture
def user_umask():
    """Set the process umask for one test (each xdist worker is its own process)."""
    old = os.umask(0o022)
    os.umask(old)

    def set_to(mask):
        os.umask(mask)
    yield set_to
    os.umask(old)


def mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_a_users_files_with_the_old_temporary_names_are_never_touched(tmp_path, capsys):
    """Red if a fixed temporary name (.NAME.part.png, .NAME.partial.png, ...) comes back in tree show."""
    traps = [tmp_path / n for n in (".tree.part.png", ".tree.png.partial.png", ".tree.partial.png", ".tree.png.tmp",
                                    "tree.png.part", ".tree.tmp.png")]
    for trap in traps:
        trap.write_text("the user's own file")
    assert main(["tree", "show", str(EKET), "--out", str(tmp_path / "tree.png")]) == 0
    assert all(trap.read_text() == "the user's own file" for trap in traps)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([t.name for t in traps] + ["tree.png"])


def test_the_temporary_file_is_fresh_and_never_outlives_a_failure(tmp_path):
    seen = []

    def fail(temporary: Path):
        seen.append(temporary)
        temporary.write_text("half")
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError):
        write_atomically(tmp_path / "out.png", fail)
    assert seen[0].parent == tmp_path and seen[0].suffix == ".png" and seen[0].name.startswith(".out.")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("mask, expected", [(0o077, 0o600), (0o022, 0o644), (0o002, 0o664)])
def test_files_are_written_with_the_users_umask(tmp_path, user_umask, mask, expected):
    """Red if the mkstemp file keeps its own 0600 (under umask 022 a report is meant to be readable by others)."""
    user_umask(mask)
    assert umask() == mask
    written = write_atomically(tmp_path / "a.txt", lambda t: t.write_text("x"))
    assert mode(written) == expected


def test_a_new_file_that_appears_while_it_is_written_is_not_overwritten(tmp_path):
    target = tmp_path / "cal.yaml"

    def race(temporary: Path):
        temporary.write_text("ours")
        target.write_text("someone else's")

    from kit.errors import InputError
    with pytest.raises(InputError, match="appeared while it was being written"):
        write_new_file(target, race)
    assert target.read_text() == "someone else's" and list(tmp_path.iterdir()) == [target]


def test_a_report_follows_the_umask_077_events_are_0600(tmp_path, user_umask):
    from transport.bus import Message

    user_umask(0o077)
    report = Report(tmp_path / "r")
    report.write_events([Message(0.0, 0.0, "clock", {"t": 0.0})])
    report.write_json("summary.json", {})
    final = report.finish()
    assert mode(final / "events.jsonl") == 0o600 and mode(final / "summary.json") == 0o600
    assert mode(final) == 0o700 and mode(final / "snapshots") == 0o700


def test_sim_view_never_overwrites_a_picture_and_says_so_before_any_work(tmp_path, capsys):
    out = tmp_path / "view"
    out.mkdir()
    (out / "head.png").write_text("mine")
    assert main(["sim", "view", "--out", str(out), "--scene", str(tmp_path / "no-such-scene.yaml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "already holds head.png; nothing is overwritten" in err  # before the scene is read
    assert (out / "head.png").read_text() == "mine" and list(out.iterdir()) == [out / "head.png"]


def test_asr_calibrate_out_is_checked_before_any_work_and_never_overwritten(tmp_path, capsys):
    out = tmp_path / "mine.yaml"
    out.write_text("my calibration")
    assert main(["asr", "calibrate", str(tmp_path / "no-such-clips"), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--out {out}: already exists; nothing is overwritten" in err
    assert out.read_text() == "my calibration"
    assert main(["asr", "calibrate", str(tmp_path / "no-such-clips"), "--out", str(tmp_path / "mine.txt")]) == 2
    assert "give a file name ending in .yaml or .yml" in capsys.readouterr().err


def test_a_nodes_out_is_checked_before_it_waits_for_the_others(tmp_path, monkeypatch, capsys):
    """It was checked only once the other nodes had joined (up to --wait later)."""
    out = tmp_path / "report"
    out.mkdir()
    (out / "mine.txt").write_text("mine")
    monkeypatch.setenv("HRC_RUN_SECRET", "k")
    assert main(["node", "tree", "--run", "r1", "--out", str(out), "--wait", "600"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "already exists and is not an empty folder" in err
    assert list(out.iterdir()) == [out / "mine.txt"]
