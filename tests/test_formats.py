"""docs/formats.md is what the schemas say, and every field says what it is."""

from hrc.formats import PAGE, _models_in, _nested, formats, page


def test_the_reference_page_is_not_stale():
    """Fails when a schema changes and docs/formats.md was not remade: run 'python -m hrc.formats --write'."""
    assert PAGE.read_text() == page(), "docs/formats.md is stale; run: python -m hrc.formats --write"


def test_every_field_of_every_file_type_has_a_description():
    missing = []
    for title, model, _ in formats():
        models = [model]
        _nested(model, models)
        missing += [f"{title}: {kind.__name__}.{name}" for kind in models
                    for name, info in kind.model_fields.items() if not info.description]
    assert missing == []


def test_the_page_covers_the_scenario_its_dialogues_the_placeholders_and_spoken_answers():
    text = page()
    for needle in ("## Scenario", "`dialogues`", "`say`", "`voice`", "`faults`", "{part}", "{object}", "{colour}",
                   "{issue}", "give_up"):
        assert needle in text, needle
    assert _models_in(list[int]) == []
