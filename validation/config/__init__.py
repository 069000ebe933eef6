"""Suite files: parsing and validation of everything a user gives, with one clear line per problem.

Holds the suite records (:class:`Suite`, :class:`Case`, :class:`EnvmapSpec`, :class:`DecorSpec`,
:class:`ImagesSpec`, :class:`PhysicalSpec`), the parser :func:`load_suite` (:mod:`.suite`), the
``--set``/``--vary``/``--target`` parsers (:mod:`.vary`) and the names a suite may use
(:mod:`.names`). Every value is checked here, before anything is rendered; nothing here holds
state between calls.

May import: :mod:`validation.io`, :mod:`validation.records` (the vocabulary of results) and
:mod:`realtime_model` (its settings, materials and lights); never mitsuba.
"""
from .suite import (Case, DecorSpec, EnvmapSpec, ImagesSpec, PhysicalSpec, Suite, SuiteError,  # noqa: F401
                    conductor_names, load_suite)
