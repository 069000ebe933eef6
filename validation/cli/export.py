"""``decorval export ENVMAP --out DIR``: the model's precomputation of a map in engine formats.

Writes, for the map (rotated by ``--rotation-deg``) and the real-time settings (``--set``):

- ``DIR/<format>/``: the SH irradiance in each requested format's convention and frame
  (``gltf/ibl.gltf`` with the prefiltered specular cube, ``filament/sh.txt``, ``unity/sh_unity.json``,
  ``decorval/sh.json``);
- ``DIR/lut.exr`` and ``DIR/lut.png``: the BRDF LUT (float32 and 16-bit);
- ``DIR/dp/level<k>_<upper|lower>.exr``: the dual-paraboloid levels;
- ``DIR/export.json``: what was exported, from which map and settings.

Every file has ``<file>.convention.json`` beside it; ``docs/conventions.md`` has them all.
"""
from __future__ import annotations

import sys
from pathlib import Path

from ..config.bounds import MAX_TURN_DEG
from ..io.errors import InputError, shown
from .common import add_set_arg, bounded, noise_notice

#: The side of the glTF specular cube's first mip (a power of two, at least 16).
CUBE_SIZES = (16, 32, 64, 128, 256, 512)


def add_parser(sub) -> None:
    s = sub.add_parser("export", help="write the model's SH, LUT and dual paraboloid of a map in engine formats")
    s.add_argument("envmap")
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--format", default="gltf,filament,unity,decorval",
                   help="comma-separated formats: gltf, filament, unity, decorval (default: all)")
    s.add_argument("--rotation-deg", type=bounded(-MAX_TURN_DEG, MAX_TURN_DEG), default=0.0,
                   help="rotation of the map about +Z")
    s.add_argument("--cube-size", type=int, choices=CUBE_SIZES, default=128,
                   help="side of the glTF specular cube's first mip (default 128)")
    s.add_argument("--clamp-bad-pixels", action="store_true",
                   help="set NaN and negative pixels to 0 and +inf to the map's largest finite value instead of refusing")
    add_set_arg(s)
    s.set_defaults(func=main)


def _formats(text: str) -> list:
    from ..engine.sh import FORMATS
    wanted = [f.strip() for f in text.split(",") if f.strip()]
    bad = [f for f in wanted if f not in FORMATS]
    if bad or not wanted:
        raise InputError(f"--format {shown(text)}: formats are {', '.join(FORMATS)} (comma-separated)")
    return list(dict.fromkeys(wanted))


def _sh_files(out: Path, E, formats, mips, name: str) -> list:
    from ..engine import gltf, images
    from ..engine.sh import FILE_NAMES, file_text
    from ..engine.conventions import sh_convention
    from ..io.files import atomic_write
    written = []
    for fmt in formats:
        d = out / fmt
        d.mkdir(parents=True, exist_ok=True)
        if fmt == "gltf":
            paths = gltf.write_gltf(d, E, mips, name)
        else:
            paths = [d / FILE_NAMES[fmt]]
            atomic_write(paths[0], file_text(E, fmt).encode())
        written += paths + [images.write_sidecar(paths[0], sh_convention(fmt))]
    return written


def main(args) -> int:
    path = Path(args.envmap)
    if not path.is_file():
        raise InputError(f"{path}: no such env map file")
    formats = _formats(args.format)
    from realtime_model.settings import RealtimeSettings

    from ..config.vary import settings_with_sets
    settings = settings_with_sets(RealtimeSettings(), args.set)
    if settings.sh.order != 3:
        raise InputError(f"--set sh.order={settings.sh.order}: engine formats hold 3 SH bands (sh.order = 3)")
    from ..io.files import output_folder, write_json
    out = output_folder(args.out, "export folder (--out)")
    from ..io.exr import read_envmap
    notices = []
    rgb = read_envmap(path, args.clamp_bad_pixels, notices, hint="--clamp-bad-pixels")
    for n in notices:
        print(noise_notice(path, n), file=sys.stderr)
    from realtime_model import envmap, pipeline

    from ..engine import gltf, images
    pre = pipeline.precompute(envmap.Equirect.from_array(rgb, args.rotation_deg), settings)
    mips = gltf.prefiltered_cube(pre.dp, args.cube_size, settings.specular) if "gltf" in formats else []
    from ..engine.sh import model_irradiance_sh
    written = _sh_files(out, model_irradiance_sh(pre), formats, mips, path.stem)
    written += images.write_lut(out, pre.lut)
    written += images.write_dp_levels(out / "dp", pre.dp.level_arrays)
    from ..io.files import file_digest
    write_json(out / "export.json", {
        "envmap": str(path), "envmap_sha256": file_digest(path), "rotation_deg": args.rotation_deg,
        "formats": formats, "settings": settings.as_dict(),
        "files": sorted(str(p.relative_to(out)) for p in written)})
    print(f"decorval: exported {path.name} as {', '.join(formats)} (+ LUT, dual paraboloid): {len(written)} files "
          f"in {out}")
    return 0
