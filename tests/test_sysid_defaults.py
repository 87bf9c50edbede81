"""Identification with no options (issue 16) on synthetic step missions: hidden perturbed truths,
steps found from the signals alone, the linear range, rates from angles, and the verdict.

The "hidden truths" are T9.3 sets with every coefficient moved by ±20–30 % (seeded), flown
through :func:`vehicle.sysid.synth.simulate_mission` with the missions' gains A1, their noise
(0.1 deg/s, 0.1°, 5 mm/s) and the field's −6° rudder zero offset; the fit starts from set A and
is told nothing. tests/test_sysid_perturbed.py does the same through the launcher's apps.

A truth can be ill-posed for any record of this kind: two poles, or a pole and a zero, within
~10 % of each other (a fifth of such draws). A near-double pole moves as the square root of
the coefficients' errors and a near-cancelled pole is barely in the response, so no fit pins
them to 5 %; the 5 % tests use truths whose roots lie at least 20 % apart (:func:`_separation`,
a property of the truth alone), and an ill-posed one is checked against the tool's own
uncertainty and its warning instead.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from truths import perturbed

from vehicle.linear.plane import plane_tf
from vehicle.model.files import load_vehicle
from vehicle.sysid.differentiate import derivative, rate_kernel, with_derived_rates
from vehicle.sysid.extent import LinearRange, linear_until
from vehicle.sysid.identify import identify
from vehicle.sysid.options import Options, offset_choice
from vehicle.sysid.signals import Signal
from vehicle.sysid.steps import from_signals
from vehicle.sysid.synth import ELEVATOR_STEPS, RUDDER_STEPS, simulate_mission
from vehicle.sysid.verdict import judge
from vehicle.sysid.windows import find_windows

VEH = load_vehicle("caribou_extended")
START = VEH.linear_sets["A"]


def _fly(truth, plane, seed, **kw):
    steps = RUDDER_STEPS if plane == "yaw" else ELEVATOR_STEPS
    return simulate_mission(VEH, truth, steps, rng=np.random.default_rng(seed), gains="A1",
                            angle_noise_deg=0.1, depth_m=8.0, **kw)


def _errors(truth, plane, tf):
    """Relative errors of the fitted poles (the free integrator aside) and zeros."""
    true = plane_tf(truth, VEH.linear_mass, plane)
    out = []
    for t, g in ((true.poles(), tf.poles()), (true.zeros(), tf.zeros())):
        t, g = t[np.abs(t) > 1e-9], g[np.abs(g) > 1e-9]
        assert t.size == g.size
        out.append(np.array([np.min(np.abs(g - z)) / abs(z) for z in t]))
    return out


def _strip(sig, names=(), sources=False):
    """``sig`` without the markers, the loop flags and ``names`` (and the sources)."""
    out = {k: v for k, v in sig.items() if k not in names and not k.endswith("_CONTROL")
           and k != "SYSID_STEP"}
    if sources:
        out = {k: Signal(v.times, v.values) for k, v in out.items()}
    return out


def _separation(truth) -> float:
    """Smallest distance between two roots (poles but the integrator, zeros; a complex pair
    apart) of either plane's transfer function, relative to the larger."""
    worst = np.inf
    for plane in ("yaw", "pitch"):
        tf = plane_tf(truth, VEH.linear_mass, plane)
        pts = [z for z in tf.poles() if abs(z) > 1e-9] + list(tf.zeros())
        for i, a in enumerate(pts):
            for b in pts[i + 1:]:
                if abs(a.imag) > 1e-9 and abs(a - np.conj(b)) < 1e-9:
                    continue
                worst = min(worst, abs(a - b) / max(abs(a), abs(b)))
    return float(worst)


#: Hidden truths of the 5 % tests: base set and seed (the first seeds of each base whose roots
#: lie 20 % apart are 1, 3, 6 for A and 1, 3, 6 for C1_3).
TRUTHS = (("A", 3), ("C1_3", 1))


@pytest.fixture(scope="module")
def flights():
    """Two hidden truths (A and C1_3 moved ±20–30 %), each plane flown once."""
    out = {}
    for base, seed in TRUTHS:
        truth = perturbed(VEH.linear_sets[base], np.random.default_rng(seed))
        assert _separation(truth) > 0.2
        for plane in ("yaw", "pitch"):
            out[base, plane] = (truth, _fly(truth, plane, seed + 100))
    return out


