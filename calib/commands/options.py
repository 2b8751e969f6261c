"""Options shared by several commands, built from the registries."""

from __future__ import annotations

import click

MODEL_NAMES = ("auto", "matrix-gamma", "matrix-gog-shared", "matrix-gog", "matrix-shaper", "lut")
REFERENCE_NAMES = ("srgb", "display-p3", "adobe-rgb", "rec2020", "dci-p3")


def model_option(function):
    return click.option(
        "--model",
        "model",
        default="auto",
        show_default=True,
        type=click.Choice(MODEL_NAMES),
        help="Display model; auto picks the simplest that cross-validates as well as the best.",
    )(function)


def icc_version_option(function):
    return click.option(
        "--icc-version",
        type=click.Choice(["2", "4"]),
        default="4",
        show_default=True,
        help="ICC profile version to write.",
    )(function)


def json_option(function):
    return click.option(
        "--json", "as_json", is_flag=True, help="Print the report as one JSON object."
    )(function)


def vs_option(function):
    return click.option(
        "--vs",
        "references",
        default="srgb",
        show_default=True,
        help="Reference spaces for the gamut report, comma separated "
        f"({', '.join(REFERENCE_NAMES)}).",
    )(function)


def parse_references(text: str) -> tuple[str, ...]:
    names = tuple(name.strip().lower() for name in text.split(",") if name.strip())
    unknown = [n for n in names if n not in REFERENCE_NAMES]
    if unknown or not names:
        raise click.BadParameter(
            f"unknown reference {', '.join(unknown) or text!r}: "
            f"choose from {', '.join(REFERENCE_NAMES)}",
            param_hint="--vs",
        )
    return names
