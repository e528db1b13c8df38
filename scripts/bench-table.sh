#!/usr/bin/env bash
# Run the contact-precompute benchmarks and print the benchmark table of docs/performance.md.
# Usage: scripts/bench-table.sh [--no-run]   (--no-run: only tabulate target/criterion)
set -euo pipefail
cd "$(dirname "$0")/.."
log=target/bench-contact.log
if [[ "${1:-}" != "--no-run" ]]; then
    cargo bench -p contact-precompute --bench contact 2>&1 | tee "$log" >&2
fi
python3 - "$log" <<'PY'
import json, os, re, sys
root = "target/criterion"
log = open(sys.argv[1]).read() if os.path.exists(sys.argv[1]) else ""

def est(group, ident):
    p = os.path.join(root, group, ident, "new", "estimates.json")
    if not os.path.exists(p):
        return None
    e = json.load(open(p))
    return e["mean"]["point_estimate"] * 1e-9, e["std_dev"]["point_estimate"] * 1e-9

def ms(v):
    return "n/a" if v is None else f"{v[0]*1e3:.3g} ms ± {v[1]*1e3:.2g}"

print("| benchmark | cells | iterations | time |")
print("| --- | --- | --- | --- |")
iters = {m.group(1): (m.group(2), m.group(3)) for m in
         re.finditer(r"cg_solve/(\d+): .* = (\d+) cells, (\d+) iterations", log)}
for n in ["1024", "4096", "16384", "65536"]:
    cells, it = iters.get(n, ("?", "?"))
    print(f"| CG solve, Hertz patch | {cells} | {it} | {ms(est('cg_solve', n))} |")
m = re.search(r"hertz_256: (\d+) iterations, approach error ([-+0-9.]+) %", log)
print(f"| free Hertz 256 x 256, tol 1e-8, incl. FFT planning (target <= 150 ms) | 65536 | "
      f"{m.group(1) if m else '?'} | {ms(est('hertz_256', 'cg_tol_1e-8'))} |")
pre = {(m.group(1), m.group(2)): m.group(3) for m in
       re.finditer(r"cg_precond/(\w+)/(\d+): (\d+) iterations", log)}
for n in ["128", "256", "512"]:
    plain, four = est("cg_precond", f"none/{n}"), est("cg_precond", f"fourier/{n}")
    ratio = f"{plain[0]/four[0]:.2f}x" if plain and four else "n/a"
    print(f"| free Hertz {n} x {n}, tol 1e-8: no preconditioner -> Fourier | {int(n)**2} | "
          f"{pre.get(('none', n), '?')} -> {pre.get(('fourier', n), '?')} | "
          f"{ms(plain)} -> {ms(four)}: **{ratio}** |")
d = os.path.join(root, "cg_vs_qp", "cg")
for cells in sorted(os.listdir(d), key=int) if os.path.isdir(d) else []:
    cg, qp = est("cg_vs_qp", f"cg/{cells}"), est("cg_vs_qp", f"qp/{cells}")
    ratio = f"{qp[0]/cg[0]:.0f}x" if cg and qp else "n/a"
    print(f"| cg vs qp (clarabel), same problem | {cells} | | cg {ms(cg)}, qp {ms(qp)}: **{ratio}** |")
s1, s2 = est("sweep", "threads/1"), est("sweep", "threads/2")
if s1 and s2:
    print(f"| sweep, 21 angles x 5 loads (105 cases), fine mesh | | | 1 thread {s1[0]:.2f} s "
          f"({105/s1[0]:.0f} cases/s), 2 threads {s2[0]:.2f} s ({105/s2[0]:.0f} cases/s): "
          f"**{s1[0]/s2[0]:.2f}x** |")
PY
