"""How a suite is run: its top-level keys, ``[sweep]`` and ``[settings]``."""
from __future__ import annotations

from realtime_model.pipeline import RealtimeSettings

from ..io.errors import InputError
from .bounds import MAX_SEED, MAX_SPP, MAX_THETA_DEG, MAX_TURN_DEG
from .checks import boolean, check_name, number, required, shown, unknown_keys
from .specs import GT_PIXELS, Suite, SuiteError
from .vary import parse_vary


def load_top_level(data: dict, f) -> dict:
    """The top-level scalars and ``pareto`` as :class:`Suite` keyword arguments.

    Also refuses unknown top-level keys and missing required tables, before any table is read.
    """
    unknown_keys(data, {"name", "spp", "gt_pixels", "gt_seed", "ladder", "cross_check", "pareto", "physical",
                        "settings", "envmaps", "lights", "materials", "sweep", "decors", "images", "stability",
                        "gate", "clamp_bad_pixels", "views", "techniques"}, f, "")
    required(data, ("name", "spp", "envmaps", "materials", "sweep"), f, "")
    name = check_name(data["name"], f, "name")
    spp = number(data["spp"], f, "spp", lo=2, hi=MAX_SPP, integer=True)
    gt_pixels = number(data.get("gt_pixels", GT_PIXELS), f, "gt_pixels", lo=4, hi=1024, integer=True)
    gt_seed = number(data.get("gt_seed", Suite.gt_seed), f, "gt_seed", lo=0, hi=MAX_SEED, integer=True)
    ladder = boolean(data.get("ladder", Suite.ladder), f, "ladder")
    cross_check = boolean(data.get("cross_check", Suite.cross_check), f, "cross_check")
    stability = boolean(data.get("stability", Suite.stability), f, "stability")
    physical = boolean(data.get("physical", Suite.physical), f, "physical")
    techniques = boolean(data.get("techniques", Suite.techniques), f, "techniques")
    pareto = data.get("pareto", [])
    if not isinstance(pareto, list) or not all(isinstance(x, str) for x in pareto):
        raise SuiteError(f"{f}: pareto = {shown(pareto)}: expected a list of \"KEY=V1,V2,...\" strings")
    try:
        pareto = tuple((k, tuple(v)) for k, v in parse_vary(pareto))
    except InputError as exc:  # the same syntax as --vary, reported as the suite's key
        raise SuiteError(f"{f}: pareto: {str(exc).removeprefix('--vary ')}") from None
    return dict(name=name, spp=int(spp), gt_pixels=int(gt_pixels), gt_seed=int(gt_seed), ladder=ladder,
                cross_check=cross_check, stability=stability, physical=physical, pareto=pareto,
                techniques=techniques)


def load_sweep(sw, f) -> tuple:
    """``[sweep]``: the view angles ``(theta_deg, phi_deg)``, tuples of floats (phi defaults to 0)."""
    if not isinstance(sw, dict):
        raise SuiteError(f"{f}: sweep: expected a table [sweep]")
    unknown_keys(sw, {"theta_deg", "phi_deg"}, f, "sweep.")
    angles = {}
    for key, lo, hi in (("theta_deg", 0.0, MAX_THETA_DEG), ("phi_deg", -MAX_TURN_DEG, MAX_TURN_DEG)):
        v = sw.get(key, [0.0] if key == "phi_deg" else None)
        if not isinstance(v, list) or not v:
            raise SuiteError(f"{f}: sweep.{key}: expected a non-empty list of degrees")
        angles[key] = tuple(float(number(a, f, f"sweep.{key}", lo, hi)) + 0.0 for a in v)  # -0.0 is 0.0
        seen = set()
        for a in angles[key]:
            if a in seen:
                raise SuiteError(f"{f}: sweep.{key}: {a:g} appears twice; each angle once")
            seen.add(a)
    return angles["theta_deg"], angles["phi_deg"]


def load_settings(tab, f) -> RealtimeSettings:
    """``[settings]``: the real-time model's knobs (:meth:`RealtimeSettings.from_dict` checks them)."""
    if not isinstance(tab, dict):
        raise SuiteError(f"{f}: settings: expected a table [settings]")
    try:
        return RealtimeSettings.from_dict(tab)
    except (TypeError, ValueError) as exc:
        raise SuiteError(f"{f}: settings.{exc}") from None
