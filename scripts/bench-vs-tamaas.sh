#!/usr/bin/env bash
# Side-by-side timing of the CLI one-case solve against Tamaas 2.9 (issue 16, SPEC §8).
#
#   scripts/bench-vs-tamaas.sh [SIZES...]      (default sizes: 128 256 512)
#
# The same Hertz problem for both: the round wheel (R = 0.5 m along x, rail crown 0.3 m
# across), E = 210 GPa and nu = 0.3 for wheel and rail, F = 100 kN, tolerance 1e-8.
# - ours: `contact-precompute solve --flat none --solver cg --cell-size-m DX,DY ...`, the
#   whole process, free (non-periodic) half-space, the box chosen by the solver around the
#   patch (about N x N cells; the exact count is read from its JSON);
# - Tamaas: `PolonskyKeerRey` on a periodic N x N grid over a domain four times the patch
#   (8a x 8b), timed around `solve()` only (import and set-up excluded). Tamaas solves a rigid
#   surface on one elastic half-space, so its modulus is set to E/2 to give the same contact
#   modulus E* = E / (2 (1 - nu^2)).
# Both on one core (taskset -c 0, RAYON_NUM_THREADS=1, OMP_NUM_THREADS=1); each time is the
# median of REPEATS runs (default 3), ours and Tamaas alternating. Printed per size: cells,
# times, the per-cell speed ratio (> 1: ours faster per cell) and the p_max and contact-area
# errors of both against closed-form Hertz (`contact-precompute hertz`). CP_BIN=PATH times
# another build of ours instead of building this tree (a before/after in one run).
#
# Tamaas is installed with pip into a venv (VENV, default target/bench-tamaas-venv). Where
# pip cannot get tamaas==2.9.0 (no wheel for the platform or Python, no network), the script
# says so and prints our side alone.
set -euo pipefail
cd "$(dirname "$0")/.."
SIZES=("${@:-128 256 512}")
read -r -a SIZES <<<"${SIZES[*]}"
VENV=${VENV:-target/bench-tamaas-venv}
REPEATS=${REPEATS:-3}

# CP_BIN: time another build of ours (e.g. an older one, for a before/after).
if [ -z "${CP_BIN:-}" ]; then
    cargo build --release -q -p contact-precompute
fi
BIN=${CP_BIN:-target/release/contact-precompute}

if [ ! -x "$VENV/bin/python" ]; then
    python3 -m venv "$VENV"
fi
TAMAAS=1
if ! "$VENV/bin/python" -c 'import tamaas, sys; sys.exit(tamaas.__version__ != "2.9.0")' 2>/dev/null; then
    if ! "$VENV/bin/pip" install -q "tamaas==2.9.0" numpy; then
        echo "pip could not install tamaas==2.9.0 on this machine: timing ours alone" >&2
        TAMAAS=0
    fi
fi
if [ "$TAMAAS" = 1 ]; then PY="$VENV/bin/python"; else PY=python3; fi

echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
BIN="$BIN" TAMAAS="$TAMAAS" REPEATS="$REPEATS" "$PY" - "${SIZES[@]}" <<'EOF'
import json, os, statistics, subprocess, sys, time

BIN, REPEATS, HAVE_TAMAAS = os.environ["BIN"], int(os.environ["REPEATS"]), os.environ["TAMAAS"] == "1"
LOAD, E, NU, RX, RY, TOL = 1e5, 210e9, 0.3, 0.5, 0.3, 1e-8
ONE_CORE = dict(os.environ, RAYON_NUM_THREADS="1", OMP_NUM_THREADS="1")
PIN = ["taskset", "-c", "0"]

hertz = json.loads(subprocess.check_output([BIN, "hertz", "--load-n", str(LOAD), "--json"]))
a, b, p0 = hertz["semi_axis_x_m"], hertz["semi_axis_y_m"], hertz["max_pressure_pa"]
area = 3.141592653589793 * a * b

def ours(n):
    # The solver's box is the patch plus 10 % and a cell on each side: about n cells across.
    dx, dy = 2.4 * a / (n - 2), 2.4 * b / (n - 2)
    cmd = PIN + [BIN, "solve", "--flat", "none", "--solver", "cg", "--cell-size-m", f"{dx:.6e},{dy:.6e}",
                 "--angle-deg", "0", "--load-n", str(LOAD), "--json"]
    t = time.perf_counter()
    out = json.loads(subprocess.check_output(cmd, env=ONE_CORE))
    return time.perf_counter() - t, out["cells"], out["max_pressure_pa"], out["contact_area_m2"]

TAMAAS_RUN = r"""
import sys, time, numpy as np, tamaas as tm
n, a, b, E, nu, rx, ry, load, tol = (float(v) for v in sys.argv[1:])
n = int(n)
L = [8 * a, 8 * b]
model = tm.ModelFactory.createModel(tm.model_type.basic_2d, L, [n, n])
model.E, model.nu = E / 2, nu
x = np.arange(n) * L[0] / n - L[0] / 2
y = np.arange(n) * L[1] / n - L[1] / 2
X, Y = np.meshgrid(x, y, indexing="ij")
solver = tm.PolonskyKeerRey(model, -(X**2 / (2 * rx) + Y**2 / (2 * ry)), tol)
t = time.perf_counter()
solver.solve(load / (L[0] * L[1]))
dt = time.perf_counter() - t
p = np.asarray(model.traction)
print(dt, n * n, p.max(), (p > 0).sum() * L[0] * L[1] / (n * n))
"""

def tamaas(n):
    args = [str(v) for v in (n, a, b, E, NU, RX, RY, LOAD, TOL)]
    out = subprocess.run(PIN + [sys.executable, "-c", TAMAAS_RUN] + args, env=ONE_CORE,
                         check=True, capture_output=True, text=True).stdout.split()
    dt, cells, pmax, ar = (float(v) for v in out[-4:])
    return dt, int(cells), pmax, ar

err = lambda x, ref: 100 * (x / ref - 1)
print(f"Hertz 100 kN: a {a*1e3:.3f} mm, b {b*1e3:.3f} mm, p0 {p0/1e6:.1f} MPa; tolerance {TOL:g}; one core each, median of {REPEATS}")
print(f"{'N':>5} {'ours cells':>10} {'ours s':>8} {'Tamaas cells':>12} {'Tamaas s':>9} {'per-cell ratio':>14}"
      f" {'ours p0 %':>9} {'ours A %':>8} {'Tamaas p0 %':>11} {'Tamaas A %':>10}")
for n in (int(v) for v in sys.argv[1:]):
    runs_o, runs_t = [], []
    for _ in range(REPEATS):
        runs_o.append(ours(n))
        if HAVE_TAMAAS:
            runs_t.append(tamaas(n))
    to = statistics.median(r[0] for r in runs_o)
    _, co, po, ao = runs_o[0]
    line = f"{n:>5} {co:>10} {to:>8.3f}"
    if HAVE_TAMAAS:
        tt = statistics.median(r[0] for r in runs_t)
        _, ct, pt, at = runs_t[0]
        ratio = (tt / ct) / (to / co)
        line += f" {ct:>12} {tt:>9.3f} {ratio:>14.2f} {err(po, p0):>+9.2f} {err(ao, area):>+8.2f} {err(pt, p0):>+11.2f} {err(at, area):>+10.2f}"
    else:
        line += f" {'-':>12} {'-':>9} {'-':>14} {err(po, p0):>+9.2f} {err(ao, area):>+8.2f}"
    print(line, flush=True)
EOF
