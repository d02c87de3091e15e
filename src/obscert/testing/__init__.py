"""Helpers for test suites: pytest assertions with readable explanations, planted systems.

Public: assert_detectable, assert_observable, assert_verdict; PlantedSystem, planted_system,
random_orthogonal (random systems with a known unobservable subspace and eigenvalues),
exact_block_system (exactly structured block models, states permuted).
May import: every package below it (core up to problems).
"""

from __future__ import annotations

from . import planted
from .assertions import assert_detectable, assert_observable, assert_verdict
from .planted import PlantedSystem, exact_block_system, planted_system, random_orthogonal

__all__ = ["assert_detectable", "assert_observable", "assert_verdict",
           "PlantedSystem", "planted_system", "random_orthogonal", "exact_block_system",
           "planted"]
