"""The schema kit: one line naming file, line and field for every kind of mistake pydantic finds."""

import math

import pytest

from architecture.loader import TreeError, load_tree_spec
from kit.errors import InputError
from kit.schema import Bounds, Name, Schema, parse

PART = Bounds(0.0, 1.0)
TIMES = Bounds(1, 20, whole=True)


class Inner(Schema):
    share: PART.typed(default=0.5, description="a share")


class Outer(Schema):
    name: Name
    times: TIMES.typed(default=1, description="how often")
    inner: list[Inner] = []


@pytest.mark.parametrize("text, expected", [
    ("name: a\ninner:\n  - {share: 0.2}\n  - {share: .nan}\n", "f.yaml:4: inner[1].share: nan is not a finite number; give a number in 0..1"),
    ("name: a\ntimes: true\n", "f.yaml:2: times: True is not a whole number; give a whole number in 1..20"),
    ("name: a\ntimes: 2.5\n", "f.yaml:2: times: 2.5 is not a whole number"),
    ("name: a\ntimes: 21\n", "f.yaml:2: times: 21 is outside 1..20; give a whole number in that range"),
    ("name: a\n\nextra: 1\n", "f.yaml:3: extra: unknown field; allowed: inner, name, times"),
    ("times: 2\n", "f.yaml:1: name: missing; add it"),
    ("name: 'a#b'\n", "f.yaml:1: name: 'a#b' is not a name"),
    ("name: a b\n", "f.yaml:1: name: 'a b' is not a name"),
    ("name: a/b\n", "is not a name"),
    ("name: a\ninner: {share: 1}\n", "f.yaml:2: inner: expected a list, got a mapping"),
    ("[1, 2]\n", "f.yaml:1: expected a mapping of fields (name, times, inner), got a list"),
    ("name: a\ninner:\n  - 7\n", "f.yaml:3: inner[0]: expected a mapping of fields (share), got a whole number"),
])
def test_every_mistake_is_one_line_with_file_line_and_field(text, expected):
    """Breaks if the line map, the field path or a message of kit/schema.py goes wrong."""
    with pytest.raises(InputError) as caught:
        parse(Outer, text, "f.yaml")
    message = str(caught.value)
    assert "\n" not in message and expected in message, message


def test_numbers_from_yaml_1_1_exponents_and_huge_values():
    assert parse(Outer, "name: a\ninner: [{share: 1.0e-1}]\n", "f.yaml").inner[0].share == pytest.approx(0.1)
    with pytest.raises(InputError, match="not a finite number"):
        parse(Outer, "name: a\ninner: [{share: 1e400}]\n", "f.yaml")  # YAML reads inf: refused either way


def test_bounds_give_argparse_the_same_range():
    import argparse

    assert TIMES.argtype("3") == 3
    for bad in ("0", "21", "nan", "x", "2.5"):
        with pytest.raises(argparse.ArgumentTypeError, match=r"1\.\.20"):
            TIMES.argtype(bad)
    assert PART.argtype("0.5") == 0.5
    with pytest.raises(argparse.ArgumentTypeError, match="finite"):
        PART.argtype("inf")
    assert Bounds(0, 1, low_open=True).problem(0) is not None and Bounds(0, 1, low_open=True).problem(math.ulp(0)) is None


@pytest.mark.parametrize("name", ["g#1", "a*", "$x", "a b", "a/b", "", "x" * 65])
def test_a_leaf_name_that_would_break_a_zenoh_key_is_refused_at_check(tmp_path, name):
    path = tmp_path / "t.yaml"
    path.write_text(f"root: {{type: leaf, name: {name!r}, behavior: PickAndPlace, object: green_leg}}\n")
    with pytest.raises(TreeError, match=r"t.yaml:1: root.name: .* is not a name"):
        load_tree_spec(path)


class Maybe(Schema):
    times: TIMES.typed(optional=True, description="how often, if at all")


def test_typed_declares_type_range_default_and_description_in_one_call():
    """Red if Bounds.typed drops the range, the default, null for an optional field or the description
    (the reference page and the fuzzer read them from the field)."""
    from pydantic import ValidationError

    info = Outer.model_fields["times"]
    assert (info.default, info.description, info.is_required()) == (1, "how often", False)
    assert Maybe().times is None and Maybe(times=None).times is None and Maybe(times=3).times == 3
    for bad in (21, 0, True, 2.5, "3"):
        with pytest.raises(ValidationError):
            Maybe(times=bad)
    assert parse(Outer, "name: a\n", "f.yaml").times == 1
