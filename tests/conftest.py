"""Shared fixtures: the project's env maps and small synthetic ones."""
import os

os.environ["OPENBLAS_NUM_THREADS"] = "1"  # before numpy loads, as in decorval's own processes (validation/__init__)

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ENVMAPS = ROOT / "scenes" / "envmaps"


@pytest.fixture(scope="session")
def envmap_path():
    def get(name):
        return ENVMAPS / f"{name}.exr"
    return get


@pytest.fixture(scope="session")
def equirect():
    """Load a project env map as a :class:`realtime_model.envmap.Equirect` (cached)."""
    from realtime_model.envmap import Equirect
    from validation.io.exr import read_exr_rgb
    cache = {}

    def get(name, rotation_deg=0.0):
        key = (name, rotation_deg)
        if key not in cache:
            cache[key] = Equirect.from_array(read_exr_rgb(ENVMAPS / f"{name}.exr"), rotation_deg)
        return cache[key]
    return get


@pytest.fixture
def write_exr(tmp_path):
    """Write an (H, W, 3) array to an EXR under tmp_path; returns its path."""
    from validation.io.exr import write_exr_rgb

    def write(rgb, name="env.exr"):
        p = tmp_path / name
        write_exr_rgb(p, np.asarray(rgb, np.float32))
        return p
    return write


@pytest.fixture(scope="session")
def _shared_operators(tmp_path_factory):
    return tmp_path_factory.mktemp("dp-operators")


@pytest.fixture(autouse=True)
def _private_gt_cache(tmp_path_factory, monkeypatch, _shared_operators):
    """Every test gets an empty GT cache of its own (never the user's ~/.cache); the dual paraboloid's
    resampling operators, functions of the settings alone, are shared by the session's tests."""
    from validation.cases.operators import ENV_VAR as OPERATORS
    from validation.gt.cache import ENV_VAR
    monkeypatch.setenv(ENV_VAR, str(tmp_path_factory.mktemp("gtcache")))
    monkeypatch.setenv(OPERATORS, str(_shared_operators))


OAK = ("oak", (0.45, 0.30, 0.18), 0.45, 0.0)
STEEL = ("steel", (0.688, 0.649, 0.687), 0.35, 1.0)
PLASTER = ("plaster", (0.80, 0.78, 0.72), 1.0, 0.0, "specular = false\n")  # Lambertian


def _suite_toml(env="studio", name="t", spp=16, gt_pixels=8, materials=(OAK,), theta=(0,), phi=(0,), top="",
                env_extra="", extra="", env_name=None):
    """The text of a small suite: one env map (a project map name, or a path), the given materials and sweep.

    A material is ``(name, base_color, roughness, metallic)``, optionally with a fifth item: more lines of
    its table (``"specular = false\\n"``).

    ``top`` goes before the tables (ladder = false, physical = false, ...), ``env_extra`` into the
    [[envmaps]] table, ``extra`` at the end ([images], [[decors]], ...).
    """
    file = env if "/" in str(env) else ENVMAPS / f"{env}.exr"
    mats = "".join(f'[[materials]]\nname = "{n}"\nbase_color = [{c[0]}, {c[1]}, {c[2]}]\nroughness = {r}\n'
                   f"metallic = {m}\n{''.join(more)}" for n, c, r, m, *more in materials)
    return (f'name = "{name}"\nspp = {spp}\ngt_pixels = {gt_pixels}\n{top}\n[[envmaps]]\n'
            f'name = "{env_name or Path(str(file)).stem}"\nfile = "{file}"\n{env_extra}\n{mats}'
            f"[sweep]\ntheta_deg = {list(theta)}\nphi_deg = {list(phi)}\n{extra}")


@pytest.fixture(scope="session")
def suite_toml():
    """``suite_toml(**kw)``: the text of a small suite (see :func:`_suite_toml`)."""
    return _suite_toml
