"""A check shared by the Kalman filter tests: the refusal raised, of the kind expected."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from obscert.errors import ObscertError
from obscert.filters.riccati import RiccatiError, kalman_filter


@pytest.fixture
def raises_riccati() -> Callable[..., RiccatiError]:
    """``raises_riccati(kind, *args, **kwargs)``: ``kalman_filter(*args, **kwargs)`` raises
    a :class:`RiccatiError` (an :class:`ObscertError`) of that ``kind``; returns it."""

    def check(kind: str, *args: Any, **kwargs: Any) -> RiccatiError:
        with pytest.raises(RiccatiError) as info:
            kalman_filter(*args, **kwargs)
        assert info.value.kind == kind
        assert isinstance(info.value, ObscertError)
        return info.value

    return check
