"""kit.yaml_lines reads through libyaml when it is there: the same data, lines and refusals as pure Python."""

from pathlib import Path

import pytest

from kit import yaml_lines
from kit.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted(p for p in ROOT.glob("**/*.yaml") if ".venv" not in p.parts)
BAD = ["a: &x 1\nb: *x\n", "a: 1\na: 2\n", "[" * 100 + "]" * 100, "a: [1, 2\n", "a:\n\t- b\n", "? [1]\n: 2\n"]

pytestmark = pytest.mark.skipif(yaml_lines._CParser is None, reason="PyYAML without libyaml: pure Python only")


def test_libyaml_is_tried_first():
    assert yaml_lines._loaders(False) == (yaml_lines._CSafeLoader, yaml_lines._SafeLoader)
    assert yaml_lines._loaders(True) == (yaml_lines._CWordLoader, yaml_lines._WordLoader)


@pytest.mark.parametrize("words", [False, True])
def test_every_shipped_file_reads_the_same_with_its_lines(words):
    """Red if the libyaml loader lost a check's constructor, the yes/no words rule, or a line mark."""
    assert len(SHIPPED) > 20
    for path in SHIPPED:
        text = path.read_text()
        python = yaml_lines._located(yaml_lines._WordLoader if words else yaml_lines._SafeLoader, text)
        fast = yaml_lines._located(yaml_lines._CWordLoader if words else yaml_lines._CSafeLoader, text)
        assert fast == python, path


@pytest.mark.parametrize("text", BAD)
def test_the_checks_run_over_libyaml_too_and_every_refusal_is_worded_by_pure_python(text):
    """The alias, depth, duplicate and key checks live in Python's composition: libyaml's events still pass them."""
    with pytest.raises(Exception) as fast:
        yaml_lines._located(yaml_lines._CSafeLoader, text)
    with pytest.raises(Exception) as python:
        yaml_lines._located(yaml_lines._SafeLoader, text)
    assert type(fast.value) is type(python.value)
    with pytest.raises(InputError) as refused:
        yaml_lines.parse_located(text, "f.yaml")
    assert str(refused.value) == yaml_lines._yaml_error(python.value, "f.yaml", InputError).args[0]
