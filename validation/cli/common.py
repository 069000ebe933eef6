"""What the sub-commands share: the GT cache of ``--gt-cache``/``--no-gt-cache`` and its closing line."""
from __future__ import annotations

import sys


def gt_cache(args):
    """The GT cache of ``--gt-cache DIR`` (default: $DECORVAL_GT_CACHE or ~/.cache/decorval/gt), or None."""
    if getattr(args, "no_gt_cache", False):
        return None
    from ..gt.cache import GTCache
    return GTCache(args.gt_cache)


def cache_line(cache) -> None:
    """How many GT renders the cache gave back and how many were rendered (stderr)."""
    if cache is not None and cache.hits + cache.misses:
        print(f"decorval: GT cache {cache.root}: {cache.hits} reused, {cache.misses} rendered"
              + (f", {cache.damaged} damaged entries replaced" if cache.damaged else ""), file=sys.stderr)


def add_gt_cache_args(sp) -> None:
    sp.add_argument("--gt-cache", metavar="DIR", default=None,
                    help="GT render cache (default: $DECORVAL_GT_CACHE or ~/.cache/decorval/gt)")
    sp.add_argument("--no-gt-cache", action="store_true", help="render every GT, read and write no cache")


def add_set_arg(sp) -> None:
    sp.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a real-time setting, e.g. specular.samples=64 (repeatable)")
