"""Errors that mean *bad input*: the ``decorval`` command prints their one-line message and exits with status 2."""


class InputError(ValueError):
    """Bad user input (file, key, value); the message is one line naming what is wrong and what is allowed."""


def shown(v, n: int = 60) -> str:
    """``repr(v)`` cut to ``n`` characters: a message quoting user input stays one readable line."""
    r = repr(v)
    return r if len(r) <= n else r[: n - 5] + "[...]"
