"""vehicle.sim.rounding: the compiled 6-decimal rounding is Python's ``round(x, 6)`` bit for bit."""

from __future__ import annotations

import math
import struct

import numpy as np

from vehicle.sim.rounding import round6, round6_fast


def _bits(values) -> list[bytes]:
    return [struct.pack("<d", v) for v in values]


def _check(x: np.ndarray) -> int:
    """Assert that each value the kernel rounded is ``round``'s double (one it left is copied
    unrounded, and counted), and that :func:`round6` of each tick-sized vector is ``round``'s,
    left values included; returns how many the kernel left."""
    x = np.ascontiguousarray(x, dtype=np.float64)
    out = np.empty_like(x)
    left = round6_fast(x, out)
    xs, got = x.tolist(), out.tolist()
    want = [round(v, 6) for v in xs]
    differ = [i for i, (g, w) in enumerate(zip(_bits(got), _bits(want), strict=True)) if g != w]
    assert all(got[i].hex() == xs[i].hex() for i in differ), \
        [(xs[i].hex(), got[i].hex(), want[i].hex()) for i in differ[:5]]
    assert len(differ) <= left
    lefts = [v for v, g in zip(xs, got, strict=True) if g.hex() == v.hex()]
    assert _bits(round6(lefts)) == _bits(round(v, 6) for v in lefts)
    for j in range(0, min(len(xs), 100_000), 17):  # (the left values, below, all of them)
        chunk = xs[j:j + 17]
        assert _bits(round6(chunk)) == _bits(want[j:j + 17]), chunk
    return left


def test_random_values_across_magnitudes_are_rounds():
    rng = np.random.default_rng(20261222)
    n = 2_000_000
    mags = 10.0 ** rng.uniform(-9.0, 7.0, n)
    x = mags * rng.choice([-1.0, 1.0], n)
    left = _check(x)
    # left: within ulp(x * 1e6) (up to 2e-3 at 1e7) of a tie; about 2 |x| 1e6 2**-52 each
    expected = np.sum(2.0 * np.abs(x) * 1e6 * 2.0**-52)
    assert 0 < left < 2.0 * expected + 10


def test_values_like_the_simulators_are_rounds():
    rng = np.random.default_rng(7)
    x = np.concatenate([rng.uniform(0.0, 360.0, 200_000),  # headings
                        rng.normal(0.0, 5.0, 200_000),  # angles, rates
                        rng.uniform(-2000.0, 2000.0, 200_000)])  # positions
    assert _check(x) < 10


def test_every_tie_is_left_to_round_and_rounds_half_even():
    # x * 10**6 = k + 1/2 exactly: x = (2k + 1) / (2 * 10**6) is a double only when 5**6
    # divides 2k + 1, i.e. x = odd multiple of 5**6 / (2 * 10**6) = 1/128
    rng = np.random.default_rng(11)
    j = np.concatenate([np.arange(-4000, 4001), rng.integers(-2**37, 2**37, 50_000)])
    ties = (2.0 * j.astype(np.float64) + 1.0) / 128.0
    assert np.all(ties * 1e6 - np.floor(ties * 1e6) == 0.5)  # exact ties
    out = np.empty_like(ties)
    assert round6_fast(ties, out) == len(ties)  # each left to round
    assert _bits(out) == _bits(ties)
    _check(ties)
    k = 2.0**-7 * np.array([1.0, 3.0, 5.0, 7.0])
    assert round6(k.tolist()) == [round(v, 6) for v in k.tolist()]
    assert round6([0.0078125]) == [0.007812]  # half-even, as dtoa: 7812.5 -> 7812


def test_neighbours_of_ties_and_of_rounded_values_are_rounds():
    rng = np.random.default_rng(3)
    j = rng.integers(-10**12, 10**12, 200_000).astype(np.float64)
    half = (j + 0.5) / 1e6  # near a tie of the decimal grid
    exact = j / 1e6  # on the grid (rounded values re-rounded)
    ties = (2.0 * rng.integers(-10**6, 10**6, 20_000) + 1.0) / 128.0
    near = [half, exact, ties]
    for v in (half, exact, ties):
        up, down = v.copy(), v.copy()
        for _ in range(3):
            up = np.nextafter(up, np.inf)
            down = np.nextafter(down, -np.inf)
            near += [up, down]
    left = _check(np.concatenate(near))
    assert left < 0.6 * sum(map(len, near))  # most of them near a tie, yet most are fast


def test_zeros_tiny_huge_and_nonfinite_are_rounds():
    specials = [0.0, -0.0, 5e-324, -5e-324, 1e-300, -1e-300, 4e-7, -4e-7, 5e-7, -5e-7,
                6e-7, -6e-7, -1e-9, 1e-9, 2.0**51 / 1e6, -(2.0**51) / 1e6, 2.0**52 / 1e6,
                1e15, -1e15, 1e22, 1e300, -1e300, 1.7976931348623157e308, math.inf, -math.inf,
                math.nan, 0.1, 0.7, 2.675, 1.0000005, 280.2040949999999, 360.0 - 1e-12]
    got = round6(specials)
    want = [round(v, 6) for v in specials]
    assert [g.hex() for g in got] == [w.hex() for w in want]
    assert math.copysign(1.0, round6([-1e-9])[0]) == -1.0  # -0.0, as round gives
    _check(np.array([v for v in specials if math.isfinite(v)]))
    out = np.empty(3)
    assert round6_fast(np.array([math.nan, math.inf, 1e300]), out) == 3
