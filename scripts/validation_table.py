#!/usr/bin/env python3
"""Write docs/validation.md from the outputs of scripts/reproduce-paper.sh (stdlib only).

Usage: python3 scripts/validation_table.py OUT > docs/validation.md
"""
import csv
import json
import math
import platform
import re
import sys
import time
from pathlib import Path


def read_frf(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return [float(r["f_hz"]) for r in rows], [float(r["abs_m_per_n"]) for r in rows]


def criterion_18(f, est, exact, fmax):
    """Eq. (18): 100 sqrt(1/fmax int_0^fmax ((|H*| - |H|)/|H|)^2 df), trapezoidal."""
    pts = [(fi, ((e - h) / h) ** 2) for fi, e, h in zip(f, est, exact) if fi <= fmax and h > 0]
    s = sum(0.5 * (b[1] + a[1]) * (b[0] - a[0]) for a, b in zip(pts, pts[1:]))
    return 100.0 * math.sqrt(s / fmax)


def peaks(f, h, lo, hi):
    """Frequency of the largest |H| in [lo, hi] Hz."""
    best = max(((hi_, fi) for fi, hi_ in zip(f, h) if lo <= fi <= hi), default=(None, None))
    return best[1]


def neutral_paths(text, out):
    """No machine paths in a committed file: the output folder becomes OUT, the repository
    ".", the home folder "~", and any other absolute path under /tmp a placeholder."""
    repo = Path(__file__).resolve().parent.parent
    for p, name in [(out.resolve(), "OUT"), (out.absolute(), "OUT"), (out, "OUT"),
                    (repo, "."), (Path.home(), "~")]:
        s = str(p)
        if s not in ("", ".", "/"):
            # whole path components only: OUT = "out" must not touch "without"
            text = re.sub(r"(?<![\w.~-])" + re.escape(s) + r"(?![\w.-])", name, text)
    return re.sub(r"/tmp/[^\s<|`]*", "TMPDIR", text)


def summary(path):
    with open(path) as fh:
        return json.load(fh)


def main():
    out = Path(sys.argv[1])
    runs = out / "runs"
    rows = []

    def add(check, reference, measured, target):
        rows.append((check, reference, measured, target))

    for name, label in [("fresh", "92.7 mm fresh flat"), ("rounded", "150 mm rounded flat")]:
        rep = out / "tables" / f"{name}-report.txt"
        if rep.exists():
            rows_ = {}
            for line in rep.read_text().splitlines():
                cells = line.split()
                if len(cells) == 8 and re.fullmatch(r"-?\d+\.\d{3}", cells[0]):
                    rows_[float(cells[0])] = cells
            far, mid = rows_.get(-10.0), rows_.get(0.0)
            if far and mid:
                add(f"contact table, {label}: fitted F = k delta^gamma", "Hertz (gamma = 1.5, k = k_H far from the flat)",
                    f"alpha = -10 deg: gamma {far[3]}, k/k_H {far[5]}; alpha = 0: gamma {mid[3]}",
                    "far: gamma 1.5 +- 0.01, k within 2 %")

    fig10 = {k: runs / f"fig10-{k}" / "frf.csv" for k in ("modal", "plain", "euler", "fe")}
    if all(p.exists() for p in fig10.values()):
        f, h_fe = read_frf(fig10["fe"])
        _, h_mod = read_frf(fig10["modal"])
        _, h_pl = read_frf(fig10["plain"])
        _, h_eu = read_frf(fig10["euler"])
        for fmax in (1000.0, 2000.0, 3000.0):
            add(f"receptance, 25 bays, modal (90 modes, static correction) vs FE, 0-{fmax:.0f} Hz",
                "FE, 64 Timoshenko elements per bay",
                f"criterion (18) = {criterion_18(f, h_mod, h_fe, fmax):.2f} % "
                f"(plain modal {criterion_18(f, h_pl, h_fe, fmax):.2f} %)", "< 2 %")
        add("receptance, 25 bays, shear-stiff (Euler-like) rail vs FE, 0-3 kHz", "FE (Timoshenko)",
            f"criterion (18) = {criterion_18(f, h_eu, h_fe, 3000.0):.1f} %", "larger: the paper's Fig. 10")
        for lo, hi, what in [(30, 300, "full track on ballast"), (300, 900, "rail on pads"), (900, 1300, "pinned-pinned")]:
            pm, pf = peaks(f, h_mod, lo, hi), peaks(f, h_fe, lo, hi)
            add(f"receptance peak, {what} ({lo}-{hi} Hz)", "FE", f"modal {pm:.0f} Hz, FE {pf:.0f} Hz", "same peak")

    fe0 = runs / "frf-default-fe" / "frf.csv"
    if fe0.exists():
        f, h_fe = read_frf(fe0)
        for label, d in [("90 modes, static correction", "frf-default-modal-90"),
                         ("240 modes, static correction", "frf-default-modal-240"),
                         ("90 modes, plain (the paper's)", "frf-default-plain-90")]:
            p = runs / d / "frf.csv"
            if p.exists():
                _, h = read_frf(p)
                c = ", ".join(f"0-{fm / 1000:.0f} kHz {criterion_18(f, h, h_fe, fm):.2f} %" for fm in (1000.0, 2000.0, 3000.0))
                add(f"receptance, default track (50 bays), modal ({label}) vs FE", "FE, 64 elements per bay, 1 Hz",
                    f"criterion (18): {c}; H(0) {100 * (h[0].real / h_fe[0].real - 1):+.2f} %",
                    "< 2 % over 0-3 kHz with enough modes")

    fig11 = {n: runs / f"fig11-modal-{n}" / "frf.csv" for n in (4, 10)}
    fe11 = runs / "fig11-fe" / "frf.csv"
    if fe11.exists() and all(p.exists() for p in fig11.values()):
        f, h_fe = read_frf(fe11)
        local = lambda f_, h_: [(h_[i], f_[i]) for i in range(1, len(h_) - 1) if h_[i] > h_[i - 1] and h_[i] >= h_[i + 1]]
        strongest = sorted((p for p in local(f, h_fe) if p[1] > 500), reverse=True)[:10]
        for n, p in fig11.items():
            fm, hm = read_frf(p)
            peaks_m = [q[1] for q in local(fm, hm)]
            worst = max(min(abs(q / fr - 1) for q in peaks_m) for _, fr in strongest)
            add(f"undamped 3-bay receptance (Fig. 11), {n} rail modes vs FE",
                "FE: its ten strongest resonances above 500 Hz, 0-3 kHz",
                f"worst distance to the nearest modal peak {100 * worst:.1f} %",
                "10 modes fit (< 1 %), 4 do not")

    for v, what in [("plain", "the paper's plain modal rail"), ("corrected", "with the static correction")]:
        t12 = runs / f"fig12-{v}" / "table.txt"
        if t12.exists():
            add(f"rail modes needed (Fig. 12), {what}", "120-mode modal reference, criterion (18) < 2 %",
                "<pre>" + neutral_paths(t12.read_text().strip(), out).replace("\n", "<br>") + "</pre>", "grows with bays and bandwidth")

    for v in (50, 100):
        s = runs / f"fig13-flat-{v}" / "summary.json"
        if s.exists():
            j = summary(s)
            add(f"rounded flat 150 mm x 2.15 mm, {v} km/h, wheelset, Hertz", "P0 = 74.6 kN",
                f"peak {j['peak_contact_force_n'][0] / 1e3:.1f} kN, contact lost {1e3 * j['loss_of_contact_s'][0]:.1f} ms",
                "well above P0")
        fe = runs / f"fig13-flat-fe-{v}" / "summary.json"
        if s.exists() and fe.exists():
            pm, pf = summary(s)["peak_contact_force_n"][0], summary(fe)["peak_contact_force_n"][0]
            wm, wf = summary(s)["wall_time_s"], summary(fe)["wall_time_s"]
            add(f"rounded flat, {v} km/h, whole run: modal (90 modes) vs FE (16 elements per bay, default step)",
                "FE time domain", f"peak modal {pm / 1e3:.1f} kN, FE {pf / 1e3:.1f} kN ({100 * (pm / pf - 1):+.2f} %); "
                f"wall modal {wm:.2f} s, FE {wf:.2f} s", "peak within 2 %")
        s = runs / f"fig13-corrugation-{v}" / "summary.json"
        if s.exists():
            j = summary(s)
            add(f"corrugation 50 mm, 50 um, {v} km/h", "P0 = 74.6 kN",
                f"force {j['min_contact_force_n'][0] / 1e3:.1f} to {j['peak_contact_force_n'][0] / 1e3:.1f} kN", "-")

    print("# Validation: measured numbers\n")
    print(f"Written by `scripts/reproduce-paper.sh` on {time.strftime('%Y-%m-%d %H:%M')} "
          f"({platform.machine()}, {platform.system()}). The unit-test validations (Hertz, "
          "mesh convergence, rail and sleeper modes vs FE, static deflection vs FE, energy "
          "balance) are in [validation-tests.md](validation-tests.md); each is asserted by a "
          "test in the default suite.\n")
    print("| check | reference | measured | target |")
    print("| --- | --- | --- | --- |")
    for r in rows:
        print("| " + " | ".join(neutral_paths(c, out) for c in r) + " |")
    # No machine paths: the file may be committed (reproduce-paper.sh --update-docs).
    print("\nFigures: the `fig/` folder of the output folder of `scripts/reproduce-paper.sh` "
          "(SVG and PNG).")


if __name__ == "__main__":
    main()
