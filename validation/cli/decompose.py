"""``decorval decompose SUITE.toml --material M --envmap E --theta T``: the approximation ladder of one case."""
from __future__ import annotations


from .common import add_case_args, add_gt_cache_args, add_set_arg, case_of, gt_cache


def add_parser(sub) -> None:
    dc = sub.add_parser("decompose", help="the approximation ladder of one case")
    add_case_args(dc)
    dc.add_argument("--json", action="store_true")
    add_set_arg(dc)
    add_gt_cache_args(dc)
    dc.set_defaults(func=main)


def main(args) -> int:
    from ..config import load_suite
    from ..config.vary import apply_sets
    suite = apply_sets(load_suite(args.suite), args.set)
    case = case_of(suite, args)
    import dataclasses

    from ..analysis.ladder import marginal
    from ..cases.angle import AngleCases
    from ..records.vocabulary import LADDER_CAUSES
    one = dataclasses.replace(suite, ladder=True)
    rec = AngleCases(one, gt_cache(args)).record(case)
    if args.json:
        from ..io.files import json_text
        print(json_text({k: rec[k] for k in ("material", "envmap", "theta_deg", "phi_deg", "ladder", "exact",
                                             "gt_suspect")}))
        return 0
    print(f"# {args.material} under {args.envmap}, theta={args.theta:g} phi={args.phi:g} "
          f"(GT {suite.spp} spp; errors relative to GT luminance)")
    print(f"{'step':12s} {'error':>9s}  {'the step':>9s}  what the step adds (and checks)")
    d = marginal(rec["ladder"])
    ex = rec["exact"]
    for s in rec["ladder"]:
        step = s["step"]
        extra = ""
        if step == "exact":
            extra = f"  z vs GT {ex['z']:+.2f}" if ex["z"] is not None else ""
            if "confirm" in ex:
                extra += f", independent check z {ex['confirm']['z']:+.2f}"
            if rec["gt_suspect"]:
                extra += "  GT-SUSPECT: GT and the exact reference disagree beyond noise"
        cause = f"  {100 * d[step]:+8.2f}%  {LADDER_CAUSES[step]}" if step in d else ""
        print(f"{step:12s} {100 * s['rel_error']:+8.2f}%{cause}{extra}")
    return 0
