"""``talon schema [--path]``: the JSON Schema of the grasp snapshot file format."""

from __future__ import annotations

import argparse
import sys
from importlib import resources
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable

HELP = "print the JSON Schema (draft 2020-12) of the grasp snapshot file that 'talon analyze' reads"

EXAMPLES = ("talon schema > grasp_snapshot.schema.json", "talon schema --path")
"""Shown at the end of ``talon schema --help``."""

SCHEMA_RESOURCE = ("robustness", "data/grasp_snapshot.schema.json")
"""The package and the path inside it of the schema shipped with the package."""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--path", action="store_true", help="print where the installed schema file is instead of its text"
    )
    parser.epilog = (
        "Validate a grasp file with any JSON Schema validator; talon analyze FILE checks the same rules and "
        "a few that a schema cannot express."
    )


def schema_file() -> Traversable:
    """The schema file shipped with the package (``robustness/data/grasp_snapshot.schema.json``)."""
    package, name = SCHEMA_RESOURCE
    return resources.files(package).joinpath(name)


def run(args: argparse.Namespace) -> int:
    source = schema_file()
    sys.stdout.write(f"{source}\n" if args.path else source.read_text(encoding="utf-8"))
    return 0
