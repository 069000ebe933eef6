"""``compare.json``: the regression gate's record of a run against a baseline (``decorval compare``).

Its layout is the JSON Schema ``compare.schema.json`` beside this module: the two runs, the rules,
one row per angle case and image case (its verdict and test), the counts of each verdict, the notes
on what changed besides the numbers, and whether the gate passed. It is built by
:func:`validation.analysis.gate.compare_runs`; the diff page (:mod:`validation.report.compare`) and the
JUnit file (:mod:`validation.report.junit`) read it.
"""
from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources

#: The version of ``compare.json`` (its ``compare_version``).
COMPARE_VERSION = 1


@lru_cache(maxsize=None)
def _validator():
    from jsonschema import Draft202012Validator
    return Draft202012Validator(json.loads(resources.files(__package__).joinpath("compare.schema.json").read_text()))


def compare_error(record: dict) -> str | None:
    """``"<JSON path>: <message>"`` of the first schema error of a gate record, or None if it is valid."""
    from jsonschema.exceptions import best_match
    error = best_match(_validator().iter_errors(record))
    if error is None:
        return None
    path = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in error.absolute_path)
    return f"${path}: {error.message}"
