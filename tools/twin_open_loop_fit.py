"""The controlled experiment of docs/field_twin.md ("The open-loop check"): a synthetic log of
one open-loop elevator step of the twin's nonlinear model (ideal sensors, no faults, no
noise) through the pitch fit, against the twin's own linearisation.

``python tools/twin_open_loop_fit.py [--speed U] [--step DEG] [--after S] [--opts JSON]``

The twin (``caribou_field``) is put in its open-loop straight trim at U (duct centred,
tests/equivalent_linear.py), held 20 s, the elevator commanded ``--step`` degrees for 10 s
and back, through the tailcone model (0.01 s); the state is logged at 10 Hz as the bus's
NAV_* (ACTUAL_ELEVATOR the duct angle). The fit is :func:`vehicle.sysid.identify.identify` as
``auv forward-design`` calls it (seeded with the mirror of set A's yaw plane, Z_ẇ held), on
the window of the step and ``--after`` seconds of its open-loop recovery, latency 0, with
``--opts`` changing :class:`vehicle.sysid.options.Options` fields (e.g. ``'{"about_trim":
true, "use_velocity": true}'``). Prints the fitted fast pole, slow pair and zero beside
those of the twin's linearisation (``auv model linearize``) and of the build-up with the
crossflow at the step's own amplitude.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
sys.path.insert(0, str(Path(__file__).resolve().parent))


def synthetic_log(twin, U: float, step_deg: float, pre: float = 20.0, hold: float = 10.0,
                  after: float = 30.0, h: float = 0.01) -> tuple[dict, object]:
    """Signals (bus units) of the open-loop step, and the trim it started from."""
    from equivalent_linear import straight_trim

    from vehicle.model import frames as F
    from vehicle.model.dynamics import build_model
    from vehicle.model.integrate import simulate
    from vehicle.sim.actuator import Tailcone
    from vehicle.sysid.signals import Signal

    model = build_model(twin)
    trim = straight_trim(twin, U, model)
    n = round((pre + hold + after) / h)
    t = h * np.arange(n + 1)
    cmd = np.where((t >= pre) & (t < pre + hold), step_deg, 0.0)
    act = Tailcone(twin.actuator, h, rudder_zero_offset_deg=0.0, position_check=False)
    act.reset(0.0, 0.0)
    duct = np.empty(n + 1)
    duct[0] = act.elevator
    for k in range(n):
        duct[k + 1] = act.step(0.0, math.radians(cmd[k]))[1]
    inputs = np.column_stack([np.full(n, trim.thrust), np.zeros(n), duct[:-1]])
    X = simulate(trim.state, inputs, model, h, n)
    idx = np.arange(0, n + 1, round(0.1 / h))
    ts = t[idx]
    navs = [F.state_to_nav(X[i]) for i in idx]
    src = np.array(["sim"] * len(ts))
    sig = {k: Signal(ts, np.array([d[k] for d in navs]), src) for k in navs[0]}
    sig["DESIRED_ELEVATOR"] = Signal(ts, cmd[idx], src)
    sig["ACTUAL_ELEVATOR"] = Signal(ts, np.degrees(duct[idx]), src)
    sig["DESIRED_THRUST"] = Signal(ts, np.full(len(ts), trim.thrust_pct), src)
    return sig, trim


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--speed", type=float, default=1.4, help="trim speed, m/s")
    ap.add_argument("--step", type=float, default=1.0, help="elevator step, deg")
    ap.add_argument("--after", type=float, default=20.0, help="s of recovery in the window")
    ap.add_argument("--opts", default="{}", help="Options fields as a JSON object")
    a = ap.parse_args(argv)
    import twin_pitch_ablation as tpa
    from equivalent_linear import equivalent_buildup, linear_mass_of

    from vehicle.model.files import load_vehicle
    from vehicle.sysid.identify import identify
    from vehicle.sysid.options import Options

    twin, start = load_vehicle("caribou_field"), load_vehicle("caribou_extended")
    sig, trim = synthetic_log(twin, a.speed, a.step)
    kw = {"plane": "pitch", "pitch_from_yaw": True, "fix": {"Zwdot": None}, "latency_s": 0.0,
          "windows": ((20.0, 30.0 + a.after),), "input": "actual", **json.loads(a.opts)}
    ident = identify([("open-loop", sig)], start, start.linear_sets["A"], Options(**kw))
    res = ident.result
    got = tpa._roots(ident.fitted_set, start.linear_mass)
    own = tpa._roots(tpa.linearised(twin, a.speed), tpa._own_mass(twin))
    eq = equivalent_buildup(twin, trim, "pitch", math.radians(a.step))
    eqr = tpa._roots(eq.linear_set, linear_mass_of(twin))
    vs = lambda ref: "poles {:.0f} %, zero {:.0f} %".format(  # noqa: E731
        *(100 * v for v in tpa._worst(got, ref)))
    print(f"{a.step:+g}° at {a.speed:g} m/s, {a.after:g} s after: trim w {trim.state[8]:.4f} "
          f"m/s, θ {math.degrees(trim.state[4]):.2f}°; RMS {res.rms_after:.4f} deg/s (start "
          f"{ident.rms_before:.3f}), velocity {'fitted' if ident.settings.use_velocity else 'not'}"
          f" ({ident.velocity_rms_after:.4f} m/s), offset {math.degrees(res.offset):+.3f}°, Z0 "
          f"{res.force:+.1f} N")
    print(f"  fit         {tpa._fmt(got[0])}; {tpa._fmt(got[1])}  (latency "
          f"{ident.options.latency_s} s)")
    print(f"  linearised  {tpa._fmt(own[0])}; {tpa._fmt(own[1])}  (fit: {vs(own)})")
    print(f"  equivalent  {tpa._fmt(eqr[0])}; {tpa._fmt(eqr[1])}  (fit: {vs(eqr)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
