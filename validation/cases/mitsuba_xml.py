"""An angle case's GT scene as a Mitsuba 3 XML file, with its env map beside it, to render with ``mitsuba`` alone.

:func:`scene_xml` writes the scene dict that decorval renders (:func:`validation.gt.scene.scene_dict`) as
Mitsuba's XML (format 3.0.0): each nested plugin dict becomes an element of its kind (``bsdf``,
``emitter``, ...) named by its key, ``rgb`` dicts ``<rgb>``, 3-lists ``<point>``, transforms a
``<matrix>``; the env map's Bitmap becomes ``<string name="filename">`` of an EXR holding exactly the
array decorval lights the GT with (its reading converts chromaticities, which Mitsuba's own reader
would not). The physical-BSDF scene loads in plain Mitsuba; the model's uses ``decor_ggx``, which
:func:`validation.gt.plugins.register` adds to a Python session.

In the cases layer, not in :mod:`validation.gt`: it renders nothing, so it is not part of the GT cache's key.
"""
from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from ..gt.variant import mi

#: The element of each plugin type that decorval's scenes use.
KIND = {"direct": "integrator", "decor_rt": "integrator", "envmap": "emitter", "point": "emitter",
        "spot": "emitter", "rectangle": "shape", "orthographic": "sensor", "perspective": "sensor",
        "hdrfilm": "film", "box": "rfilter", "independent": "sampler", "decor_ggx": "bsdf", "diffuse": "bsdf",
        "roughplastic": "bsdf", "roughconductor": "bsdf", "blendbsdf": "bsdf", "conductor": "bsdf",
        "plastic": "bsdf", "bitmap": "texture"}


def _number(v) -> str:
    return repr(float(v))


def _property(name: str, v, depth: int) -> list:
    pad = "    " * depth
    n = quoteattr(name)
    if isinstance(v, dict):
        if v.get("type") == "rgb":
            return [f'{pad}<rgb name={n} value="{", ".join(_number(x) for x in v["value"])}"/>']
        return _element(v, name, depth)
    if isinstance(v, mi.ScalarTransform4f):
        m = np.array(v.matrix, dtype=np.float64).reshape(4, 4)
        return [f"{pad}<transform name={n}>", f'{pad}    <matrix value="{" ".join(_number(x) for x in m.ravel())}"/>',
                f"{pad}</transform>"]
    if isinstance(v, bool):
        return [f'{pad}<boolean name={n} value="{"true" if v else "false"}"/>']
    if isinstance(v, int):
        return [f'{pad}<integer name={n} value="{v}"/>']
    if isinstance(v, float):
        return [f'{pad}<float name={n} value="{_number(v)}"/>']
    if isinstance(v, str):
        return [f"{pad}<string name={n} value={quoteattr(v)}/>"]
    if isinstance(v, (list, tuple)) and len(v) == 3:
        return [f'{pad}<point name={n} value="{", ".join(_number(x) for x in v)}"/>']
    raise TypeError(f"no Mitsuba XML for the property {name!r} ({type(v).__name__})")


def _element(d: dict, name: str | None, depth: int) -> list:
    kind = KIND.get(d["type"])
    if kind is None:
        raise TypeError(f"no Mitsuba XML element for plugin type {d['type']!r}")
    pad = "    " * depth
    head = f"{pad}<{kind} type={quoteattr(d['type'])}" + (f" name={quoteattr(name)}" if name else "")
    body = [line for k, v in d.items() if k != "type" for line in _property(k, v, depth + 1)]
    return [head + ">", *body, f"{pad}</{kind}>"] if body else [head + "/>"]


def scene_xml(scene: dict, envmap_file: str) -> str:
    """The XML text of ``scene`` (a :func:`validation.gt.scene.scene_dict`), its env map read from ``envmap_file``."""
    lines = ['<scene version="3.0.0">']
    for key, v in scene.items():
        if key == "type":
            continue
        if isinstance(v, dict) and v.get("type") == "envmap":
            v = {**{k: x for k, x in v.items() if k != "bitmap"}, "filename": envmap_file}
        lines += _element(v, key, 1)
    return "\n".join(lines + ["</scene>", ""])


def write_case(req, folder, stem: str) -> Path:
    """``folder/stem.xml`` of the GT render ``req`` (:class:`validation.gt.scene.AngleRender`), with the env map
    as decorval reads it in ``folder/envmap.exr``; the XML's path."""
    from ..io.exr import read_envmap, write_exr_rgb
    from ..io.files import atomic_write
    from ..gt.scene import envmap_dict, scene_dict
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    env = folder / "envmap.exr"
    write_exr_rgb(env, read_envmap(req.envmap, req.clamp_bad_pixels, ldr=req.ldr))
    scene = scene_dict(envmap_dict(req.envmap, req.rotation_deg, req.clamp_bad_pixels, req.ldr), req.bsdf, req.theta_deg,
                       req.phi_deg, req.spp, req.pixels, req.seed, req.lights)
    path = folder / f"{stem}.xml"
    atomic_write(path, scene_xml(scene, env.name).encode())
    return path
