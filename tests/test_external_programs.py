"""Every program the code, tests and scripts run is one that scripts/install.sh installs.

A fresh machine has only what install.sh puts there: a test that calls a
program the developer happened to have (sox once) fails there and nowhere
else.  This test finds the programs by reading the code (subprocess calls,
shutil.which, os.system, and the command words of the shell scripts), asks
dpkg which package has each one, and requires that package to be in
install.sh's list (or Essential, which every Debian system has).
"""

import ast
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PYTHON_DIRS = ("architecture", "dialogue", "speech", "perception", "sim", "hrc", "benchmarks", "tests", "audio_fixtures")
SHELL_FILES = ("scripts/install.sh", "scripts/null_sink.sh", "scripts/test.sh", ".ci/run")
RUNNERS = {"run", "Popen", "call", "check_call", "check_output", "system", "which", "execvp", "spawnlp"}
#: shell words that are not programs on the PATH
SHELL_WORDS = {"if", "then", "else", "elif", "fi", "for", "in", "do", "done", "case", "esac", "while", "until",
               "set", "cd", "echo", "exit", "export", "local", "return", "true", "false", "command", "read",
               "shift", "test", "[", "[[", "]", "]]", "!", "{", "}", "source", ".", "exec", "wait", "trap", "break",
               "continue"}
#: programs that must be there before install.sh can run, so it cannot install them
BOOTSTRAP = {"make": "the README's 'make test' and .ci/run start with it; it then runs install.sh"}


def _first_word(node: ast.AST, lists: dict[str, ast.List]) -> str | None:
    if isinstance(node, ast.Name) and node.id in lists:
        node = lists[node.id]
    if isinstance(node, ast.List) and node.elts and isinstance(node.elts[0], ast.Constant):
        node = node.elts[0]
    if isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value.strip():
        return node.value.split()[0]
    return None


def programs_in_python(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    lists = {target.id: node.value for node in ast.walk(tree) if isinstance(node, ast.Assign)
             and isinstance(node.value, ast.List) for target in node.targets if isinstance(target, ast.Name)}
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr in RUNNERS and node.args:
            word = _first_word(node.args[0], lists)
            if word:
                found.add(word)
    return found


def programs_in_shell(path: Path) -> set[str]:
    found = set()
    for line in path.read_text().splitlines():
        line = line.split("#", 1)[0] if not line.lstrip().startswith("#!") else ""
        if re.match(r"^\s*[A-Za-z_][A-Za-z0-9_]*=\(", line) or ")" in line.split("(")[0] and "case" not in line:
            continue  # an array assignment or a case label
        for segment in re.split(r"&&|\|\||;|\||\$\(|\bthen\b|\bdo\b|\belse\b", line):
            words = [w for w in segment.split() if not re.match(r"^[A-Za-z_][A-Za-z0-9_]*=", w)]
            if words and re.match(r"^[a-z][a-z0-9_.+-]*$", words[0]) and words[0] not in SHELL_WORDS:
                found.add(words[0])
    return found


def the_code_runs() -> dict[str, list[str]]:
    """Program -> the files that run it."""
    runs: dict[str, list[str]] = {}
    for folder in PYTHON_DIRS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            for program in programs_in_python(path):
                runs.setdefault(program, []).append(str(path.relative_to(ROOT)))
    for name in SHELL_FILES:
        for program in programs_in_shell(ROOT / name):
            runs.setdefault(program, []).append(name)
    from speech.asr_adapt import TOOLS  # calibration finds these by name from a table
    for program in TOOLS:
        runs.setdefault(program, []).append("speech/asr_adapt.py")
    return runs


def installed_packages() -> set[str]:
    text = (ROOT / "scripts" / "install.sh").read_text()
    listed = re.search(r"DEBIAN_PACKAGES=\(([^)]*)\)", text, re.S)
    assert listed, "scripts/install.sh no longer has a DEBIAN_PACKAGES=(...) list"
    return set(listed.group(1).split())


def package_of(program: str) -> str | None:
    path = shutil.which(program) or next((str(p) for p in (Path("/usr/lib/sphinxtrain") / program,) if p.exists()), None)
    if path is None:
        return None
    for candidate in dict.fromkeys([path, str(Path(path).resolve())]):
        done = subprocess.run(["dpkg", "-S", candidate], capture_output=True, text=True)
        if done.returncode == 0:
            return done.stdout.split(":", 1)[0].split(",")[0].strip()
        usr = candidate.replace("/usr/bin/", "/bin/", 1) if candidate.startswith("/usr/bin/") else "/usr" + candidate
        done = subprocess.run(["dpkg", "-S", usr], capture_output=True, text=True)
        if done.returncode == 0:
            return done.stdout.split(":", 1)[0].split(",")[0].strip()
    return "?"


def essential(package: str) -> bool:
    done = subprocess.run(["dpkg-query", "-W", "-f=${Essential}", package], capture_output=True, text=True)
    return done.stdout.strip() == "yes"


def test_the_scan_finds_the_programs_we_know_are_run():
    runs = the_code_runs()
    assert {"espeak-ng", "pactl", "paplay", "pulseaudio", "bw", "mllr_solve"} <= set(runs)
    assert "sox" not in runs, "sox is not installed by install.sh; do the audio work in numpy or install it"


def test_every_program_run_comes_from_a_package_that_install_sh_installs():
    listed = installed_packages()
    problems = []
    for program, files in sorted(the_code_runs().items()):
        if program in BOOTSTRAP or (Path(sys.executable).parent / program).is_file():
            continue  # a program of a Python package (rerun of rerun-sdk): pyproject.toml installs it into the venv
        package = package_of(program)
        if package is None:
            problems.append(f"{program} (run by {files[0]}) is not installed here; add its Debian package to install.sh")
        elif package not in listed and not essential(package):
            problems.append(f"{program} (run by {files[0]}) comes from {package}, which install.sh does not install")
    assert problems == []


@pytest.mark.parametrize("snippet, expected", [
    ('subprocess.run(["sox", "a.wav", "b.wav"])', {"sox"}),
    ('cmd = ["lame", "x"]\nsubprocess.Popen(cmd)', {"lame"}),
    ('shutil.which("ffmpeg")', {"ffmpeg"}),
    ('os.system("aplay x.wav")', {"aplay"}),
    ('subprocess.run([sys.executable, "-c", "1"])', set()),
])
def test_the_scanner_sees_each_way_of_running_a_program(tmp_path, snippet, expected):
    source = tmp_path / "snippet.py"
    source.write_text(snippet + "\n")
    assert programs_in_python(source) == expected
