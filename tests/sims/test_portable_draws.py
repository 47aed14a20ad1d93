"""The portable draw source (course.sims.prng) and the browser readouts drawn from it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from course.numerics import propagation as pr
from course.sims import overconfidence as meter
from course.sims import propagation_bench as pb
from course.sims.prng import Xoshiro128, fmix32, seed_state

# xoshiro128** reference data (from the C reference implementation, as published with
# an independent 6502 port): a state, the next four outputs, and the state after them.
STATE = [0x964D4A0C, 0xD40AB895, 0xAD7FDECB, 0x3006F0F0]
OUTPUTS = [0xF1391922, 0x6FE53806, 0xA5BE2840, 0xF510EE70]
STATES = [[0x72410269, 0xEF382C52, 0x2E43BEC7, 0x62432F20],
          [0xFF3A011B, 0xB33A90FC, 0x2C5A18AE, 0xD81B946B],
          [0x941B058C, 0x605A8949, 0xA641E1B5, 0x0824BB59],
          [0xFC65379C, 0x52006D70, 0x87487639, 0xF1908343]]


def test_xoshiro128_starstar_matches_the_reference_vectors():
    g = Xoshiro128(state=STATE)
    for want_out, want_state in zip(OUTPUTS, STATES, strict=True):
        assert g.next_u32() == want_out
        assert g.s == want_state


def test_seeding_is_fmix32_of_golden_steps_and_never_all_zero():
    assert seed_state(0) == [fmix32(0x9E3779B9 * k & 0xFFFFFFFF) for k in range(1, 5)]
    assert all(any(seed_state(s)) for s in (0, 1, 2**32 - 1))
    with pytest.raises(ValueError):
        seed_state(2**32)
    with pytest.raises(ValueError):
        Xoshiro128(state=[0, 0, 0, 0])


def test_fmix32_is_a_bijection_on_a_sample():
    xs = range(0, 2**32, 2**32 // 4099)
    assert len({fmix32(x) for x in xs}) == len(xs)


def test_uniforms_and_normals_have_the_right_moments():
    g = Xoshiro128(11)
    u = np.array([g.uniform() for _ in range(40_000)])
    assert u.min() >= 0.0 and u.max() < 1.0
    assert abs(u.mean() - 0.5) < 4 * math.sqrt(1 / 12 / u.size)
    z = g.standard_normal(100_000)
    n = z.size
    assert abs(z.mean()) < 4 / math.sqrt(n)
    assert abs(z.var() - 1) < 4 * math.sqrt(2 / n)
    assert abs(np.mean(z ** 4) - 3) < 4 * math.sqrt(96 / n)        # Var(z^4) = 105 - 9
    assert abs(np.corrcoef(z[1:], z[:-1])[0, 1]) < 4 / math.sqrt(n)


def test_standard_normal_takes_numpy_shapes():
    g = Xoshiro128(3)
    assert isinstance(g.standard_normal(), float)
    assert g.standard_normal(4).shape == (4,) and g.standard_normal((2, 3)).shape == (2, 3)


def test_the_browser_meter_is_honest_at_the_honest_setting_over_many_draws():
    """Over 400 portable draws at Q ratio 1: mean NIS ~ 1 and about 5 % of windows convict."""
    runs = [meter.readouts({"seed": s}) for s in range(400)]
    nis = np.array([r["mean_nis"] for r in runs])
    assert abs(nis.mean() - 1.0) < 3 * nis.std(ddof=1) / math.sqrt(nis.size)
    convict = np.mean([r["nis_state"] != "inside" for r in runs])
    assert abs(convict - 0.05) < 3 * math.sqrt(0.05 * 0.95 / 400) + 0.01   # WH band ~ 95 %


def test_the_chapters_numpy_draws_are_unchanged():
    """The portable source is an addition: run() without rng still draws from NumPy."""
    a = meter.run(0.06, 0.0, 50, 0)
    b = meter.run(0.06, 0.0, 50, 0, rng=np.random.default_rng(0))
    assert a.mean_nis == b.mean_nis
    c = pb.run(sigma_bearing_deg=10.0, seed=3)
    cloud = pr.push_through(10.0, math.radians(30.0), 0.10, math.radians(10.0), 900, 3)
    assert c["cloud"] == cloud.tolist()
