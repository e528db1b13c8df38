#!/usr/bin/env python3
"""Convergence of wheel-flat impact peaks with the rail-mode bandwidth (issue 11;
docs/validation-tests.md, "Rail modes from a bandwidth").

For every case (speed x strike position x flat kind x vehicle) it runs one passage of the
flat with `railmodal simulate` at several `track.bandwidth_hz` values (the rail and sleeper
modes then follow, `rail_modes = sleeper_modes = "auto"`) and at a reference bandwidth, and
reports the peak contact force's deviation from the reference. Optionally (`--fe`) it also runs
the FE reference model at fine settings for the wheelset cases.

Usage:
    python3 scripts/mode_convergence.py OUT [--quick] [--fe] [--jobs 2]

OUT gets runs/ (every run's output), results.csv (one row a run) and summary.md (the tables).
Needs a release build: cargo build --release -p railmodal -p contact-precompute. The fresh-flat
cases need the paper's contact table, built into OUT/paper.rmct on the first run.
"""
import argparse
import concurrent.futures as cf
import csv
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RAILMODAL = ROOT / "target" / "release" / "railmodal"
PRECOMPUTE = ROOT / "target" / "release" / "contact-precompute"

SPACING = 0.65
SPEEDS = [30, 50, 70, 100, 150]
PHASES = [0.0, 0.25, 0.5]
BANDWIDTHS = [3000, 4000, 5000, 6000, 7000, 8000]
REFERENCE = 11000


def case_args(vehicle, flat, phase, speed, table):
    """CLI flags of one passage of the flat striking at `phase` of a bay."""
    if vehicle == "wheelset":
        sleeper = 15  # 0-based sleeper 15 at 9.75 m, the case
        extra = ["--vehicle", "wheelset"]
    else:
        sleeper = 47  # 30.55 m on the 65 m track: the rear wheelset stays on the rail
        extra = ["--vehicle", "car"]
    x_flat = sleeper * SPACING + phase * SPACING
    args = extra + [
        "--flat-position-m", f"{x_flat:.4f}",
        "--flat-wheels", "first",
        "--speed-kmh", str(speed),
        "--start-m", f"{x_flat - 2.275:.4f}",
        "--to-m", f"{x_flat + 1.075:.4f}",
        "--quiet",
    ]
    if flat == "rounded":
        args += ["--contact", "hertz", "--flat", "rounded", "--flat-length-m", "0.15",
                 "--flat-depth-m", "0.00215"]
    else:
        args += ["--contact", str(table), "--flat", "fresh", "--flat-length-m", "0.0927"]
    return args


def paper_table(out, precompute=PRECOMPUTE):
    """The paper's contact table in OUT (built on the first call)."""
    table = out / "paper.rmct"
    if not table.exists():
        subprocess.run([str(precompute), "sweep", "--preset", "paper", "--out", str(table),
                        "--quiet"], check=True)
    return table


def scenario_file(out, vehicle, bandwidth):
    """A scenario with the bandwidth (and the car's 101-sleeper track)."""
    p = out / f"scenario-{vehicle}-{bandwidth}.toml"
    if not p.exists():
        sleepers = 51 if vehicle == "wheelset" else 101
        p.write_text(
            f"[track]\nsleepers = {sleepers}\nrail_modes = \"auto\"\nsleeper_modes = \"auto\"\n"
            f"bandwidth_hz = {bandwidth}\n\n[output]\nplots = false\n"
            f"rail_seat_sleepers = [{16 if vehicle == 'wheelset' else 48}]\n"
        )
    return p


def fe_scenario(out):
    p = out / "scenario-fe.toml"
    if not p.exists():
        p.write_text(
            "[run]\nmodel = \"fe\"\n\n[output]\nplots = false\nrail_seat_sleepers = [16]\n\n"
            "[fe]\ntime_step_s = 5e-6\nelements_per_bay = 32\n"
        )
    return p


