"""``decorval sh ENVMAP.exr [--json]``: the order-3 SH coefficients of an env map."""
from __future__ import annotations

import sys
from pathlib import Path

from ..config.bounds import MAX_TURN_DEG
from ..io.errors import InputError
from .common import noise_notice
from .common import bounded


def add_parser(sub) -> None:
    s = sub.add_parser("sh", help="print the order-3 SH coefficients of an env map")
    s.add_argument("envmap")
    s.add_argument("--json", action="store_true", help='JSON: {"order": 3, "coefficients": [[r,g,b] x 9]}')
    s.add_argument("--rotation-deg", type=bounded(-MAX_TURN_DEG, MAX_TURN_DEG), default=0.0,
                   help="rotation of the map about +Z")
    s.add_argument("--clamp-bad-pixels", action="store_true",
                   help="set NaN and negative pixels to 0 and +inf to the map's largest finite value instead of refusing")
    s.set_defaults(func=main)


def main(args) -> int:
    path = Path(args.envmap)
    if not path.is_file():
        raise InputError(f"{path}: no such env map file")
    from ..io.exr import read_envmap
    notices = []
    rgb = read_envmap(path, args.clamp_bad_pixels, notices, hint="--clamp-bad-pixels")
    for n in notices:
        print(noise_notice(path, n), file=sys.stderr)
    from realtime_model import envmap, sh_irradiance
    L = sh_irradiance.sh_project(envmap.Equirect.from_array(rgb, args.rotation_deg))
    if args.json:
        from ..engine.sh import decorval_document
        from ..io.files import json_text
        print(json_text(decorval_document(L)))
    else:
        print(f"# {path}: SH coefficients L_lm (order {sh_irradiance.SH_ORDER}), RGB")
        for (l, m), row in zip(sh_irradiance.SH_INDEX, L):
            print(f"L[{l},{m:+d}] = {row[0]: .6e} {row[1]: .6e} {row[2]: .6e}")
    return 0
