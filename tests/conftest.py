"""Shared planted families of the robust tests, and the property tests' settings.

Hypothesis runs derandomized (its examples are a function of each test alone, no example
database): the test command gives the same result in every checkout and every run.
"""

from __future__ import annotations

from collections.abc import Callable

import pytest
from hypothesis import settings

from obscert.system import LinearSystem
from obscert.testing.planted import detectable_family

settings.register_profile("obscert", derandomize=True, database=None)
settings.load_profile("obscert")


@pytest.fixture
def family() -> Callable[[float | None, int, int], list[LinearSystem]]:
    """:func:`obscert.testing.planted.detectable_family`."""
    return detectable_family
