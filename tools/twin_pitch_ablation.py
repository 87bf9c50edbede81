"""The forward design's pitch fit on one ``elevator_steps`` log, against the truth's own
linearisation and T9.3's day-2 sets (the ablation table of docs/field_twin.md).

``python tools/twin_pitch_ablation.py LOG [--yaw-fit FIT_YAW_JSON] [--opts JSON] [--label S]``
``python tools/twin_pitch_ablation.py --fly DIR [-D KEY=VALUE …]``

``--fly`` flies ``elevator_steps`` on ``caribou_field`` as ``auv forward-design --truth
caribou_field`` does (start model ``caribou_extended``, gains A1, seed 1), with the extra
``-D`` overrides (e.g. ``apps.sim.sensors=ideal``), and prints the log's path.

Without ``--fly`` it fits the pitch plane of LOG as :func:`apps.commands.forward_design.fit.
identify_planes` does (seeded with the mirror of a yaw fit: ``--yaw-fit`` takes the
``fit_yaw.json`` of a forward-design report folder, else set A's yaw plane; Z_ẇ held, the
latency scanned), with ``--opts`` changing :class:`vehicle.sysid.options.Options` fields (a
JSON object, e.g. ``'{"latency_s": 0.2}'`` or ``'{"windows": [[60.2, 80.2]]}'``), and prints
the fitted fast pole, slow pair and zero beside those of ``auv model linearize`` of the twin
at the fitted speed, and the worst relative error against C1_0 … C2_0 (the fitted set carried
with T9.3's speed law, as ``tests/test_forward_design_twin.py`` does).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

C_SETS = ("C1_0", "C1_3", "C1_5", "C2_0")  # T9.3's day-2 sets


def _roots(lin, mass):
    tf = _plane_tf(lin, mass, "pitch")
    p, z = tf.poles(), tf.zeros()
    return np.sort_complex(p[np.abs(p) > 1e-9]), np.sort_complex(z[np.abs(z) > 1e-9])


def _plane_tf(lin, mass, plane):
    from vehicle.linear.plane import plane_tf

    return plane_tf(lin, mass, plane)


def _worst(got, want) -> tuple[float, float]:
    """Largest relative error of the poles, and of the zeros."""
    return tuple(max(abs(a - b) / abs(b) for a, b in zip(g, w, strict=True))
                 for g, w in zip(got, want, strict=True))


def _own_mass(veh):
    from vehicle.model.params import LinearMass

    c = veh.coefficients
    return LinearMass(m=veh.mass.m, xcm=veh.mass.x_cm, Yrdot=c.Yrdot, Nvdot=c.Nvdot,
                      Zqdot=c.Zqdot, Mwdot=c.Mwdot, g=veh.water.g)


def linearised(veh, U: float):
    """``auv model linearize --vehicle veh --speed U`` as a linear set (trim thrust)."""
    from vehicle.linear import buildup as lb

    T, pct = lb.trim_thrust(veh, U)
    b = lb.analytic_buildup(lb.inputs_from_vehicle(veh), U, T)
    return lb.linear_set_from_buildup(b, veh, pct)


def compare(fitted, start, twin) -> dict:
    """The fitted pitch plane against the twin's linearisation at its speed and the C sets."""
    from vehicle.sysid import speeds as sp

    got = _roots(fitted, start.linear_mass)
    own = _roots(linearised(twin, fitted.U), _own_mass(twin))
    out = {"U": fitted.U, "poles": got[0], "zeros": got[1], "twin_poles": own[0],
           "twin_zeros": own[1], "vs_twin": _worst(got, own), "vs_C": {}}
    for name in C_SETS:
        want = twin.linear_sets[name]
        carried = sp.carry(fitted, start, want.U, "thesis", want.thrust_pct)
        out["vs_C"][name] = max(_worst(_roots(carried, start.linear_mass),
                                       _roots(want, twin.linear_mass)))
    return out


def _fmt(roots) -> str:
    return " ".join(f"{x.real:.3f}{x.imag:+.3f}j" if abs(x.imag) > 1e-9 else f"{x.real:.3f}"
                    for x in roots)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("log", nargs="?", help="elevator_steps .alog to fit")
    ap.add_argument("--fly", metavar="DIR", help="fly elevator_steps on the twin into DIR")
    ap.add_argument("-D", dest="defines", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--yaw-fit", help="fit_yaw.json of a forward-design report (the seed)")
    ap.add_argument("--opts", default="{}", help="Options fields as a JSON object")
    ap.add_argument("--label", default="")
    a = ap.parse_args(argv)
    from apps.commands.forward_design.missions import fly, load, signals
    from vehicle.model.files import load_vehicle

    start, twin = load_vehicle("caribou_extended"), load_vehicle("caribou_field")
    if a.fly:
        over = [f"vehicle={start.path}", "seed=1", f"apps.sim.vehicle={twin.path}",
                "gains=A1", *a.defines]
        print(fly("elevator_steps", over, Path(a.fly), lambda _: None))
        return 0
    if not a.log:
        ap.error("give LOG or --fly DIR")
    from vehicle.sysid.identify import identify
    from vehicle.sysid.options import Options

    seed = start.linear_sets["A"]
    if a.yaw_fit:
        ps = json.loads(Path(a.yaw_fit).read_text())["pipeline_set"]
        seed = dataclasses.replace(seed, U=ps["U"],
                                   yaw=dataclasses.replace(seed.yaw, **ps["params"]))
    kw = {"plane": "pitch", "window_s": None, "pitch_from_yaw": True, "fix": {"Zwdot": None},
          "latency_s": None, **json.loads(a.opts)}
    if "windows" in kw:
        kw["windows"] = tuple(tuple(w) for w in kw["windows"])
    ident = identify([("elevator_steps", signals(load(Path(a.log))))], start, seed,
                     Options(**kw))
    c = compare(ident.fitted_set, start, twin)
    res = ident.result
    print(f"{a.label or a.log}: latency {ident.options.latency_s} s, windows "
          f"{[(round(w.t0, 1), round(w.end, 1)) for w in ident.windows if w.accepted]}, RMS "
          f"{res.rms_after:.3f} deg/s (noise {ident.settings.rate_sigma:.3f}), trusted "
          f"{ident.verdict.ok if ident.verdict else None}; offset "
          f"{np.degrees(res.offset):+.3f}°, Z0 {res.force:+.1f} N")
    print(f"  U {c['U']:.2f} m/s: poles {_fmt(c['poles'])}; zero {_fmt(c['zeros'])} | twin "
          f"linearised {_fmt(c['twin_poles'])}; {_fmt(c['twin_zeros'])} | vs twin: poles "
          f"{100 * c['vs_twin'][0]:.0f} %, zero {100 * c['vs_twin'][1]:.0f} % | vs T9.3: "
          + ", ".join(f"{k} {100 * v:.0f} %" for k, v in c["vs_C"].items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
