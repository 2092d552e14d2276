"""The exceptions kinetree raises.

Every one is a :class:`KinetreeError`; each also derives from the built-in
exception a Python user would catch for it (``ValueError`` for bad
arguments and files that do not parse, ``FileNotFoundError`` for missing
files, ``KeyError`` for unknown names).
"""


class KinetreeError(Exception):
    """Base class of every kinetree error."""


class InputError(KinetreeError, ValueError):
    """An argument of the wrong shape, type or value (the message says which and what was expected)."""


class ParseError(KinetreeError, ValueError):
    """A model or clip file that does not parse (the message names file, line and column)."""


class ModelFileNotFoundError(KinetreeError, FileNotFoundError):
    """A model or clip file that cannot be read."""


class NameNotFoundError(KinetreeError, KeyError, ValueError):
    """A frame, joint or built-in model the model does not have."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class ComputationError(KinetreeError):
    """A computation that cannot be carried out (a singular inertia in forward dynamics)."""