@pytest.mark.parametrize("base", ["A", "C1_3"])
@pytest.mark.parametrize("plane", ["yaw", "pitch"])
def test_no_options_find_a_hidden_truth_within_5_percent(flights, base, plane):
    truth, sig = flights[base, plane]
    ident = identify([("x", sig)], VEH, START, Options(plane=plane))
    poles, zeros = _errors(truth, plane, ident.summary_fitted.tf)
    print(f"\n{base}±30% {plane}: poles {np.round(100 * poles, 2)} %, zeros "
          f"{np.round(100 * zeros, 2)} %; RMS {ident.rms_before:.3f} -> "
          f"{ident.result.rms_after:.4f} deg/s; offset {np.degrees(ident.result.offset):.2f}°, "
          f"Z0 {ident.result.force:+.2f} N")
    assert np.all(poles < 0.05) and np.all(zeros < 0.05)
    assert ident.result.rms_after <= 0.5 * ident.rms_before
    assert ident.verdict.ok, ident.verdict.problems
    # the zero offset was estimated, not handed over: the field's −6° (no elevator bias)
    assert "offset" in ident.free
    # and, on the pitch plane, the constant heave force: this truth is neutral
    assert ("Z0" in ident.free) == (plane == "pitch")
    assert abs(ident.result.force) < 1.0  # N
    assert np.degrees(ident.result.offset) == pytest.approx(-6.0 if plane == "yaw" else 0.0,
                                                            abs=0.2)
    assert any("zero offset estimated" in d for d in ident.defaults)
    # the recovery is used: every window goes on past its step, unless the record leaves the
    # linear range (the 15° elevator step takes the vehicle to the surface from 8 m)
    for w in ident.windows:
        assert (w.t_end is not None and w.t_end > w.t1 + 3.0) or "surface" in w.note, w


def test_an_ill_posed_truth_is_within_the_tools_own_uncertainty():
    truth = perturbed(VEH.linear_sets["A"], np.random.default_rng(7))
    assert _separation(truth) < 0.1  # the yaw zero within 5 % of the fast pole
    ident = identify([("x", _fly(truth, "yaw", 107))], VEH, START, Options())
    tf = ident.summary_fitted.tf
    true = plane_tf(truth, VEH.linear_mass, "yaw")
    se = ident.tf_poles_zeros_stderr
    n = len(tf.poles())
    for got, want, sr, si in ((tf.poles(), true.poles(), se["real"][:n], se["imag"][:n]),
                              (tf.zeros(), true.zeros(), se["real"][n:], se["imag"][n:])):
        for z, s_r, s_i in zip(got, sr, si, strict=True):
            w = want[np.argmin(np.abs(want - z))]
            assert abs(z - w) <= 3.0 * np.hypot(s_r, s_i) + 1e-9, (z, w, s_r)
    assert any("pin the poles and zeros only to" in w for w in ident.warnings)


def test_steps_from_the_signals_alone_give_the_same_fit(flights):
    truth, sig = flights["A", "yaw"]
    ref = identify([("x", sig)], VEH, START, Options())  # markers, loop flags and sources
    # no markers, no loop flags, no command sources
    bare = _strip(sig, sources=True)
    ws = find_windows(bare, "yaw", None, "x", None)
    assert [w.origin for w in ws] == ["signal"] * 4
    for a, b in zip(ws, ref.windows, strict=True):
        assert a.t0 == pytest.approx(b.t0, abs=1e-9) and a.end == pytest.approx(b.end, abs=0.15)
        assert a.deflection_deg == b.deflection_deg
    got = identify([("x", bare)], VEH, START, Options())
    for p, q in zip(_errors(truth, "yaw", got.summary_fitted.tf),
                    _errors(truth, "yaw", ref.summary_fitted.tf), strict=True):
        np.testing.assert_allclose(p, q, atol=0.01)
    np.testing.assert_allclose(got.summary_fitted.tf.poles(), ref.summary_fitted.tf.poles(),
                               rtol=0.01)


