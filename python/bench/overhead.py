"""The overhead of a Python `railmodal.simulate` call on the 1 s benchmark simulation (the
built-in benchmark, 100 km/h, `duration_s=1`), against the library and the CLI.

    python python/bench/overhead.py --railmodal target/release/railmodal [--repeats 5]

Each repeat runs, back to back so that a shared machine's load hits all alike:

* `library`: `sim_core::io::simulate::run_in_memory` alone, timed inside Rust;
* `python`: `railmodal.simulate(duration_s=1)` (in memory), timed around the call;
* `python, out=`: `railmodal.simulate(out=DIR, duration_s=1)`, writing history.csv, summary.json
  (plots off in both file runs);
* `cli`: the `railmodal simulate SCENARIO --out DIR --duration-s 1 --quiet` process.

and prints the median of each and the ratios python / library and (python, out=) / cli.
Those ratios compare two runs of about a second each, so a shared machine's load scatters
them by ±10-40 %. The overhead itself is measured within each call, free of that noise:
`python` and `python, out=` time the whole call, and the extension times the library call
inside it (`_last_library_seconds`); the difference is what the binding adds (scenario and
flags converted, the worker thread, history and summary converted to numpy and dicts).
Build the extension and the CLI in release (`pip install ./python`, `cargo build --release`).
"""

import argparse
import os
import pathlib
import statistics
import subprocess
import tempfile
import time

import railmodal


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--railmodal", required=True, help="the release `railmodal` binary")
    p.add_argument("--repeats", type=int, default=5)
    args = p.parse_args()
    cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo")
                if line.startswith("model name")), "?")
    print(f"machine: {cpu}, {os.cpu_count()} cores; load {os.getloadavg()}")
    tmp = pathlib.Path(tempfile.mkdtemp())
    scenario = railmodal.default_scenario()
    scenario["output"]["plots"] = False
    toml = tmp / "bench.toml"
    toml.write_text(railmodal.scenario_toml(scenario))
    times = {"library": [], "python": [], "python, out=": [], "cli": []}
    within = {"python": [], "python, out=": []}
    railmodal.simulate(scenario, duration_s=0.01)  # load the extension, warm the caches
    for k in range(args.repeats):
        times["library"].append(railmodal._native._library_run_seconds(scenario,
                                                                       ["--duration-s=1"]))
        t = time.perf_counter()
        r = railmodal.simulate(scenario, duration_s=1.0)
        times["python"].append(time.perf_counter() - t)
        within["python"].append(times["python"][-1] / railmodal._native._last_library_seconds())
        t = time.perf_counter()
        railmodal.simulate(scenario, out=tmp / f"py{k}", duration_s=1.0)
        times["python, out="].append(time.perf_counter() - t)
        within["python, out="].append(
            times["python, out="][-1] / railmodal._native._last_library_seconds())
        t = time.perf_counter()
        subprocess.run([args.railmodal, "simulate", str(toml), "--out", str(tmp / f"cli{k}"),
                        "--duration-s", "1", "--quiet"], check=True, capture_output=True)
        times["cli"].append(time.perf_counter() - t)
        print(f"repeat {k + 1}: " + ", ".join(f"{n} {v[-1]:.3f} s" for n, v in times.items()))
    med = {n: statistics.median(v) for n, v in times.items()}
    print(f"peak {max(r.summary['peak_contact_force_n']) / 1e3:.1f} kN, "
          f"{r.summary['steps']} steps, {r.t_s.size} samples")
    print("median: " + ", ".join(f"{n} {v:.3f} s" for n, v in med.items()))
    ratios = [a / b for a, b in zip(times["python"], times["library"])]
    print(f"python / library: median {statistics.median(ratios):.4f} "
          f"(per repeat {', '.join(f'{x:.4f}' for x in ratios)})")
    ratios = [a / b for a, b in zip(times["python, out="], times["cli"])]
    print(f"(python, out=) / cli: median {statistics.median(ratios):.4f} "
          f"(per repeat {', '.join(f'{x:.4f}' for x in ratios)})")
    for name, v in within.items():
        print(f"{name}: whole call / library call inside it: median {statistics.median(v):.4f}, "
              f"max {max(v):.4f} (per repeat {', '.join(f'{x:.4f}' for x in v)})")


if __name__ == "__main__":
    main()
