"""Shared planted families of the robust tests."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from obscert.system import LinearSystem
from obscert.testing.planted import detectable_family


@pytest.fixture
def family() -> Callable[[float | None, int, int], list[LinearSystem]]:
    """:func:`obscert.testing.planted.detectable_family`."""
    return detectable_family