def test_the_measured_deflection_alone_finds_the_steps(flights):
    _, sig = flights["C1_3", "pitch"]
    bare = _strip(sig, ("DESIRED_ELEVATOR",), sources=True)
    steps = from_signals(bare, "pitch")
    starts = [40.0 + 50.0 * k for k in range(4)]  # settle 40 s, 10 s steps, 40 s holds
    assert len(steps) == 4
    # the fin reaches the held angle after the actuator's lag: the step is dated back to
    # where it set off (no later than the 0.3 s delay and a little ramp)
    for s, t0 in zip(steps, starts, strict=True):
        assert t0 <= s["start"] <= t0 + 1.5
    np.testing.assert_allclose([s["deflection_deg"] for s in steps], [3, 5, 10, 15], atol=0.05)


def _cmd(t, v):
    return Signal(np.asarray(t, dtype=float), np.asarray(v, dtype=float))


def test_the_signal_rule_skips_a_pinned_recovery_and_an_all_stop():
    t = np.round(np.arange(0.0, 60.0, 0.1), 3)
    rng = np.random.default_rng(4)
    loop = 2.0 + 0.5 * rng.normal(size=t.size)  # a working loop: every post differs
    rud = np.where((t >= 10) & (t < 20), -10.0, loop)
    rud = np.where((t >= 20) & (t < 26), 15.0, rud)  # the controller pinned after the step
    elev = np.where(t >= 45, 0.0, 0.3 * rng.normal(size=t.size))
    rud = np.where(t >= 45, 0.0, rud)  # all-stop: both planes held at 0
    steps = from_signals({"DESIRED_RUDDER": _cmd(t, rud), "DESIRED_ELEVATOR": _cmd(t, elev)},
                         "yaw")
    assert [(s["start"], s["end"], s["deflection_deg"]) for s in steps] == [(10.0, 20.0, -10.0)]


def test_the_linear_range_and_why_it_ends():
    t = np.round(np.arange(0.0, 100.0, 0.1), 3)
    flat = {"NAV_U": _cmd(t, np.full(t.size, 1.5)), "NAV_DEPTH": _cmd(t, np.full(t.size, 4.0)),
            "NAV_ROLL": _cmd(t, np.zeros(t.size)), "DESIRED_RUDDER": _cmd(t, np.zeros(t.size))}
    assert linear_until(flat, "yaw", 10.0, 10.0, 90.0) == (90.0, "")
    cases = {
        "NAV_U": (np.where(t > 40, 1.3, 1.5), 40.1, "% off the step's 1.50 (limit 10 %)"),
        "NAV_DEPTH": (np.where(t > 50, 0.4, 4.0), 50.1, "depth 0.40 m (surface"),
        "NAV_ROLL": (np.where(t > 60, -7.0, 0.0), 60.1, "roll -7.0°"),
        "DESIRED_RUDDER": (np.where(t > 30, 15.0, 0.0), 40.1, "fin at its 15° limit for more"),
    }
    for name, (values, when, why) in cases.items():
        sig = {**flat, name: _cmd(t, values)}
        stop, reason = linear_until(sig, "yaw", 10.0, 10.0, 90.0)
        assert stop == pytest.approx(when, abs=0.6) and why in reason, (name, stop, reason)
    # inside a held step the fin's hold is not a saturation
    sig = {**flat, "DESIRED_RUDDER": _cmd(t, np.full(t.size, 15.0))}
    assert linear_until(sig, "yaw", 10.0, 10.0, 90.0, saturation=False) == (90.0, "")
    # looser limits
    sig = {**flat, "NAV_U": _cmd(t, np.where(t > 40, 1.3, 1.5))}
    assert linear_until(sig, "yaw", 10.0, 10.0, 90.0, LinearRange(speed_fraction=0.2))[1] == ""


