"""Errors that mean *bad input*: the ``decorval`` command prints their one-line message and exits with status 2."""


class InputError(ValueError):
    """Bad user input (file, key, value); the message is one line naming what is wrong and what is allowed."""