def run(job):
    out, name, scenario, args = job
    d = out / "runs" / name
    if (d / "summary.json").exists():
        return name, json.loads((d / "summary.json").read_text())
    cmd = [str(RAILMODAL), "simulate", str(scenario), "--out", str(d)] + args
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        return name, {"error": r.stderr.strip()[-400:]}
    return name, json.loads((d / "summary.json").read_text())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out", type=Path)
    ap.add_argument("--quick", action="store_true", help="wheelset, 50 and 100 km/h only")
    ap.add_argument("--fe", action="store_true", help="also the FE reference (wheelset)")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    out = a.out
    (out / "runs").mkdir(parents=True, exist_ok=True)
    table = paper_table(out)
    vehicles = ["wheelset"] if a.quick else ["wheelset", "car"]
    speeds = [50, 100] if a.quick else SPEEDS
    jobs = []
    cases = []
    for vehicle in vehicles:
        for flat in ["rounded", "fresh"]:
            for phase in PHASES:
                for speed in speeds if vehicle == "wheelset" else [50, 100]:
                    key = f"{vehicle}-{flat}-p{phase}-v{speed}"
                    cases.append((key, vehicle, flat, phase, speed))
                    args = case_args(vehicle, flat, phase, speed, table)
                    bws = BANDWIDTHS if vehicle == "wheelset" else [4000, 6000, 7000, 8000]
                    for bw in bws + [REFERENCE]:
                        jobs.append((out, f"{key}-bw{bw}", scenario_file(out, vehicle, bw), args))
                    if a.fe and vehicle == "wheelset":
                        jobs.append((out, f"{key}-fe", fe_scenario(out), args))
    results = {}
    with cf.ThreadPoolExecutor(a.jobs) as pool:
        for i, (name, summary) in enumerate(pool.map(run, jobs)):
            results[name] = summary
            if "error" in summary:
                print(f"{name}: {summary['error']}", file=sys.stderr)
            print(f"\r{i + 1}/{len(jobs)} runs", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    rows = []
    for key, vehicle, flat, phase, speed in cases:
        ref = results.get(f"{key}-bw{REFERENCE}", {})
        if "peak_contact_force_n" not in ref:
            continue
        p_ref = ref["peak_contact_force_n"][0]
        for name, s in results.items():
            if not name.startswith(key + "-") or "peak_contact_force_n" not in s:
                continue
            what = name[len(key) + 1:]
            rows.append({
                "case": key, "vehicle": vehicle, "flat": flat, "phase": phase,
                "speed_kmh": speed, "run": what,
                "peak_n": s["peak_contact_force_n"][0],
                "deviation_pct": 100.0 * (s["peak_contact_force_n"][0] / p_ref - 1.0),
                "states": s.get("states"), "steps": s.get("steps"),
                "wall_time_s": s.get("wall_time_s"),
            })
    with open(out / "results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    # The summary: worst |deviation| per bandwidth and vehicle, and the per-case table.
    lines = [f"Peak contact force against the {REFERENCE} Hz reference (one passage of the "
             "flat; `railmodal simulate`, default solver).", ""]
    runs = sorted({r["run"] for r in rows}, key=lambda x: (x == "fe", len(x), x))
    for vehicle in vehicles:
        lines.append(f"**{vehicle}**")
        lines.append("")
        lines.append("| case | " + " | ".join(runs) + " |")
        lines.append("| --- |" + " --- |" * len(runs))
        worst = {r: 0.0 for r in runs}
        for key, v, flat, phase, speed in cases:
            if v != vehicle:
                continue
            cells = []
            for r in runs:
                row = next((x for x in rows if x["case"] == key and x["run"] == r), None)
                if row is None:
                    cells.append("")
                    continue
                cells.append(f"{row['deviation_pct']:+.2f} %" if r != f"bw{REFERENCE}"
                             else f"{row['peak_n'] / 1e3:.1f} kN")
                if r != f"bw{REFERENCE}":
                    worst[r] = max(worst[r], abs(row["deviation_pct"]))
            lines.append(f"| {flat}, {phase} bay, {speed} km/h | " + " | ".join(cells) + " |")
        lines.append("| **worst** | " + " | ".join(
            "" if r == f"bw{REFERENCE}" else f"**{worst[r]:.2f} %**" for r in runs) + " |")
        lines.append("")
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
