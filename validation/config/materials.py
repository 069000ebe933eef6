"""What a case shows: ``[[materials]]`` and each one's ``physical`` counterpart table.

Also the names of the measured conductors a counterpart (or a decor) may name, found in
Mitsuba's data folder without importing Mitsuba.
"""
from __future__ import annotations

import importlib.util
from pathlib import Path

from realtime_model.pipeline import Material

from .bounds import ETA_RANGE, K_RANGE
from .checks import boolean, check_name, number, required, rgb, shown, string, tables, unknown_keys, vec3
from .specs import PhysicalSpec, SuiteError


def conductor_names() -> list[str]:
    """Names of the measured conductors that ship with Mitsuba (``data/ior/<name>.eta.spd``)."""
    spec = importlib.util.find_spec("mitsuba")
    d = Path(spec.origin).parent / "data" / "ior" if spec and spec.origin else None
    if d is None or not d.is_dir():
        return []
    return sorted(p.name[: -len(".eta.spd")] for p in d.glob("*.eta.spd") if (d / (p.name[:-8] + ".k.spd")).exists())


def load_materials(items, f) -> tuple:
    """``[[materials]]`` (required, non-empty): ``(materials, ((name, PhysicalSpec or None), ...))``."""
    mats, specs = [], []
    for k, m in tables(items, f, "materials", non_empty=True):
        unknown_keys(m, {"name", "base_color", "roughness", "metallic", "specular", "physical"}, f, k)
        required(m, ("name", "base_color", "roughness", "metallic"), f, k)
        bc = rgb(m["base_color"], f, k + "base_color")
        mats.append(Material(check_name(m["name"], f, k + "name"), bc,
                             float(number(m["roughness"], f, k + "roughness", 0.0, 1.0)),
                             float(number(m["metallic"], f, k + "metallic", 0.0, 1.0)),
                             boolean(m.get("specular", True), f, k + "specular")))
        if not mats[-1].specular:
            if mats[-1].metallic != 0.0:
                raise SuiteError(f"{f}: {k}specular = false: a material without a specular lobe is Lambertian, "
                                 f"so metallic must be 0 (got {mats[-1].metallic:g})")
            if m.get("physical") is not None:
                raise SuiteError(f"{f}: {k}physical: a Lambertian material (specular = false) is its own physical "
                                 f"counterpart (Mitsuba's diffuse BSDF); leave physical out")
            specs.append((mats[-1].name, None))
            continue
        specs.append((mats[-1].name, load_physical(m.get("physical"), mats[-1].metallic, f, k + "physical")))
    return mats, tuple(specs)


def load_physical(tab, metallic: float, f, key):
    """The PhysicalSpec of a material from its ``physical`` table (None when a metal has no conductor)."""
    if tab is None:
        return PhysicalSpec() if metallic == 0.0 else None
    if not isinstance(tab, dict):
        raise SuiteError(f"{f}: {key} = {shown(tab)}: expected a table such as {{ conductor = \"Cr\" }}")
    unknown_keys(tab, {"ior", "conductor", "eta", "k"}, f, key + ".")
    ior = float(number(tab.get("ior", PhysicalSpec.ior), f, key + ".ior", 1.0, 4.0))
    if ior <= 1.0:
        raise SuiteError(f"{f}: {key}.ior = {ior:g}: must be in (1, 4] (a coating of index 1 is no coating; "
                         f"Mitsuba refuses it)")
    cond = tab.get("conductor")
    if cond is not None:
        cond = string(cond, f, key + ".conductor")
        names = conductor_names()
        if cond not in names:
            raise SuiteError(f"{f}: {key}.conductor = {shown(cond)}: not a measured conductor of Mitsuba "
                             f"(e.g. {', '.join(n for n in ('Al', 'Ag', 'Au', 'Cr', 'Cu', 'W') if n in names)})")
    eta = k = None
    if ("eta" in tab) != ("k" in tab):
        raise SuiteError(f"{f}: {key}: eta and k go together")
    if "eta" in tab:
        if cond is not None:
            raise SuiteError(f"{f}: {key}: give either conductor or eta and k, not both")
        eta = vec3(tab["eta"], f, key + ".eta", *ETA_RANGE)
        k = vec3(tab["k"], f, key + ".k", *K_RANGE)
    spec = PhysicalSpec(ior, cond, eta, k)
    if metallic > 0.0 and not spec.has_conductor:
        raise SuiteError(f"{f}: {key}: metallic = {metallic:g} needs conductor (a name) or eta and k")
    return spec
