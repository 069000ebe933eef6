"""Suite files: parsing and validation of everything a user gives, with one clear line per problem.

Modules:

- :mod:`.suite`: :func:`load_suite`, and the suite file format (every key) in its docstring;
- :mod:`.specs`: the suite records (:class:`Suite`, :class:`Case`, :class:`EnvmapSpec`,
  :class:`DecorSpec`, :class:`ImagesSpec`, :class:`PhysicalSpec`) and :class:`SuiteError`;
- :mod:`.checks`: checkers of single values (numbers, strings, vectors, unknown and missing keys);
- the parsers of the tables, which :func:`load_suite` composes: :mod:`.options` (top-level keys,
  ``[sweep]``, ``[settings]``), :mod:`.lighting` (``[[lights]]``, ``[[envmaps]]``),
  :mod:`.materials` (``[[materials]]`` and their ``physical`` tables; :func:`conductor_names`)
  and :mod:`.decors` (``[[decors]]``, ``[images]``), and :mod:`.engine` (engine-made SH, dual
  paraboloid and LUT named by an env map or ``[settings]``, read and checked);
- :mod:`.vary`: the ``--set``/``--vary``/``--target`` parsers; :mod:`.only`: ``--only``, a part of a suite;
- :mod:`.names`: the names a suite may use for procedural decors and views;
- :mod:`.bounds`: the bounds of every number, and why each is where it is.

Every value is checked here, before anything is rendered (env maps and decor map folders are
read while parsing); nothing here holds state between calls.

May import: :mod:`validation.io`, :mod:`validation.engine` (engine files), :mod:`validation.records` (the
vocabulary of results) and :mod:`realtime_model` (its settings, materials and lights); never mitsuba.
"""
import importlib

#: Where each name of the package lives. They are imported when first used (PEP 562), so that the command
#: line can read :mod:`.bounds` (argument checks) without importing drjit before its libLLVM check.
_WHERE = {"Case": ".specs", "DecorSpec": ".specs", "EnvmapSpec": ".specs", "ImagesSpec": ".specs",
          "PhysicalSpec": ".specs", "Suite": ".specs", "SuiteError": ".specs", "conductor_names": ".materials",
          "load_suite": ".suite"}

__all__ = tuple(_WHERE)


def __getattr__(name):
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(_WHERE[name], __name__), name)
