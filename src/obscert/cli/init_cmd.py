"""``obscert init PROBLEM.toml --model MODEL``: write a problem file from a model.

``MODEL`` is a builder of :data:`obscert.models.BUILDERS` (``ned15``) or a function of
your own, ``"package.module:function"``, imported from the current directory first
(importing runs that code).  ``--param NAME=VALUE`` (repeatable; VALUE is a TOML value:
``300``, ``[0.1, 0.2, 0.0]``, ``true``, ``"text"``) passes builder keywords.  The file holds
the model's matrices written by state name (:meth:`obscert.LinearSystem.to_toml`), so it
can be edited entry by entry and certified without the code that built it.

Exit codes: 0 written; 2 usage (the file exists and ``--force`` is not given, a
malformed ``--param``); 4 invalid input (an unknown builder, a bad parameter value, a
builder that cannot be imported or returns something else).
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path
from typing import Any

from ..errors import ModelError
from .console import EXIT_OK, EXIT_USAGE, Console

__all__ = ["add_init_arguments", "init_command"]


def add_init_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``obscert init``."""
    from ..problems.imported_builder import IMPORT_WARNING

    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.description = ("Write a problem file holding a model's matrices by state name.\n"
                     f"Note: {IMPORT_WARNING.split(': use')[0]}.")
    p.epilog = ("examples:\n  obscert init ned15.toml --model ned15\n"
                "  obscert init ins.toml --model ned15 --param tau_accel=300 --name ins-300\n"
                "  obscert init mine.toml --model ins9:build --param tau=100\n"
                "  obscert init - --model sins16          (to standard output)\n"
                "  obscert init ned15.toml --model ned15 --force   (overwrite)")
    p.add_argument("file", metavar="PROBLEM.toml", help="the file to write ('-': standard output)")
    p.add_argument("--model", required=True, metavar="BUILDER",
                   help="a registry builder (sins16, ned15, ...) or package.module:function")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="a builder keyword, VALUE in TOML syntax (e.g. --param tau_accel=300); "
                        "repeatable")
    p.add_argument("--name", default=None, help="[problem] name (default: the file's stem)")
    p.add_argument("--force", action="store_true", help="overwrite an existing file")


def _params(items: list[str]) -> dict[str, Any] | str:
    out: dict[str, Any] = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep or not name.strip():
            return f"--param wants NAME=VALUE, found {item!r}"
        try:
            out[name.strip()] = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            return (f"--param {name.strip()}: {text!r} is not a TOML value (numbers as 300 or 1e-3, "
                    "arrays as [1, 2], strings in double quotes)")
    return out


def init_command(args: argparse.Namespace, console: Console) -> int:
    """Run ``obscert init`` (module docstring)."""
    from ..entry import as_linear_system
    from ..models import BUILDERS, build_model
    from ..problems.imported_builder import import_builder, is_import_reference

    params = _params(args.param)
    if isinstance(params, str):
        console.error(params)
        return EXIT_USAGE
    out = None if args.file == "-" else Path(args.file)
    if out is not None and out.exists() and not args.force:
        console.error(f"{out} exists; give --force to overwrite it")
        return EXIT_USAGE
    if is_import_reference(args.model):
        system = as_linear_system(import_builder(args.model, Path.cwd())(**params), "--model")
    elif args.model in BUILDERS:
        system = build_model(args.model, params)
    else:
        raise ModelError(f"--model: unknown builder {args.model!r}; known builders: "
                         f"{sorted(BUILDERS)} or \"package.module:function\" (your own)")
    given = " ".join(f"--param {p}" for p in args.param)
    name = args.name or (out.stem if out is not None else args.model.replace(":", "-"))
    text = system.to_toml(name, source=f"obscert init --model {args.model}"
                          + (f" {given}" if given else ""))
    if out is None:
        sys.stdout.write(text)
    else:
        out.write_text(text, encoding="utf-8")
        console.info(f"wrote {out}: {system.n} states, {system.p} outputs; "
                     f"obscert certify {out}")
    return EXIT_OK
