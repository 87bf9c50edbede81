"""Forward design on perturbed field twins: does it beat A1 on vehicles it has not seen?

Issue 25 judges ``auv forward-design`` on twins whose coefficients differ from
``caribou_field``'s by ±10–25 %. This benchmark makes such twins (seeded: each listed
coefficient scaled by 1 ± U(0.10, 0.25), the sign drawn too), runs
``auv forward-design --truth TWIN`` on each in its own process, and prints the report's
verdict per figure (yes / tie at the noise floor / WORSE) with the ratio A1/new::

    python tools/twin_perturbed.py --twins 3 --out runs/twin_perturbed     # ~3-5 min a twin

The twins' files, the reports and ``twin_perturbed.json`` stay in ``--out``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

#: What is perturbed: (section, key) of the vehicle file; the hydrodynamic coefficients of
#: both planes (T4.4/T4.5: body lift, crossflow, the rate terms) and the inertias (T9.3).
KEYS = (("mass", "Izz_kgm2"), ("mass", "Iyy_kgm2"), ("coefficients", "Muw"),
        ("coefficients", "Nuv"), ("coefficients", "Yuv"), ("coefficients", "Zuw"),
        ("coefficients", "Nrr"), ("coefficients", "Mqq"), ("coefficients", "Yvv"),
        ("coefficients", "Zww"), ("coefficients", "Nur"), ("coefficients", "Muq"),
        ("coefficients", "Yur"), ("coefficients", "Zuq"))


def _find(doc: dict, section: str, key: str):
    """The mapping holding ``key`` under ``section`` (searched one level down too)."""
    sec = doc.get(section, {})
    if key in sec:
        return sec
    for v in sec.values():
        if isinstance(v, dict) and key in v:
            return v
    return None


def make_twin(seed: int, out: Path) -> tuple[Path, dict]:
    """A perturbed copy of caribou_field.yaml; returns its path and the relative changes."""
    src = ROOT / "vehicle" / "model" / "vehicles" / "caribou_field.yaml"
    doc = yaml.safe_load(src.read_text())
    rng = np.random.default_rng(seed)
    changes = {}
    for section, key in KEYS:
        holder = _find(doc, section, key)
        if holder is None or not isinstance(holder[key], (int, float)):
            continue
        rel = float(rng.uniform(0.10, 0.25) * rng.choice((-1.0, 1.0)))
        holder[key] = float(holder[key]) * (1.0 + rel)
        changes[key] = rel
    doc["name"] = f"caribou_field_perturbed_{seed}"
    path = out / f"twin_{seed}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path, changes


def judge(report: Path) -> list[tuple]:
    """``(mission, metric, A1, new, ratio, verdict)`` rows of a forward-design report."""
    from apps.commands.forward_design.report import _rows
    from vehicle.design import performance as vm

    doc = json.loads((report / "forward_design.json").read_text())
    floors = {m: vm.NoiseFloor(**f) for m, f in doc.get("floors", {}).items()}
    return list(_rows(doc["table"], doc["details"], floors))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--twins", type=int, default=3, help="how many twins (default 3)")
    ap.add_argument("--first-seed", type=int, default=101, help="seed of the first twin")
    ap.add_argument("--out", default="runs/twin_perturbed", help="folder (default %(default)s)")
    ap.add_argument("--auv", default=str(Path(sys.executable).with_name("auv")),
                    help="the auv command (default: beside this Python)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = []
    for i in range(args.twins):
        seed = args.first_seed + i
        path, changes = make_twin(seed, out)
        print(f"twin {seed}: " + ", ".join(f"{k} {100 * v:+.0f} %" for k, v in changes.items()),
              flush=True)
        rep = out / f"fd_{seed}"
        t0 = time.monotonic()
        proc = subprocess.run([args.auv, "forward-design", "--truth", str(path.resolve()),
                               "--out", str(rep)], capture_output=True, text=True)
        wall = time.monotonic() - t0
        if proc.returncode != 0 or not (rep / "forward_design.json").is_file():
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
            print(f"  forward design failed (exit {proc.returncode}, {wall:.0f} s): "
                  + " | ".join(tail), flush=True)
            results.append({"seed": seed, "changes": changes, "ok": False,
                            "exit": proc.returncode})
            continue
        rows = judge(rep)
        worse = [f"{m} {k}" for m, k, _a, _b, _r, ok in rows if ok == "no"]
        for m, k, a, b, r, ok in rows:
            print(f"  {m:<15} {k:<17} A1 {a:>8} new {b:>8} {r:>8}  {ok}", flush=True)
        print(f"  {'every figure no worse than A1' if not worse else 'WORSE: ' + ', '.join(worse)}"
              f" ({wall:.0f} s)", flush=True)
        results.append({"seed": seed, "changes": changes, "ok": not worse, "worse": worse,
                        "rows": rows, "wall_s": wall})
    (out / "twin_perturbed.json").write_text(json.dumps(results, indent=1) + "\n")
    good = sum(r["ok"] for r in results)
    print(f"{good} of {len(results)} twins: the new gains no worse than A1 on every figure")
    return 0 if good == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
