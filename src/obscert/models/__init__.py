"""Error-model builders: the seed paper's models, the standard NED model, Gauss-Markov augmentation.

Public: BUILDERS (problem-file key -> builder), builder_parameters, build_model (unknown
names rejected before the builder runs), sins16, single_channel(_augmented), ned15,
gauss_markov_augment, rates_from_taus.  May import: the core, verify, structure.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any

from ..errors import ModelError
from ..system import LinearSystem
from .flight import FlightProfile, accelerate_then_turn, flight_system, stationary, two_position
from .markov import gauss_markov_augment, rates_from_taus
from .ned15 import ned15
from .seed import single_channel, single_channel_augmented, sins16

__all__ = [
    "BUILDERS", "builder_parameters", "build_model",
    "single_channel", "single_channel_augmented", "sins16", "ned15",
    "gauss_markov_augment", "rates_from_taus",
    "FlightProfile", "flight_system", "stationary", "two_position", "accelerate_then_turn",
]

BUILDERS: Mapping[str, Callable[..., LinearSystem]] = MappingProxyType({
    "single_channel": single_channel,
    "single_channel_augmented": single_channel_augmented,
    "sins16": sins16,
    "ned15": ned15,
})
"""Builder registry: problem-file key -> builder function (read-only view)."""


def builder_parameters(name: str) -> inspect.Signature:
    """The signature of the builder registered as ``name``.

    ``Parameter.default is Parameter.empty`` marks a required parameter.

    Raises
    ------
    ModelError
        If ``name`` is not a key of :data:`BUILDERS`.
    """
    return inspect.signature(_builder(name))


def build_model(name: str, params: Mapping[str, Any] | None = None) -> LinearSystem:
    """Build the model ``name`` with keyword parameters ``params``.

    Raises
    ------
    ModelError
        For an unknown builder, an unknown parameter (the message lists the accepted
        ones), a missing required parameter, or any invalid value (from the builder).
    """
    builder = _builder(name)
    given = dict(params or {})
    signature = inspect.signature(builder)
    known = list(signature.parameters)
    unknown = sorted(set(given) - set(known))
    if unknown:
        raise ModelError(f"builder {name!r} has no parameter(s) {unknown}; accepted: {known}")
    missing = [p.name for p in signature.parameters.values()
               if p.default is inspect.Parameter.empty and p.name not in given]
    if missing:
        raise ModelError(f"builder {name!r} needs parameter(s) {missing}")
    return builder(**given)


def _builder(name: str) -> Callable[..., LinearSystem]:
    if not isinstance(name, str) or name not in BUILDERS:
        raise ModelError(f"unknown model builder {name!r}; known builders: {sorted(BUILDERS)}")
    return BUILDERS[name]
