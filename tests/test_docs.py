"""The docstring examples run."""

from __future__ import annotations

import doctest

import coham.config
import coham.cueing
import pytest


@pytest.mark.parametrize("module", [coham.config, coham.cueing])
def test_docstring_examples(module):
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
