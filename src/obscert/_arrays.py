"""The former name of :mod:`obscert.arrays`, kept only while a module of ``certify`` or
``verify.witness_bound`` imports it.

Every other module imports :mod:`obscert.arrays`; this module goes when the last import of
``obscert._arrays`` does (``tests/test_private_names.py`` lists them).
"""

from __future__ import annotations

from .arrays import frozen, frozen_or_none, json_safe, matrix_from_json, matrix_to_json, parse_json_text

__all__ = ["frozen", "frozen_or_none", "matrix_to_json", "matrix_from_json", "json_safe",
           "parse_json_text"]
