"""Flags out of range, not finite or of the wrong kind: one line, exit 2, before any work, nothing left behind.

Each case was seen: --seed -1 crashed 'hrc campaign' and left its folder, --nodes -5 raised IndexError,
--samples and --nodes had no bound, --wait nan / inf hung 'hrc node tree', --dialogue-timeout -1 was taken,
--listen without --transport zenoh was ignored, a binary --secret-file raised UnicodeDecodeError, and a
stdout on a full device gave an OSError traceback.
"""

import subprocess
import sys
from pathlib import Path

import pytest

from hrc.cli import main
from hrc.distributed import read_secret

ROOT = Path(__file__).resolve().parents[1]
EKET = ROOT / "data" / "trees" / "eket.yaml"


@pytest.mark.parametrize("argv, expected", [
    (["campaign", "--seed", "-1"], "argument --seed: -1 is outside 0..4294967295; give a whole number in that range"),
    (["campaign", "--seed", "1.5"], "argument --seed: '1.5' is not a whole number"),
    (["bench", "tree", "--nodes", "-5"], "argument --nodes: -5 is outside 1..1000000"),
    (["bench", "tree", "--nodes", "10000000000"], "argument --nodes: 10000000000 is outside 1..1000000"),
    (["perception", "train", "--out", "{tmp}/m.npz", "--samples", "0"], "argument --samples: 0 is outside 1..2000"),
    (["perception", "train", "--out", "{tmp}/m.npz", "--samples", "99999999"], "--samples: 99999999 is outside 1..2000"),
    (["perception", "train", "--out", "{tmp}/m.npz", "--variations", "-1"], "--variations: -1 is outside 0..20"),
    (["node", "tree", "--run", "r", "--wait", "nan"], "argument --wait: nan is not a finite number"),
    (["node", "tree", "--run", "r", "--wait", "inf"], "argument --wait: inf is not a finite number"),
    (["node", "tree", "--run", "r", "--wait", "0"], "argument --wait: 0.0 is outside 0.1..3600"),
    (["dialogue", "run", "missed", "--object", "pink_bar", "--rate", "99999"], "--rate: 99999 is outside 80..450"),
    (["node", "tree", "--run", "r", "--dialogue-timeout", "-1"], "--dialogue-timeout: -1.0 is outside 1..3600"),
    (["bench", "run", "--repeats", "0"], "argument --repeats: 0 is outside 1..20"),
    (["bench", "run", "--campaign", "--seed", "-1"], "argument --seed: -1 is outside 0..4294967295"),
])
def test_a_flag_out_of_its_range_is_one_line_and_exit_2_before_any_work(tmp_path, monkeypatch, capfd, argv, expected):
    """hrc bench runs its benchmark in a process of its own, hence capfd and a returned code."""
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    monkeypatch.chdir(tmp_path)  # a campaign would make campaigns/ here
    try:
        code = main(argv)
    except SystemExit as stop:
        code = stop.code
    assert code == 2
    captured = capfd.readouterr()
    assert captured.out == "" and len(captured.err.splitlines()) == 1, captured.err
    assert expected in captured.err and "--help" in captured.err
    assert list(tmp_path.iterdir()) == []  # no campaign folder, no model, nothing


def test_listen_without_zenoh_is_refused(tmp_path, capsys):
    assert main(["run", "--listen", "tcp/127.0.0.1:7447", "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--listen: only with --transport zenoh" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("content, mode, expected", [
    (b"\xff\xfe\x00binary", 0o600, "not text; a key is one line of text"),
    (b"a-good-key\n", 0o644, "others can read or change it (mode 0644); make it yours alone with 'chmod 600 "),
    (b"a-good-key\n", 0o620, "(mode 0620)"),
    (b"\n", 0o600, "no key for this run"),
])
def test_a_key_file_must_be_text_and_its_owners_alone(tmp_path, content, mode, expected):
    from kit.errors import InputError

    key = tmp_path / "key"
    key.write_bytes(content)
    key.chmod(mode)
    with pytest.raises(InputError) as err:
        read_secret(str(key))
    assert expected in str(err.value) and "\n" not in str(err.value)


def test_a_key_file_of_mode_0600_is_read():
    import tempfile

    with tempfile.NamedTemporaryFile("w", suffix=".key") as key:  # mkstemp's file is 0600
        key.write("  s3cret \n")
        key.flush()
        assert read_secret(key.name) == b"s3cret"


def test_stdout_on_a_full_device_is_one_line_and_exit_2():
    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full here")
    with open("/dev/full", "w") as full:
        done = subprocess.run([sys.executable, "-m", "hrc.cli", "tree", "show", str(EKET)], cwd=ROOT, stdout=full,
                              stderr=subprocess.PIPE, text=True, timeout=120)
    assert done.returncode == 2
    assert done.stderr.splitlines() == ["hrc: cannot write the output (No space left on device); "
                                        "free space on that device or write elsewhere"]


def test_a_scene_error_is_one_line_on_stderr_and_nothing_on_stdout(tmp_path):
    """PyBullet printed 'pybullet build time: ...' first, so a scene error was two lines; red if sim.bullet goes."""
    scene = tmp_path / "scene.yaml"
    scene.write_text("table: {size: [.nan, 1, 1]}\n")
    done = subprocess.run([sys.executable, "-m", "hrc.cli", "sim", "check", "--scene", str(scene)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 2 and done.stdout == ""
    assert len(done.stderr.splitlines()) == 1 and done.stderr.startswith(f"hrc: {scene}:1: "), done.stderr


@pytest.mark.parametrize("value, expected", [("nan", "nan is not a finite number"), ("inf", "inf is not a finite number"),
                                             ("-1", "-1.0 is outside 0..1e+06")])
def test_a_potential_that_is_no_utility_is_refused_not_taken_as_zero(capsys, value, expected):
    """Seen: --potentials pink_bar=nan ran, the tree silently reading the potential as 0."""
    assert main(["tree", "run", str(EKET), "--potentials", f"pink_bar={value}"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and len(captured.err.splitlines()) == 1
    assert captured.err.startswith(f"hrc: --potentials: pink_bar: {expected}")


def test_a_scenario_name_that_cannot_be_a_key_is_named_as_such_not_as_a_run_flag(tmp_path, capsys):
    """Seen: a name with a space worked in-process and failed over Zenoh as '--run ...', a flag never given."""
    scenario = tmp_path / "my run.yaml"  # no name: field, so the file's name is the scenario's
    scenario.write_text(f"tree: {EKET}\n")
    assert main(["run", str(scenario), "--transport", "zenoh", "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{scenario}: name 'my run' (its name: field, or the file's name" in err
    assert "--run" not in err and sorted(p.name for p in tmp_path.iterdir()) == ["my run.yaml"]
