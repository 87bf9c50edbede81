"""What a batch prints and draws: percentiles of its figures, histograms of their distributions.

The figures summarised (:func:`metrics`) are each leg's RMS and band of the depth, heading and
pitch errors, each goal change's overshoot and settling time, the all-stop count and the drawn
values; groups are the levels of the ``--vary`` lists (A1 beside B). Percentiles are of the
flights that flew (status ``ok`` or ``failed``), linear interpolation (numpy's default).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

from vehicle.plotting import pyplot

__all__ = ["metrics", "summary", "format_summary", "plot"]

_FIGURE = re.compile(r"^leg\d+_(depth|heading|pitch)_(rms|band)_(m|deg)$|"
                     r"^leg\d+_(heading|depth)_(overshoot_(deg|m)|settling_s)$|^allstops$")
PERCENTILES = (5, 50, 95)


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def metrics(rows: list[dict], drawn: list[str]) -> list[str]:
    """The summarised columns, in table order: figures, then the drawn values."""
    seen: dict[str, None] = {}
    for r in rows:
        seen.update(dict.fromkeys(k for k, v in r.items() if _FIGURE.match(k) and _number(v)))
    return [*seen, *(k for k in drawn if any(_number(r.get(k)) for r in rows))]


def _groups(rows: list[dict], factor_keys: list[str]) -> dict[tuple, list[dict]]:
    out: dict[tuple, list[dict]] = {}
    for r in rows:
        out.setdefault(tuple(str(r.get(k)) for k in factor_keys), []).append(r)
    return dict(sorted(out.items()))


def summary(rows: list[dict], factor_keys: list[str], drawn: list[str]) -> dict:
    """Counts and, per group and metric, n, mean, percentiles and max (see the module doc)."""
    flown = [r for r in rows if r.get("status") in ("ok", "failed")]
    doc = {"flights": len(rows), "ok": sum(r.get("status") == "ok" for r in rows),
           "failed": sum(r.get("status") == "failed" for r in rows),
           "error": sum(r.get("status") == "error" for r in rows),
           "with_allstops": sum(bool(r.get("allstops")) for r in flown),
           "factors": factor_keys, "groups": []}
    names = metrics(flown, drawn)
    for levels, group in _groups(flown, factor_keys).items():
        stats = {}
        for name in names:
            x = np.array([r[name] for r in group if _number(r.get(name))], dtype=float)
            if x.size:
                p = np.percentile(x, PERCENTILES)
                stats[name] = {"n": int(x.size), "mean": float(x.mean()),
                               **{f"p{q}": float(v) for q, v in zip(PERCENTILES, p,
                                                                    strict=True)},
                               "max": float(x.max())}
        doc["groups"].append({"levels": dict(zip(factor_keys, levels, strict=True)),
                              "flights": len(group), "stats": stats})
    return doc


def format_summary(doc: dict) -> str:
    """The summary as text: one line per metric and group."""
    lines = [f"flights: {doc['flights']} (ok {doc['ok']}, failed {doc['failed']}, error "
             f"{doc['error']}); with all-stops: {doc['with_allstops']}"]
    if not doc["groups"]:
        return "\n".join(lines)
    names = list(dict.fromkeys(n for g in doc["groups"] for n in g["stats"]))
    width = max([len(n) for n in names] + [6])
    lv = " ".join(doc["factors"])
    head = (f"{'figure':<{width}}  {lv:<10}" if lv else f"{'figure':<{width}}") + \
        f" {'n':>5} {'mean':>10}" + "".join(f" {'p' + str(q):>10}" for q in PERCENTILES) + \
        f" {'max':>10}"
    lines.append(head)
    for name in names:
        for g in doc["groups"]:
            st = g["stats"].get(name)
            if st is None:
                continue
            label = " ".join(map(str, g["levels"].values()))
            cells = "".join(f" {st[k]:>10.4g}" for k in ("mean", *(f"p{q}" for q in
                                                                  PERCENTILES), "max"))
            lines.append((f"{name:<{width}}  {label:<10}" if lv else f"{name:<{width}}")
                         + f" {st['n']:>5}" + cells)
    return "\n".join(lines)


def write(folder: Path, doc: dict) -> Path:
    """``summary.json`` in the batch folder."""
    path = folder / "summary.json"
    path.write_text(json.dumps(doc, indent=1))
    return path


def plot(rows: list[dict], factor_keys: list[str], drawn: list[str], path: Path,
         title: str, most: int = 16) -> Path | None:
    """Histograms of up to ``most`` metrics (one colour per group) in one PNG; None without
    matplotlib."""
    plt = pyplot()
    if plt is None:
        return None
    flown = [r for r in rows if r.get("status") in ("ok", "failed")]
    names = [n for n in metrics(flown, drawn)
             if len({r[n] for r in flown if _number(r.get(n))}) > 1][:most]  # not constants
    if not names:
        return None
    cols = min(4, len(names))
    nrows = math.ceil(len(names) / cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(4.0 * cols, 2.8 * nrows), squeeze=False)
    groups = _groups(flown, factor_keys)
    for ax, name in zip(axes.flat, names, strict=False):
        every = [r[name] for r in flown if _number(r.get(name))]
        edges = np.histogram_bin_edges(every, bins=min(30, max(5, len(every) // 8)))
        for levels, group in groups.items():
            x = [r[name] for r in group if _number(r.get(name))]
            if x:
                ax.hist(x, bins=edges, alpha=0.6,
                        label=" ".join(levels) if factor_keys else None)
        ax.set_title(name, fontsize=8)
        ax.tick_params(labelsize=7)
        if factor_keys:
            ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
