"""Benchmark: how long a four-window identification takes (target < 5 s, goal < 1 s).

``auv sysid --bench``. A rudder_steps-like synthetic mission (T9.3 C1_3 truth, −6° rudder
offset, 0.1 deg/s rate noise, four 10 s steps sampled at 10 Hz) is identified from set A;
printed: one residual evaluation, one Jacobian, the fit (least squares and Nelder–Mead), and the
whole :func:`vehicle.sysid.identify.identify` (windows, initial acceleration, fit, standard
errors, sensitivity) with the thesis's 10 s windows, also with 30 s of the closed-loop recovery
after each step and the latency fitted, and with no options at all (the tool's defaults). The
mission itself is simulated once, outside the timings.
"""

from __future__ import annotations

import numpy as np

from apps.bench.sim import best_of

__all__ = ["run_bench"]


def run_bench(say=print, repeat: int = 3) -> dict:
    """Run the benchmark; ``say(text)`` receives the lines. Returns the figures (s)."""
    from vehicle.model.files import load_vehicle
    from vehicle.sysid import data as D
    from vehicle.sysid import model as pm
    from vehicle.sysid.fit import fit
    from vehicle.sysid.identify import identify
    from vehicle.sysid.options import DEFAULT_FREE, Options
    from vehicle.sysid.problem import FitSettings, Problem
    from vehicle.sysid.synth import RUDDER_STEPS, simulate_mission
    from vehicle.sysid.windows import find_windows, screen_windows

    veh = load_vehicle("caribou_extended")
    truth, start = veh.linear_sets["C1_3"], veh.linear_sets["A"]
    sig = simulate_mission(veh, truth, RUDDER_STEPS, rng=np.random.default_rng(0))
    wins = screen_windows(sig, find_windows(sig, "yaw"))
    h = D.common_period([sig] * len(wins), wins)
    data = [D.prepare_window(sig, w, veh.actuator, h) for w in wins]
    st = D.stack(data, h)
    base = {k: getattr(start.yaw, k) for k in pm.PLANE_PARAMS["yaw"]}
    prob = Problem("yaw", st, base, DEFAULT_FREE["yaw"], truth.U, veh.linear_mass,
                   FitSettings(offset=np.radians(-6.0), prior_weight=0.03), tie_alpha=-0.51)
    x = np.zeros(len(prob.free))
    out = {
        "windows": len(wins), "samples": int(st.mask.sum()),
        "residual_s": best_of(lambda: prob.vector(x), 20),
        "jacobian_s": best_of(lambda: prob.jacobian(x), 20),
        "prepare_s": best_of(lambda: [D.prepare_window(sig, w, veh.actuator, h) for w in wins],
                           repeat),
    }
    res = {}

    def do_fit(method):
        res[method] = fit(prob, method)

    out["fit_lsq_s"] = best_of(lambda: do_fit("lsq"), repeat)
    out["fit_nelder_mead_s"] = best_of(lambda: do_fit("nelder-mead"), 1)
    thesis = dict(plane="yaw", offset_deg=-6.0, window_s=10.0, after_s=0.0, input="model",
                  use_velocity=False)
    opts = Options(**thesis)
    out["identify_s"] = best_of(lambda: identify([("synthetic", sig)], veh, start, opts), repeat)
    rec = Options(**{**thesis, "after_s": 30.0, "estimate_delay": True})
    keep = {}

    def whole_recovery():
        keep["ident"] = identify([("synthetic", sig)], veh, start, rec)

    out["identify_recovery_s"] = best_of(whole_recovery, repeat)
    out["recovery_samples"] = int(keep["ident"].problem.data.mask.sum())

    def defaults():
        keep["defaults"] = identify([("synthetic", sig)], veh, start, Options(plane="yaw"))

    out["identify_defaults_s"] = best_of(defaults, repeat)
    out["defaults_samples"] = int(keep["defaults"].problem.data.mask.sum())
    say(f"sysid benchmark: {out['windows']} yaw windows, {out['samples']} samples at "
        f"{1 / h:.0f} Hz, {len(prob.free)} free parameters")
    say(f"  one residual vector        {1e3 * out['residual_s']:8.3f} ms")
    say(f"  one Jacobian (batched FD)  {1e3 * out['jacobian_s']:8.3f} ms")
    say(f"  prepare windows (actuator) {1e3 * out['prepare_s']:8.1f} ms")
    r = res["lsq"]
    say(f"  fit, lsq                   {out['fit_lsq_s']:8.3f} s  ({r.nfev} evaluations, "
        f"RMS {r.rms_before:.3f} -> {r.rms_after:.4f} deg/s)")
    r = res["nelder-mead"]
    say(f"  fit, Nelder-Mead           {out['fit_nelder_mead_s']:8.3f} s  ({r.nfev} evaluations,"
        f" RMS {r.rms_before:.3f} -> {r.rms_after:.4f} deg/s)")
    say(f"  whole identification       {out['identify_s']:8.3f} s  (windows, initial "
        "acceleration, lsq fit, standard errors, sensitivity)")
    say(f"  same, 30 s recovery, delay {out['identify_recovery_s']:8.3f} s  "
        f"({out['recovery_samples']} samples, --after-s 30 --estimate-delay)")
    say(f"  no options (the defaults)  {out['identify_defaults_s']:8.3f} s  "
        f"({out['defaults_samples']} samples: offset fitted, recovery in the linear range, "
        "logged duct angle, DVL velocity)")
    return out

