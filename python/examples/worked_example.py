"""The worked example of python/README.md, as a script (run by the Python tests).

1. make a contact table for a 60 mm fresh flat on the paper's wheel;
2. plot gamma(alpha) against Hertz's 1.5;
3. simulate the benchmark wheelset at 50 and 100 km/h with that table;
4. plot the contact force against x.

    python python/examples/worked_example.py [--out DIR] [--threads N]

Writes flat60.rmct, gamma.png and force.png into DIR (default worked-example/) and prints
the table's fits and the simulations' peak forces. Takes about 10 s on 2 cores.
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")  # files only, no window
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import railmodal  # noqa: E402

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="worked-example", help="output directory")
parser.add_argument("--threads", type=int, default=None, help="sweep threads [all cores]")
args = parser.parse_args()
out = pathlib.Path(args.out)
out.mkdir(parents=True, exist_ok=True)

# 1. The table: the paper's wheel (R 0.5 m, crown 0.3 m, steel) with a 60 mm fresh flat,
#    over -6 to 6 degrees (the flat's half-angle is asin(0.03 / 0.5) = 3.44 degrees; beyond
#    the table the round-wheel Hertz law applies) and 8 loads from 10 to 250 kN.
config = railmodal.default_sweep_config()
config["geometry"]["flat"] = "fresh"
config["geometry"]["flat_length_m"] = 0.060
config["sweep"]["angles_deg"] = "-6:0.25:6"
config["sweep"]["loads_n"] = [10e3, 25e3, 50e3, 75e3, 100e3, 150e3, 200e3, 250e3]
table_path = out / "flat60.rmct"
table_path.unlink(missing_ok=True)
table = railmodal.sweep(config, out=table_path, threads=args.threads, progress=False)
print(table)
print(f"gamma at alpha = 0: {table.gamma[table.angles_rad.size // 2]:.3f} "
      f"(a line contact: about 1); at the ends: {table.gamma[0]:.3f}, {table.gamma[-1]:.3f} "
      f"(Hertz: 1.5)")

# 2. gamma(alpha).
fig, ax = plt.subplots(figsize=(6, 3.5))
ax.plot(np.degrees(table.angles_rad), table.gamma, "o-", ms=3, label="fit F = k δₑ^γ")
ax.axhline(1.5, color="k", ls="--", lw=1, label="Hertz (1.5)")
ax.set_xlabel("wheel angle α (deg)")
ax.set_ylabel("exponent γ")
ax.set_title("60 mm fresh flat")
ax.legend()
fig.tight_layout()
fig.savefig(out / "gamma.png", dpi=120)

# 3. The benchmark track and wheelset with the table, the flat over sleeper 26 (x = 16.25 m),
#    from 12 to 21 m: three impacts, one a revolution (2 pi R = 3.14 m) apart.
runs = {}
for speed_kmh in (50, 100):
    runs[speed_kmh] = railmodal.simulate(
        contact=table, flat="fresh", flat_length_m=0.060, flat_position_m=16.25,
        speed_kmh=speed_kmh, start_m=12.0, to_m=21.0)
    s = runs[speed_kmh].summary
    print(f"{speed_kmh:>3} km/h: peak {s['peak_contact_force_n'][0] / 1e3:.1f} kN "
          f"(static {s['static_contact_force_n'][0] / 1e3:.1f} kN), contact lost "
          f"{s['loss_of_contact_s'][0] * 1e3:.2f} ms, {s['steps']} steps")

# 4. Contact force against x.
fig, ax = plt.subplots(figsize=(7, 3.5))
for speed_kmh, run in runs.items():
    ax.plot(run.x_m[0], run.force_n[0] / 1e3, lw=0.8, label=f"{speed_kmh} km/h")
ax.set_xlabel("wheel position x (m)")
ax.set_ylabel("contact force (kN)")
ax.set_title("Benchmark wheelset, 60 mm fresh flat (contact table)")
ax.legend()
fig.tight_layout()
fig.savefig(out / "force.png", dpi=120)
print(f"wrote {table_path}, {out / 'gamma.png'} and {out / 'force.png'}")
