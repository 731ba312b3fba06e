"""The one error type the library raises for bad input.

The CLI turns a :class:`PathplanError` into a clear message and exit code 2;
anything else that escapes is an internal error (exit code 1).
"""


class PathplanError(Exception):
    """Bad input from the user: a file, a field or a flag that cannot be used."""
