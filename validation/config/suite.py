"""Suite files (TOML): parsing and validation with one clear error line per problem.

A suite lists materials, environment maps and a sweep of view angles; its
cases are the product materials x envmaps x theta x phi. Keys::

    name = "quick"                 # required
    spp = 1024                     # GT samples per pixel (required, >= 2)
    gt_pixels = 32                 # optional: film side of a GT render
    gt_seed = 0                    # optional: another number gives independent GT renders (default 0)
    ladder = true                  # optional: evaluate the approximation ladder of every case
    cross_check = true             # optional: check every GT against the exact reference (the ladder's
                                   #   exact step; with the ladder off, that step alone)
    pareto = ["specular.samples=8,32,128", "dp.resolution=128,256"]
                                   # optional: a speed-accuracy sweep on the run's own GT
    [settings]                     # optional: real-time model knobs (realtime_model.settings)
    specular.samples = 32          #   dotted keys, or sub-tables such as [settings.specular]
    [[envmaps]]
    name = "interior"
    file = "../envmaps/interior.exr"  # relative to the suite file, or absolute
    rotation_deg = 0.0             # about +Z, optional
      lights = ["flashlight"]      # optional: names of [[lights]] that shine with this map
      clamp_bad_pixels = false     # optional: clamp NaN/inf/negative pixels instead of refusing the map
      sh.coefficients = "sh.txt"   # optional: an engine's SH to score instead of decorval's (config.engine;
      dp.levels = "dp"             #   sh.format), its dual-paraboloid levels; [settings] lut.file, lut.axes
    [[lights]]                     # optional: virtual lights (W/sr, metres; Mitsuba's point/spot)
    name = "flashlight"
    type = "spot"                  # "spot" or "point"
    position = [0.3, -0.2, 0.8]
    target = [0.0, 0.0, 0.0]       # spot only
    intensity = [2.0, 2.0, 2.0]    # radiant intensity, W/sr
    cutoff_angle = 20.0            # spot only, degrees (Mitsuba's default)
    beam_width = 15.0              # spot only, optional (default 0.75 cutoff_angle)
    [[materials]]
    name = "oak_satin"
    base_color = [0.45, 0.30, 0.18]  # linear Rec.709, each in [0, 1]
    roughness = 0.45               # perceptual roughness in [0, 1] (alpha = roughness^2)
    metallic = 0.0                 # in [0, 1]
      physical = { conductor = "Cr" }  # optional: the physical counterpart (validation.gt.physical):
                                   #   ior (coating, default 1.5), conductor (a Mitsuba material
                                   #   name) or eta and k ([r, g, b] each; needed when metallic > 0)
    physical = true                # optional: also render GT with the physical BSDFs (model error)
    clamp_bad_pixels = false       # optional: every env map's clamp_bad_pixels unless its table says
    stability = false              # optional: run the stability checks (validation.cases.stability) into the report
    techniques = false             # optional: both specular techniques (fis_dp, prefiltered) on the run's GT,
                                   #   at a ladder of costs each (validation.analysis.techniques)
    [[decors]]                     # optional: decor materials as maps (validation.io.maps, validation.cases.decor)
    name = "my_oak"
    maps = "../decor/my_oak"       # a folder of maps, or procedural = "wood_knot" (+ resolution, seed)
    repeat_m = [0.3, 0.3]          # physical size of one texture repeat (metres)
    height_scale_m = 0.0005        # metres per unit of height.png/exr (if the folder has one)
    roughness = 0.5                # uniform fallbacks for maps the folder lacks
    conductor = "Cr"               # optional: the metal of its metallic texels (physical counterpart)
    [images]                       # optional: image cases (decor x envmap x view)
    decors = ["my_oak", "tile_grout"]  # [[decors]] names or procedural names
    envmaps = ["interior"]
    views = ["top_light_down", "fig6_cam70_light45", "grazing_80", "grazing_85"]
    width = 96                     # film width in pixels (height from the table's aspect)
    spp = 256
    table_size_m = [1.2, 0.7]
    noise_target = 0.05            # median per-pixel GT relative standard error to aim for
    [[views]]                      # optional: image views by the tracked eye (metres, table frame, Z up)
    name = "seated_left"
    eye = [-0.4, -0.5, 0.45]
    light = "flashlight"           # optional: one of [[lights]], shining with this view
    [sweep]
    theta_deg = [0, 30, 60, 75, 85]  # each in [0, 90)
    phi_deg = [0, 90, 180, 270]
    [gate]                         # optional: rules of decorval compare (validation.config.gate)
    alpha = 0.01
    tolerance_pp = 0.005
"""
from __future__ import annotations

