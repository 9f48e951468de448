"""The docstring examples run."""

from __future__ import annotations

import doctest

import coham.config
import coham.cueing
import coham.filters
import pytest


@pytest.mark.parametrize("module", [coham.config, coham.cueing, coham.filters])
def test_docstring_examples(module):
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_configuration_reference_is_current():
    """docs/configuration.md is generated from the core's schema (tools/gen_config_doc.py)."""
    from pathlib import Path

    path = Path(__file__).parents[1] / "docs" / "configuration.md"
    assert path.read_text() == coham.config.config_reference(), (
        "run: .venv/bin/python tools/gen_config_doc.py"
    )


def test_every_field_states_its_range():
    rows = coham.config.schema_table()
    assert len(rows) > 40
    assert all(rng for _, _, rng, _ in rows), [name for name, _, rng, _ in rows if not rng]