def test_rates_from_angles_unwrap_and_carry_no_delay():
    t = np.round(np.arange(0.0, 40.0, 0.1), 3)
    psi = (350.0 + 2.0 * t + 3.0 * np.sin(0.5 * t)) % 360.0  # crosses north eight times
    rate = 2.0 + 1.5 * np.cos(0.5 * t)
    sig, made = with_derived_rates({"NAV_HEADING": _cmd(t, psi)})
    d = made["yaw"]
    assert d.rate_var == "NAV_YAW_RATE" and d.half_width == 3
    inner = slice(5, -5)
    # the derivative is the kernel's smoothing of the true rate: no lag, no wrap jumps
    smooth = np.convolve(rate, d.kernel[::-1], mode="same")
    got = sig["NAV_YAW_RATE"].values[inner]
    np.testing.assert_allclose(got, smooth[inner], atol=1e-3)  # the trapezoids' h² r''
    assert np.max(np.abs(got - smooth[inner])) < 0.2 * np.max(np.abs(got - rate[inner]))
    np.testing.assert_allclose(rate_kernel(1), [0.25, 0.5, 0.25])
    assert rate_kernel(4).sum() == pytest.approx(1.0)
    # the noise it reports is the noise it makes
    rng = np.random.default_rng(9)
    noisy = (psi + 0.1 * rng.normal(size=t.size)) % 360.0
    sig, made = with_derived_rates({"NAV_HEADING": _cmd(t, noisy)})
    err = sig["NAV_YAW_RATE"].values[inner] - smooth[inner]
    assert np.std(err) == pytest.approx(made["yaw"].noise, rel=0.15)
    assert np.std(err) == pytest.approx(0.1 * np.sqrt(2 * 14) / (0.1 * 28), rel=0.15)
    # a log that has the rate keeps it
    _, made = with_derived_rates({"NAV_HEADING": _cmd(t, psi), "NAV_YAW_RATE": _cmd(t, rate)})
    assert made == {}
    with pytest.raises(ValueError, match="two samples"):
        derivative(np.array([1.0]), np.array([1.0]))


def test_heading_alone_gives_the_yaw_poles_within_10_percent(flights):
    truth, sig = flights["A", "yaw"]
    bare = {k: v for k, v in sig.items() if k not in ("NAV_YAW_RATE", "NAV_V")}
    ident = identify([("x", bare)], VEH, START, Options())
    poles, zeros = _errors(truth, "yaw", ident.summary_fitted.tf)
    print(f"\nyaw from NAV_HEADING only: poles {np.round(100 * poles, 2)} %, zeros "
          f"{np.round(100 * zeros, 2)} %")
    assert np.all(poles < 0.10)
    assert "NAV_YAW_RATE differentiated from NAV_HEADING" in " ".join(ident.defaults)
    assert ident.settings.rate_sigma == pytest.approx(ident.derivations["yaw"]["x"].noise)


def test_a_measured_offset_in_the_vehicle_file_is_held():
    o = Options()
    assert offset_choice(o, VEH)[0]  # not marked: estimated
    act = dataclasses.replace(VEH.actuator, rudder_zero_offset_deg=-6.0,
                              rudder_zero_offset_measured=True)
    marked = dataclasses.replace(VEH, actuator=act)
    estimate, start, why = offset_choice(o, marked)
    assert not estimate and start == pytest.approx(np.radians(-6.0)) and "measured" in why
    assert offset_choice(Options(estimate_offset=True), marked)[0]  # the option overrides
    assert offset_choice(Options(offset_deg=-4.0), VEH) == (False, np.radians(-4.0), "")
    assert offset_choice(Options(plane="pitch"), marked)[0]  # no elevator key: estimated


def test_the_verdict_names_what_is_wrong():
    p = {k: getattr(START.yaw, k) for k in ("Yv", "Nv", "Yr", "Nr", "Ydr", "Ndr", "Yvdot",
                                             "Izz", "Nrdot")}
    poles, se = np.array([-1.2, -0.2, 0.0]), np.array([0.02, 0.01, 0.0])
    ok = judge("yaw", p, VEH.linear_mass, poles, se, 40.0)
    assert ok.ok and ok.worst_pole_stderr == pytest.approx(0.05)
    assert "yaw fit trusted" in ok.line("yaw")
    bad = judge("yaw", {**p, "Izz": -234.0}, VEH.linear_mass, poles, se, 40.0)
    assert not bad.ok and "negative inertia: Izz = -234" in bad.line("yaw")
    assert "NOT TRUSTED (exit 3)" in bad.line("yaw")
    loose = judge("yaw", p, VEH.linear_mass, poles, np.array([0.4, 0.01, 0.0]), 40.0)
    assert not loose.ok and "only to ±33 %" in loose.problems[0]
    # an unstable pole: accepted only when the data show it
    shown = judge("yaw", p, VEH.linear_mass, np.array([0.2, -0.2]), np.array([0.01, 0.01]),
                  40.0)
    assert shown.ok
    unseen = judge("yaw", p, VEH.linear_mass, np.array([0.01, -0.2]),
                   np.array([0.002, 0.01]), 40.0)
    assert not unseen.ok and "unstable pole +0.01" in unseen.problems[0]
    edge = judge("yaw", p, VEH.linear_mass, poles, se, 40.0, at_bounds=["Izz 23.4 kg·m²"])
    assert not edge.ok and "mass terms driven to the fit's floor" in edge.problems[0]


