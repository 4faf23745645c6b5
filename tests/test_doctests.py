"""Every ``>>>`` example in the package's docstrings runs and prints what it shows."""

from __future__ import annotations

import doctest
import importlib
import importlib.util
import pkgutil
from pathlib import Path

import pytest

import torchrl_suas

EXAMPLES = sorted(info.name for info in pkgutil.walk_packages(torchrl_suas.__path__, "torchrl_suas.")
                  if ">>>" in Path(importlib.util.find_spec(info.name).origin).read_text())


def test_the_package_has_examples():
    assert "torchrl_suas.transforms.gps_spoof" in EXAMPLES and "torchrl_suas.models.averaging" in EXAMPLES


@pytest.mark.parametrize("name", EXAMPLES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0, f"{name}: {result.failed} of {result.attempted} examples failed"
