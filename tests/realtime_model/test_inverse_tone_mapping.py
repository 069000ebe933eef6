import numpy as np
import pytest

from realtime_model import envmap
from realtime_model import inverse_tone_mapping as itm
from realtime_model.tone_mapping import srgb_encode


def test_capture_quantises_and_clips():
    V = itm.capture_ldr(np.array([[0.0, 0.5, 3.0], [0.1, 0.2, 0.9]]), exposure=1.0, bits=8)
    np.testing.assert_allclose(V * 255, np.round(V * 255), atol=1e-9)
    assert V[0, 0] == 0.0 and V[0, 2] == 1.0
    assert round(255 * V[0, 1]) == 188


def test_decode_only_round_trip_is_within_half_a_code_value():
    rng = np.random.default_rng(3)
    L = rng.uniform(0.01, 1.0, size=(5000, 3))
    k = 0.7  # scene radiance L/k is exposed to L on the sensor
    back = itm.reconstruct_hdr(itm.capture_ldr(L / k, k), k, "none")
    # half a code step, through the slope of the sRGB curve: dL/L = dV * 2.4 / (V + 0.055)
    V = srgb_encode(L)
    bound = (0.5 / 255) * 2.4 / (V + 0.055) * 1.01
    assert np.all(np.abs(back * k - L) / L <= bound)


def test_iorns_rhee_gain_runs_from_base_to_boost_plus_base():
    V = np.array([[1e-9, 1e-9, 1e-9], [1.0, 1.0, 1.0], [0.5, 0.5, 0.5]])
    C = itm.expand(V, "iorns_rhee")
    lin = itm.expand(V, "none")
    gain = C[:, 0] / lin[:, 0]
    np.testing.assert_allclose(gain, [1.8, 11.8, 10 * 0.5 ** 10 + 1.8], rtol=1e-12)


def test_iorns_rhee_is_the_identity_in_the_shadows():
    L = np.full((4, 3), 0.05)
    back = itm.reconstruct_hdr(itm.capture_ldr(L, 1.0), 1.0, "iorns_rhee")
    # luma of encoded 0.05 is ~0.25: the boost term adds 10 * 0.25^10 / 1.8 ~ 5e-6
    np.testing.assert_allclose(back, L, rtol=0.02)


def test_round_trip_of_a_constant_map_is_exact_to_quantisation():
    env = envmap.Equirect.from_array(np.full((32, 64, 3), 3.0, np.float32))
    out, st = itm.ldr_round_trip(env)
    assert st.exposure == pytest.approx(0.18 / 3.0, rel=1e-5)
    assert st.clipped_fraction == 0.0
    # middle grey: encoded 0.46, its code value's error ~0.4 %, and the boost adds 0.24 %
    assert st.power_kept == pytest.approx(1.0, abs=0.01)
    np.testing.assert_allclose(np.asarray(out.channels[1]), 3.0, rtol=0.01)


def test_a_sunny_capture_clips_and_the_boost_recovers_part_of_it(equirect):
    env = equirect("courtyard")
    _, plain = itm.ldr_round_trip(env, operator="none")
    _, boosted = itm.ldr_round_trip(env, operator="iorns_rhee")
    assert plain.clipped_fraction > 0.05  # the sky and the sun are above the sensor's white
    assert plain.power_kept < 0.5  # ... and that is most of the map's power
    assert plain.power_kept < boosted.power_kept
    # one stop less exposure clips less
    _, darker = itm.ldr_round_trip(env, exposure_ev=-1.0, operator="none")
    assert darker.clipped_fraction < plain.clipped_fraction and darker.power_kept > plain.power_kept


def test_unknown_operator_is_refused():
    with pytest.raises(ValueError, match="allowed: iorns_rhee, none"):
        itm.expand(np.zeros((1, 3)), "banterle")


def test_more_bits_lower_the_round_trip_error():
    """ldr.bits: below the sensor's white only quantisation is lost, and it halves per bit."""
    rng = np.random.default_rng(11)
    L = rng.uniform(0.05, 0.9, size=(20000, 3))
    errs = [np.sqrt(np.mean((itm.reconstruct_hdr(itm.capture_ldr(L, 1.0, b), 1.0, "none") / L - 1) ** 2))
            for b in (4, 8, 12)]
    assert errs[0] > errs[1] > errs[2] > 0
    assert 8 < errs[1] / errs[2] < 32 and 8 < errs[0] / errs[1] < 32  # ~2^4 per 4 bits