def test_a_mass_term_at_its_floor_fails_other_bounds_are_warned_of(flights):
    from vehicle.sysid.verdict import at_bounds

    _, sig = flights["A", "yaw"]
    ident = identify([("x", sig)], VEH, START, Options(free=("Izz",)))
    prob, x = ident.problem, ident.result.x.copy()
    assert at_bounds(prob, x, ident.result.params) == ([], [])
    lo, hi = prob.bounds
    x[prob.physical.index("Izz")] = lo[prob.physical.index("Izz")]
    x[prob.physical.index("Yv")] = hi[prob.physical.index("Yv")]
    floor, other = at_bounds(prob, x, prob.params(x)[0])
    assert floor == [f"Izz {0.05 * ident.base['Izz']:.4g}"]
    assert other == ["Yv -5700"]  # 10× set A's −570


def test_a_rate_differenced_from_the_angle_is_made_again_from_the_angle():
    # the 2003 MOOS sensors (vehicle.sim.sensors, caribou_field's): the posted yaw and pitch
    # rates are backward differences of the posted 10 Hz heading and pitch (§12)
    from vehicle.model.params import Sensors
    from vehicle.sim.sensors import NavSensors
    from vehicle.sysid.differentiate import is_backward_difference

    nav = NavSensors(Sensors(rates="differenced", sample_hz=10.0, delay=0.2))
    rng = np.random.default_rng(4)
    t = np.round(np.arange(0.0, 60.0, 0.1), 3)
    psi = (355.0 + 1.5 * t + 4.0 * np.sin(0.4 * t)) % 360.0  # crosses north
    theta = 3.0 * np.sin(0.3 * t)
    posted = [nav.publish(float(tk), {"NAV_HEADING": float((h + 0.1 * rng.normal()) % 360.0),
                                      "NAV_PITCH": float(p + 0.1 * rng.normal()),
                                      "NAV_YAW_RATE": 0.0, "NAV_PITCH_RATE": 0.0})
              for tk, h, p in zip(t, psi, theta, strict=True)]
    sig = {k: _cmd(t, np.round([p[k] for p in posted], 4))
           for k in ("NAV_HEADING", "NAV_PITCH", "NAV_YAW_RATE", "NAV_PITCH_RATE")}
    assert is_backward_difference(sig["NAV_YAW_RATE"], sig["NAV_HEADING"], "yaw")
    assert is_backward_difference(sig["NAV_PITCH_RATE"], sig["NAV_PITCH"], "pitch")
    out, made = with_derived_rates(sig)
    assert set(made) == {"yaw", "pitch"} and made["yaw"].replaced
    assert "is the backward difference of NAV_HEADING" in made["yaw"].describe()
    # the centred slope has a seventh of the differenced rate's noise (0.1° of angle noise:
    # √2 / 0.1 s = 1.41 deg/s against 0.1 √(2·14) / 2.8 = 0.19 deg/s)
    true = 1.5 + 1.6 * np.cos(0.4 * (t - 0.2))  # the posted values are 0.2 s old
    inner = slice(10, -10)
    for rates, want in ((sig, 1.41), (out, 0.19)):
        err = rates["NAV_YAW_RATE"].values.astype(float)[inner] - true[inner]
        assert np.std(err) == pytest.approx(want, rel=0.2), want
    # a measured rate (its own noise) is kept
    measured = _cmd(t, 1.5 + 1.6 * np.cos(0.4 * t) + 0.1 * rng.normal(size=t.size))
    assert not is_backward_difference(measured, sig["NAV_HEADING"], "yaw")
    assert with_derived_rates({**sig, "NAV_YAW_RATE": measured})[1].keys() == {"pitch"}
