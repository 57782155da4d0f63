"""Dependencies point one way; this test fails the day one does not.

The rules are import-linter contracts in pyproject.toml (layers, forbidden imports, no cycles),
checked here by running ``lint-imports``.  What import-linter cannot say, an allow-list of the
modules one package may use of another, stays written out below.
"""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINT_IMPORTS = Path(sys.executable).with_name("lint-imports")

#: what dialogue/ may use of the architecture and the transport: its message interface and basic types
DIALOGUE_MAY_USE = {"architecture.messages", "transport.bus", "transport.clock", "kit.errors",
                    "kit.yaml_lines", "kit.schema"}
#: what speech/ may use of the rest: the Speaker / Listener ports and the shared error type
SPEECH_MAY_USE = {"dialogue.answers", "kit.errors"}
ALLOWED = {"dialogue": ({"architecture", "transport"}, DIALOGUE_MAY_USE), "speech": ({"architecture", "dialogue"}, SPEECH_MAY_USE)}


def imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def test_import_linter_contracts_are_kept():
    """Layers, forbidden imports, no cycles (pyproject.toml); an import that breaks one turns this red."""
    assert LINT_IMPORTS.is_file(), f"{LINT_IMPORTS}: import-linter is not installed; run ./scripts/install.sh"
    done = subprocess.run([str(LINT_IMPORTS), "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-2000:]
    assert "0 broken" in done.stdout


@pytest.mark.parametrize("package", sorted(ALLOWED))
def test_a_package_uses_only_the_ports_it_is_allowed_of_another(package):
    watched, allowed = ALLOWED[package]
    offenders = [f"{path.relative_to(ROOT)} imports {name}" for path in sorted((ROOT / package).rglob("*.py"))
                 for name in imports(path) if name.split(".")[0] in watched and name not in allowed]
    assert offenders == []