import tomllib
from pathlib import Path

from ..io.errors import InputError
from ..io.files import read_input

from .bounds import MAX_CASES
from .checks import boolean, unique_names
from .decors import load_decors, load_images, load_views
from .engine import load_engine_lut
from .lighting import load_envmaps, load_lights
from .materials import load_materials
from .gate import load_gate
from .options import load_settings, load_sweep, load_top_level
from .specs import Suite, SuiteError
from .vary import check_combinations, check_sweep_knobs


def load_suite(path) -> Suite:
    """Parse and validate a suite file; raise :class:`SuiteError` (one line) on any problem.

    The tables are checked in a fixed order (top-level keys, lights, envmaps, materials, unique
    names, sweep, settings, decors, images, gate), so a file with several problems always reports the
    same one first.
    """
    path = Path(path)
    data = _read_toml(path)
    top = load_top_level(data, path)
    lights = load_lights(data.get("lights", []), path)
    envs = load_envmaps(data["envmaps"], lights, path,
                        boolean(data.get("clamp_bad_pixels", False), path, "clamp_bad_pixels"))
    mats, physical_specs = load_materials(data["materials"], path)
    unique_names("envmaps", envs, path)
    unique_names("materials", mats, path)
    theta_deg, phi_deg = load_sweep(data["sweep"], path)
    n_cases = len(envs) * len(mats) * len(theta_deg) * len(phi_deg)
    if n_cases > MAX_CASES:
        raise SuiteError(f"{path}: {n_cases} cases (envmaps x materials x theta x phi); at most {MAX_CASES}, so "
                         f"that results.json (about 5 kB a case) stays small enough to read, report and gate")
    settings_table, engine_lut = load_engine_lut(data.get("settings", {}), path)
    settings = load_settings(settings_table, path)
    check_combinations(settings, top["pareto"], f"{path}: pareto")
    decors = load_decors(data.get("decors", []), path)
    images = load_images(data.get("images"), decors, envs, path, load_views(data.get("views", []), lights, path))
    gate = load_gate(data.get("gate"), path, [m.name for m in mats] + [getattr(d, "name", d) for d in images.decors]
                     if images else [m.name for m in mats])
    suite = Suite(path=path.resolve(), envmaps=tuple(envs), materials=tuple(mats), theta_deg=theta_deg,
                  phi_deg=phi_deg, settings=settings, physical_specs=physical_specs, images=images, gate=gate,
                  engine_lut=engine_lut, **top)
    check_sweep_knobs(suite, suite.pareto, f"{path}: pareto")
    return suite


#: The largest suite file read (a suite of 200,000 materials is about 25 MB).
MAX_SUITE_BYTES = 64 * 2 ** 20


def _read_toml(path: Path) -> dict:
    """The file's TOML as a dict; a file that is not a regular UTF-8 TOML file is a :class:`SuiteError`."""
    try:
        raw = read_input(path, "suite file", MAX_SUITE_BYTES)
    except InputError as exc:
        raise SuiteError(str(exc)) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SuiteError(f"{path}: not UTF-8 text (byte {exc.start}: {raw[exc.start:exc.start + 1]!r}); TOML "
                         f"files are UTF-8") from None
    try:
        return tomllib.loads(text.removeprefix("\ufeff"))
    except tomllib.TOMLDecodeError as exc:
        raise SuiteError(f"{path}: not valid TOML ({' '.join(str(exc).split())})") from None
    except RecursionError:
        raise SuiteError(f"{path}: not valid TOML (nested too deeply)") from None
