#!/usr/bin/env python3
"""The exponential integrator at its defaults against a tight run of itself, over single
passages of a wheel flat (issue 11; docs/performance.md, "Simulator speed").

24 cases: wheelset and car; rounded flat 150 x 2.15 mm (Hertz) and fresh flat 92.7 mm (the
paper's contact table); striking over a sleeper and mid-bay; 30, 100 and 150 km/h. Each case
runs once at the defaults and once tight (`[solver.exponential] rtol = 1e-8`,
`force_rtol = 1e-5`) on the same model, and the script reports, over all cases:

- the struck wheel's peak contact force, relative to the tight run's;
- every wheel's contact force at every output sample, relative to the tight peak;
- the railpad forces of the two sleepers around the strike (both rails) at every sample,
  relative to their tight peak;
- the attempted steps (accepted + rejected) and the integration's wall time of the
  default runs, in total.

A change that should move the results by rounding only (a faster kernel, a cheaper table)
must leave every figure as it was; a change of the step control shows here what it costs in
accuracy and what it saves in steps.

Usage:
    python3 scripts/integrator_accuracy.py OUT [--railmodal PATH] [--precompute PATH] [--jobs 2]

OUT gets runs/ (every run's output), results.csv (one row a case) and the summary on stdout.
Needs a release build: cargo build --release -p railmodal -p contact-precompute (the fresh-flat
cases need the paper's contact table, built into OUT/paper.rmct on the first run).
"""
import argparse
import concurrent.futures as cf
import csv
import json
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from mode_convergence import PRECOMPUTE, RAILMODAL, case_args, paper_table  # noqa: E402

SPEEDS = [30, 100, 150]
PHASES = [0.0, 0.5]
TIGHT = "[solver.exponential]\nrtol = 1e-8\nforce_rtol = 1e-5\n"


def struck_sleeper(vehicle):
    """0-based sleeper the flat strikes at or just past (as `case_args` places it)."""
    return 15 if vehicle == "wheelset" else 47


def scenario_file(out, vehicle, tight):
    p = out / f"scenario-{vehicle}-{'tight' if tight else 'default'}.toml"
    if not p.exists():
        sleepers = 51 if vehicle == "wheelset" else 101
        s = struck_sleeper(vehicle) + 1  # 1-based
        p.write_text(
            f"[track]\nsleepers = {sleepers}\n\n[solver]\nmethod = \"exponential\"\n\n"
            + (TIGHT if tight else "")
            + f"\n[output]\nplots = false\nrail_seat_sleepers = [{s}, {s + 1}]\n"
        )
    return p


def run(job):
    railmodal, out, name, scenario, args = job
    d = out / "runs" / name
    if not (d / "summary.json").exists():
        cmd = [str(railmodal), "simulate", str(scenario), "--out", str(d)] + args
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            return name, {"error": r.stderr.strip()[-400:]}
    return name, json.loads((d / "summary.json").read_text())


def columns(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    return {h: [float(r[i]) for r in body] for i, h in enumerate(head)}


def compare(out, key):
    """Deviations of the default run of `key` from its tight run."""
    a = columns(out / "runs" / f"{key}-default" / "history.csv")
    b = columns(out / "runs" / f"{key}-tight" / "history.csv")
    if len(a["t_s"]) != len(b["t_s"]):
        raise SystemExit(f"{key}: the two runs have different output samples")
    forces = [c for c in b if c.startswith("force_n_")]
    pads = [c for c in b if c.startswith("rail_seat_force_n_")]
    peak_ref = max(b["force_n_1"])
    peak = max(a["force_n_1"])
    force_err = max(max(abs(x - y) for x, y in zip(a[c], b[c])) for c in forces)
    pad_peak = max(max(abs(y) for y in b[c]) for c in pads)
    pad_err = max(max(abs(x - y) for x, y in zip(a[c], b[c])) for c in pads)
    return {
        "peak_tight_kn": peak_ref / 1e3,
        "peak_dev_pct": 100 * (peak - peak_ref) / peak_ref,
        "force_dev_pct_of_peak": 100 * force_err / peak_ref,
        "pad_dev_pct_of_peak": 100 * pad_err / pad_peak,
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out", type=Path)
    ap.add_argument("--railmodal", type=Path, default=RAILMODAL)
    ap.add_argument("--precompute", type=Path, default=PRECOMPUTE)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    out = a.out
    (out / "runs").mkdir(parents=True, exist_ok=True)
    table = paper_table(out, a.precompute)
    cases, jobs = [], []
    for vehicle in ["wheelset", "car"]:
        for flat in ["rounded", "fresh"]:
            for phase in PHASES:
                for speed in SPEEDS:
                    key = f"{vehicle}-{flat}-p{phase}-v{speed}"
                    cases.append(key)
                    args = case_args(vehicle, flat, phase, speed, table)
                    for tight in [False, True]:
                        name = f"{key}-{'tight' if tight else 'default'}"
                        jobs.append((a.railmodal, out, name,
                                     scenario_file(out, vehicle, tight), args))
    summaries = {}
    with cf.ThreadPoolExecutor(a.jobs) as pool:
        for i, (name, summary) in enumerate(pool.map(run, jobs)):
            if "error" in summary:
                raise SystemExit(f"{name}: {summary['error']}")
            summaries[name] = summary
            print(f"\r{i + 1}/{len(jobs)} runs", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    rows = []
    for key in cases:
        s = summaries[f"{key}-default"]
        row = {"case": key, **compare(out, key),
               "attempts": s["steps"] + s["rejected_steps"], "wall_s": s["wall_time_s"]}
        rows.append(row)
    with open(out / "results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"{'case':32} {'peak kN':>9} {'peak %':>8} {'F %':>7} {'pads %':>7} {'attempts':>9}")
    for r in rows:
        print(f"{r['case']:32} {r['peak_tight_kn']:9.2f} {r['peak_dev_pct']:+8.4f} "
              f"{r['force_dev_pct_of_peak']:7.4f} {r['pad_dev_pct_of_peak']:7.4f} "
              f"{r['attempts']:9d}")
    print(f"worst: peak {max(abs(r['peak_dev_pct']) for r in rows):.4f} %, "
          f"contact forces {max(r['force_dev_pct_of_peak'] for r in rows):.4f} % of the peak, "
          f"railpads {max(r['pad_dev_pct_of_peak'] for r in rows):.4f} % of their peak; "
          f"{sum(r['attempts'] for r in rows)} attempts, "
          f"{sum(r['wall_s'] for r in rows):.2f} s of integration in all")


if __name__ == "__main__":
    main()
