"""``decorval export-case SUITE --material M --envmap E --theta T [--phi P] --out DIR``: a case's GT as Mitsuba XML.

Writes ``DIR/model.xml`` (the model's BSDF, ``decor_ggx``: register decorval's plugins first),
``DIR/physical.xml`` (the material's physical counterpart, Mitsuba's own BSDFs: plain ``mitsuba``
renders it), the env map as decorval lights it (``DIR/envmap.exr``), ``DIR/case.json`` (the case, its
seed, samples and how the GT reduces the image) and ``DIR/README.txt`` with the commands.
"""
from __future__ import annotations

from .common import add_case_args, case_of

README = """The GT of {name}, as decorval renders it (Mitsuba 3, variant {variant}).

Render with Mitsuba alone (writes physical.exr):
    mitsuba -m {variant} physical.xml

The model's BSDF (decor_ggx) is decorval's plugin; from decorval's environment:
    python -c "from validation.gt import plugins; from validation.gt.variant import mi; plugins.register(); \\
mi.Bitmap(mi.render(mi.load_file('model.xml'))).write('model.exr')"

The GT value is the mean over the {pixels} x {pixels} pixels of the image and its standard error their
standard deviation / {pixels} (case.json); the image sees a {footprint:g} m square of the table.
"""


def add_parser(sub) -> None:
    s = sub.add_parser("export-case", help="write a case's GT scene as Mitsuba XML, with its env map")
    add_case_args(s)
    s.add_argument("--out", required=True, help="output folder")
    s.set_defaults(func=main)


def main(args) -> int:
    from ..config import load_suite
    suite = load_suite(args.suite)
    case = case_of(suite, args)
    from ..io.files import output_folder, write_json
    out = output_folder(args.out, "export folder (--out)")
    from ..cases.angle import gt_request
    from ..cases import mitsuba_xml
    from ..gt import physical
    from ..gt.scene import PATCH_HALF_SIZE, case_seed
    from ..gt.variant import VARIANT
    m = case.material
    seed = case_seed(*suite.seed_key(*case.key))
    req = gt_request(suite, case, seed)
    written = [mitsuba_xml.write_case(req, out, "model")]
    spec = suite.physical_spec(m.name)
    if spec is not None:
        phys = gt_request(suite, case, seed, bsdf=physical.bsdf_dict(spec, m.base_color, m.roughness, m.metallic))
        written.append(mitsuba_xml.write_case(phys, out, "physical"))
    name = f"{m.name} under {args.envmap} at theta {args.theta:g}, phi {args.phi:g}"
    write_json(out / "case.json", {"suite": str(args.suite), "material": m.name, "envmap": args.envmap,
                                   "theta_deg": args.theta, "phi_deg": args.phi, "spp": req.spp, "seed": req.seed,
                                   "pixels": req.pixels, "variant": VARIANT, "files": [p.name for p in written],
                                   "gt": "mean of the pixels; standard error = their standard deviation / pixels"})
    (out / "README.txt").write_text(README.format(name=name, variant=VARIANT, pixels=req.pixels,
                                                  footprint=2 * PATCH_HALF_SIZE))
    print(f"decorval: wrote {', '.join(p.name for p in written)} and envmap.exr for {name} in {out}")
    return 0
