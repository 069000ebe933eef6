"""decorval's validation suite: Mitsuba 3 ground truth, scoring, reports and the ``decorval`` command.

Sub-packages in layers, each importing only those below it (``docs/architecture.md``; the
import-linter contracts in ``pyproject.toml`` enforce it): :mod:`.cli`, :mod:`.run`, :mod:`.cases`,
:mod:`.gt`, :mod:`.config` and :mod:`.bench`, :mod:`.report`, :mod:`.analysis`, :mod:`.records`,
:mod:`.reference`, :mod:`.io`. The shader being validated is :mod:`realtime_model`.
"""
__version__ = "0.1.0"
