"""What the sub-commands share: the GT cache of ``--gt-cache``/``--no-gt-cache`` and its closing line."""
from __future__ import annotations

import argparse
import math
import sys

from ..io.errors import InputError, shown


def gt_cache(args):
    """The GT cache of ``--gt-cache DIR`` (default: $DECORVAL_GT_CACHE or ~/.cache/decorval/gt), or None."""
    if getattr(args, "no_gt_cache", False):
        return None
    from ..gt.cache import GTCache
    from ..io.files import output_folder
    if args.gt_cache is not None and not args.gt_cache.strip():
        raise InputError("--gt-cache is an empty path; name a folder, or --no-gt-cache")
    cache = GTCache(args.gt_cache)
    output_folder(cache.root, "GT cache (--gt-cache, or $DECORVAL_GT_CACHE)")
    return cache


def cache_line(cache) -> None:
    """How many GT renders the cache gave back and how many were rendered (stderr)."""
    if cache is not None and cache.hits + cache.misses:
        print(f"decorval: GT cache {cache.root}: {cache.hits} reused, {cache.misses} rendered"
              + (f", {cache.damaged} damaged entries replaced" if cache.damaged else ""), file=sys.stderr)


def noise_notice(path, n: dict) -> str:
    """The one notice line of an env map's negatives within compression noise, set to 0."""
    return (f"decorval: notice: {path}: {n['count']} texels slightly negative (down to {n['most_negative']:.3g}, within "
            f"{n['threshold']:.3g}, 1 % of the map's mean luminance: compression noise) set to 0")


def add_gt_cache_args(sp) -> None:
    sp.add_argument("--gt-cache", metavar="DIR", default=None,
                    help="GT render cache (default: $DECORVAL_GT_CACHE or ~/.cache/decorval/gt)")
    sp.add_argument("--no-gt-cache", action="store_true", help="render every GT, read and write no cache")


def add_only_arg(sp) -> None:
    sp.add_argument("--only", action="append", default=[], metavar="KEY=PATTERN,...",
                    help="run a part of the suite: material, envmap, decor, view = shell patterns (| between them), "
                         "theta, phi with =, <, <=, >, >=; e.g. 'material=lacquer*,theta<=60' (repeatable; all hold)")


def only_of(suite, args):
    """``suite`` cut to ``--only`` (:mod:`validation.config.only`)."""
    from ..config.only import filter_suite, parse_only
    return filter_suite(suite, parse_only(args.only))


def add_case_args(sp) -> None:
    """The suite and the one case of it that a command works on (``decompose``, ``export-case``)."""
    from ..config.bounds import MAX_THETA_DEG, MAX_TURN_DEG
    sp.add_argument("suite", help="suite TOML file (materials, env maps, settings)")
    sp.add_argument("--material", required=True)
    sp.add_argument("--envmap", required=True)
    sp.add_argument("--theta", type=bounded(0.0, MAX_THETA_DEG), required=True, help="view zenith angle, degrees")
    sp.add_argument("--phi", type=bounded(-MAX_TURN_DEG, MAX_TURN_DEG), default=0.0, help="view azimuth, degrees")


def case_of(suite, args):
    """The :class:`validation.config.Case` that ``--material``, ``--envmap``, ``--theta`` and ``--phi`` name
    (one line, exit 2, for a name the suite lacks)."""
    from ..config import Case
    mats = {m.name: m for m in suite.materials}
    envs = {e.name: e for e in suite.envmaps}
    if args.material not in mats:
        raise InputError(f"{args.suite}: --material {shown(args.material)}: not in the suite (has: {', '.join(mats)})")
    if args.envmap not in envs:
        raise InputError(f"{args.suite}: --envmap {shown(args.envmap)}: not in the suite (has: {', '.join(envs)})")
    return Case(mats[args.material], envs[args.envmap], args.theta, args.phi)


def add_set_arg(sp) -> None:
    sp.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a real-time setting, e.g. specular.samples=64 (repeatable)")


#: What status 1 means, per sub-command (the others never exit with 1).
STATUS_1 = {"run": "a case regressed against --baseline, GT-suspect cases (without --allow-suspect-gt), or a "
                   "non-finite value in the results",
            "compare": "a case regressed", "tune": "no combination meets the --target"}


def exit_status_text(command: str | None) -> str:
    """The exit statuses of ``command`` (None: the ``decorval`` command itself), for its ``--help``."""
    one = STATUS_1.get(command) if command else "see each sub-command's --help"
    lines = ["exit status:", "  0    done" + (" (run: and no case regressed)" if command == "run" else "")]
    if one:
        lines.append(f"  1    {one}")
    lines += ["  2    bad input: one line on stderr naming the file, the key and what is allowed",
              "  70   internal error: one line; the traceback in OUT/error.log (or ~/.cache/decorval/error.log)",
              "  74   the disk cannot take what the run writes (full, read-only, failing): finished cases are kept",
              *(["  75   the Dask scheduler went away: finished cases are kept; run again to resume"]
                if command in (None, "run") else []),
              "  130  Ctrl-C; 141 stdout closed by its reader; 143 SIGTERM (a run keeps its finished cases)"]
    return "\n".join(lines)


def version_text() -> str:
    """``decorval X (mitsuba Y, drjit Z, Python V)``, from the installed metadata (imports neither library)."""
    import platform
    from importlib import metadata

    def v(dist):
        try:
            return metadata.version(dist)
        except metadata.PackageNotFoundError:
            return "not installed"
    return (f"decorval {v('decorval')} (mitsuba {v('mitsuba')}, drjit {v('drjit')}, "
            f"Python {platform.python_version()})")


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors: a bad argument is an :class:`InputError` (one line, exit 2), not usage text."""

    def error(self, message):
        raise InputError(f"{self.prog}: {' '.join(message.split())} (see {self.prog} --help)")


def bounded(lo: float, hi: float, integer: bool = False, lo_open: bool = False, hi_open: bool = False):
    """An argparse ``type``: a finite number (an integer if ``integer``) within ``lo`` and ``hi``."""
    lo_t, hi_t = (str(int(lo)), str(int(hi))) if integer else (f"{lo:g}", f"{hi:g}")
    rng = f"{'(' if lo_open else '['}{lo_t}, {hi_t}{')' if hi_open else ']'}"

    def parse(text: str):
        try:
            v = int(text) if integer else float(text)
        except ValueError:
            v = None
        if v is None or not math.isfinite(v) or v < lo or v > hi or (lo_open and v == lo) or (hi_open and v == hi):
            raise argparse.ArgumentTypeError(f"{shown(text)}: expected {'an integer' if integer else 'a number'} "
                                             f"in {rng}")
        return v
    return parse
