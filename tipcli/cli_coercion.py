"""The command line's parameter values coerced without pydantic.

typer 0.29 coerces every parameter's value through a pydantic ``TypeAdapter``, and importing
pydantic for that costs every command 0.2-0.4 s of start-up (docs/performance.md, "typer
releases"). tipcli's parameters are all of a few plain types: str, int, float, bool and Path, and
lists of str and Path (each possibly optional), whose coercion is a call of the type itself. Here
they are coerced that way, with typer's range checks (``min``, ``max``), into the same values
(tests/test_cli_conventions.py compares the two on every parameter). A parameter of any other
type keeps typer's own coercion, and so does every parameter under the typer releases that
coerce through click's types (0.26 to 0.28), which import no pydantic.
"""
from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import typer
from typer.core import TyperGroup

PLAIN = {str: str, int: int, float: float, bool: bool, Path: Path}
LISTS = {"list[str]": str, "list[pathlib.Path]": Path}


class PlainCoercion:
    """Coerces one parameter's value with its type (``kind``); a list parameter item by item."""

    def __init__(self, kind, many: bool, minimum=None, maximum=None):
        self.kind, self.many, self.minimum, self.maximum = kind, many, minimum, maximum

    def one(self, value: Any, param, ctx) -> Any:
        if self.kind is bool:  # a flag (typer passes True or False; None when it was not given)
            if isinstance(value, bool):
                return value
            text = str(value).strip().lower()
            if text in ("1", "true", "yes", "on", "y", "t"):
                return True
            if text in ("0", "false", "no", "off", "n", "f", ""):
                return False
            raise typer.BadParameter(f"{value!r} is not a valid boolean.", ctx=ctx, param=param)
        try:
            out = self._convert(value)
        except (TypeError, ValueError, OverflowError):
            name = {int: "integer", float: "number"}.get(self.kind, self.kind.__name__)
            raise typer.BadParameter(f"{value!r} is not a valid {name}.", ctx=ctx, param=param) from None
        if ((self.minimum is not None and not self.minimum <= out)
                or (self.maximum is not None and not out <= self.maximum)):
            lo = "" if self.minimum is None else f"{self.minimum}<="
            hi = "" if self.maximum is None else f"<={self.maximum}"
            raise typer.BadParameter(f"{out} is not in the range {lo}x{hi}.", ctx=ctx, param=param)
        return out

    def _convert(self, value: Any) -> Any:
        if isinstance(value, str) and self.kind in (int, float) and not value.isascii():
            raise ValueError(value)  # digits of other scripts are refused, as by typer
        if self.kind is int and not isinstance(value, int):
            if isinstance(value, str) and re.fullmatch(r"\s*[-+]?\d+\.0*\s*", value):
                return int(float(value))  # "3.0" is 3, as for typer; "3.5" and "1e3" are refused
            if isinstance(value, float) and not value.is_integer():
                raise ValueError(value)
            return int(value.strip() if isinstance(value, str) else value)
        if self.kind is str and not isinstance(value, str):
            return str(value)
        return value if type(value) is self.kind else self.kind(value)

    def coerce(self, value: Any, param, ctx) -> Any:
        if param.multiple or param.nargs == -1:
            if value is None:
                return ()
            if isinstance(value, str):
                raise typer.BadParameter("Value must be an iterable.", ctx=ctx, param=param)
            return [self.one(v, param, ctx) for v in value]
        return None if value is None else self.one(value, param, ctx)


def plain_coercion(param):
    """The PlainCoercion of a typer parameter (None: typer's own coercion is kept)."""
    descriptor = getattr(param, "type_descriptor", None)
    if descriptor is None or not hasattr(param, "_runtime_param"):
        return None  # a typer without pydantic coercion, or one whose internals differ: left as it is
    annotation = descriptor.annotation
    info = descriptor.parameter_info
    if getattr(info, "parser", None) is not None or getattr(info, "click_type", None) is not None:
        return None
    many = param.multiple or param.nargs == -1
    if many:
        kind = LISTS.get(repr(annotation))
    else:
        kind = PLAIN.get(annotation) if descriptor.validation_annotation is annotation else None
    if kind is None:
        return None
    return PlainCoercion(kind, many, info.min, info.max)


def _give(param) -> int:
    if getattr(param, "_runtime_param", True) is None:
        coercion = plain_coercion(param)
        if coercion is not None:
            param._runtime_param = coercion
            return 1
    return 0


def install(command) -> int:
    """Give every plain parameter of ``command`` and its subcommands the plain coercion (and the
    help option, which click makes when a command is parsed); returns how many parameters got it."""
    count = sum(_give(param) for param in getattr(command, "params", []))
    if hasattr(command, "get_help_option") and "get_help_option" not in vars(command):
        made = command.get_help_option

        def get_help_option(ctx):
            option = made(ctx)
            if option is not None:
                _give(option)
            return option

        command.get_help_option = get_help_option
    for sub in getattr(command, "commands", {}).values():
        count += install(sub)
    return count


class PlainGroup(TyperGroup):
    """tipcli's command group: its commands' plain parameters are coerced without pydantic."""

    def make_context(self, *args, **kwargs):
        install(self)  # here: typer adds the completion options after the group is made
        return super().make_context(*args, **kwargs)
