"""``--only``: run a part of a suite, e.g. ``--only 'material=oak*|walnut*,theta<=60' --only envmap=interior``.

A condition is ``KEY=PATTERN`` for the names (``material``, ``envmap``, ``decor``, ``view``; shell
patterns, ``|`` between alternatives) or ``KEY OP NUMBER`` for the view angles (``theta``, ``phi``;
``=``, ``<``, ``<=``, ``>``, ``>=``). Conditions are comma-separated, ``--only`` may be repeated, and all
of them must hold. Every key is one axis of the suite (its cases are materials x env maps x theta x phi,
its images decors x env maps x views), so the part is again such a product:

- ``envmap`` filters both the angle and the image cases;
- ``material``, ``theta`` and ``phi`` filter the angle cases, and leave the images out unless a
  ``decor`` or ``view`` condition names some;
- ``decor`` and ``view`` filter the image cases.

A condition that no name or angle of the suite meets is refused (one line, exit 2).
"""
from __future__ import annotations

import dataclasses
import fnmatch
import math
import operator
import re

from ..io.errors import InputError, shown

NAME_KEYS = ("material", "envmap", "decor", "view")
ANGLE_KEYS = ("theta", "phi")
_OPS = {"<=": operator.le, ">=": operator.ge, "<": operator.lt, ">": operator.gt, "=": operator.eq}
_CONDITION = re.compile(r"\s*([a-z_]+)\s*(<=|>=|=|<|>)\s*(.*?)\s*")


def parse_only(items) -> tuple:
    """``["material=oak*,theta<=60", ...]`` -> ``(("material", "=", "oak*"), ("theta", "<=", 60.0), ...)``."""
    out = []
    for item in items:
        for text in item.split(","):
            m = _CONDITION.fullmatch(text)
            if not m or m.group(1) not in NAME_KEYS + ANGLE_KEYS or not m.group(3):
                raise InputError(f"--only {shown(text)}: expected KEY=PATTERN (KEY one of {', '.join(NAME_KEYS)}) "
                                 f"or theta/phi with =, <, <=, >, >= and a number, e.g. 'material=oak*,theta<=60'")
            key, op, value = m.groups()
            if key in NAME_KEYS:
                if op != "=":
                    raise InputError(f"--only {shown(text)}: {key} takes = and a name pattern")
                out.append((key, op, value))
                continue
            try:
                v = float(value)
            except ValueError:
                v = math.nan
            if not math.isfinite(v):
                raise InputError(f"--only {shown(text)}: {key} needs a number of degrees")
            out.append((key, op, v))
    return tuple(out)


def _meets(key: str, op: str, value, x) -> bool:
    if key in NAME_KEYS:
        return any(fnmatch.fnmatchcase(x, p) for p in value.split("|"))
    return _OPS[op](float(x), value)


def _keep(items, key: str, conds, name=lambda x: x) -> tuple:
    """The ``items`` that meet every condition on ``key``; refuse a condition that none meets."""
    kept = tuple(items)
    for k, op, v in conds:
        if k == key:
            met = tuple(x for x in kept if _meets(k, op, v, name(x)))
            if not met:
                have = ", ".join(str(name(x)) for x in items)
                raise InputError(f"--only {key}{op}{v if isinstance(v, str) else f'{v:g}'}: matches none of the "
                                 f"suite's {key}s ({have if len(have) <= 200 else have[:200] + ' ...'}) with the "
                                 f"other conditions")
            kept = met
    return kept


def case_indices(cases: list, conds) -> list:
    """The indices of the case tables (``material``, ``envmap``, ``theta_deg``, ``phi_deg``) that meet
    ``conds`` (:func:`parse_only`; decor and view conditions meet no angle case); one line if none does."""
    names = {"material": "material", "envmap": "envmap", "theta": "theta_deg", "phi": "phi_deg"}
    out = [i for i, c in enumerate(cases)
           if all(k in names and _meets(k, op, v, c[names[k]]) for k, op, v in conds)]
    if not out:
        text = ",".join(f"{k}{op}{v if isinstance(v, str) else f'{v:g}'}" for k, op, v in conds)
        raise InputError(f"--target ... where {text}: matches none of the sweep's cases")
    return out


def filter_suite(suite, conds):
    """``suite`` cut to the cases and images that meet ``conds`` (:func:`parse_only`); the suite itself if none."""
    if not conds:
        return suite
    keys = {k for k, _, _ in conds}
    envs = _keep(suite.envmaps, "envmap", conds, lambda e: e.name)
    out = dataclasses.replace(suite, envmaps=envs, materials=_keep(suite.materials, "material", conds, lambda m: m.name),
                              theta_deg=_keep(suite.theta_deg, "theta", conds),
                              phi_deg=_keep(suite.phi_deg, "phi", conds))
    im = suite.images
    if im is None:
        if keys & {"decor", "view"}:
            raise InputError(f"--only {', '.join(sorted(keys & {'decor', 'view'}))}: the suite has no image cases")
        return out
    if keys & {"material", "theta", "phi"} and not keys & {"decor", "view"}:
        return dataclasses.replace(out, images=None)
    im_envs = tuple(e for e in im.envmaps if e.name in {x.name for x in envs})
    if not im_envs:
        return dataclasses.replace(out, images=None)
    return dataclasses.replace(out, images=dataclasses.replace(
        im, envmaps=im_envs, decors=_keep(im.decors, "decor", conds, lambda d: getattr(d, "name", d)),
        views=_keep(im.views, "view", conds)))
