#!/usr/bin/env bash
# Regenerate the analogues of the paper's figures (SVG + PNG) and docs/validation.md.
#
#   scripts/reproduce-paper.sh [--update-docs] [OUT]        (default OUT = paper-figures)
#
# Everything goes into OUT, the numbers into OUT/validation.md. --update-docs also copies
# them to the tracked docs/validation.md.
#
# Figs. 4-7  contact tables of a 92.7 mm fresh flat and a 150 mm rounded flat (contact-precompute)
# Fig. 10    receptance of a 25-bay track: modal (Timoshenko), modal (shear-stiff, Euler-like), FE
# Fig. 11    receptance of an undamped 3-bay track at 0.65/sqrt(2) m from a sleeper: 4 and 10 modes vs FE
# Fig. 12    rail modes needed against sleeper bays for 1-4 kHz (criterion (18) < 2 %)
# Fig. 13    contact force for the rounded flat and for a corrugation at several speeds
# validation.md  the measured numbers, gathered from these runs and the test suite
#
# Takes about 10-20 minutes on 2 cores (the FE sweeps and runs dominate).
set -euo pipefail
cd "$(dirname "$0")/.."
UPDATE_DOCS=no
if [ "${1:-}" = --update-docs ]; then
    UPDATE_DOCS=yes
    shift
fi
OUT=${1:-paper-figures}
mkdir -p "$OUT"/{tables,scenarios,runs,fig}

cargo build --release -p contact-precompute -p railmodal -p railmodal-plot
CP=target/release/contact-precompute
RM=target/release/railmodal
PLOT=target/release/railmodal-plot

echo "== Figs. 4-7: contact tables"
for t in fresh rounded; do
    [ -f "$OUT/tables/$t.rmct" ] || $CP sweep --preset paper --flat $t --out "$OUT/tables/$t.rmct" --quiet
done
for t in fresh rounded; do
    $CP report "$OUT/tables/$t.rmct" --plots "$OUT/fig/tables-$t" > "$OUT/tables/$t-report.txt"
    $CP export "$OUT/tables/$t.rmct" --csv "$OUT/tables/$t-csv"
done
# Fig. 4: both irregularity functions in one figure (rigid drop against wheel angle).
$PLOT --x angle_rad --y rigid_drop_m --x-scale 57.29577951308232 --y-scale 1e3 \
    --title "Fig. 4: irregularity of a 92.7 mm fresh and a 150 mm rounded flat" \
    --x-label "wheel angle [deg]" --y-label "rigid drop [mm]" --out "$OUT/fig/fig4-irregularity" \
    "$OUT/tables/fresh-csv/angles.csv=fresh flat" "$OUT/tables/rounded-csv/angles.csv=rounded flat"
for f in approach_vs_angle offset_vs_angle k_vs_angle gamma_vs_angle; do
    cp "$OUT/fig/tables-fresh/$f.svg" "$OUT/fig/fresh-$f.svg"
    cp "$OUT/fig/tables-fresh/$f.png" "$OUT/fig/fresh-$f.png"
done

echo "== scenarios"
# A track of N bays: N + 1 sleepers, rails from the first to the last sleeper.
track() { # name bays damped [correction]
    local name=$1 bays=$2 damped=$3 correction=${4:-true}
    {
        echo "[track]"
        echo "sleepers = $((bays + 1))"
        echo "rail_static_correction = $correction"
        if [ "$damped" = no ]; then
            echo "[track.railpad]"
            echo "damping_n_s_per_m = 0.0"
            echo "[track.ballast]"
            echo "damping_n_s_per_m2 = 0.0"
        fi
    } > "$OUT/scenarios/$name.toml"
}
track bays25 25 yes
track bays25-plain 25 yes false
track bays3-undamped 3 no
# The paper's plain modal rail (no static correction) on the default track, for Fig. 12.
track bays50-plain 50 yes false
{
    echo "[track]"
    echo "sleepers = 26"
    echo "[track.rail]                  # Table 1, but kappa x 1e4: the Euler-Bernoulli limit"
    echo "young_pa = 210e9"
    echo "poisson = 0.3"
    echo "second_moment_m4 = 3.05e-5"
    echo "area_m2 = 7.69e-3"
    echo "shear_coefficient = 3200.0"
    echo "density_kg_m3 = 7700.0"
} > "$OUT/scenarios/bays25-euler.toml"

echo "== Fig. 10: receptance of the 25-bay track at its mid-section (x = 8.125 m, mid-bay)"
X10=8.125
$RM frf "$OUT/scenarios/bays25.toml" --x-m $X10 --method modal --out "$OUT/runs/fig10-modal"
$RM frf "$OUT/scenarios/bays25-euler.toml" --x-m $X10 --method modal --out "$OUT/runs/fig10-euler"
$RM frf "$OUT/scenarios/bays25-plain.toml" --x-m $X10 --method modal --out "$OUT/runs/fig10-plain"
# 64 elements per bay: the FE's anti-resonance near 2.4 kHz moves with the mesh (16 are
# 8 % off it in criterion (18), see sim-core's receptance tests).
$RM frf "$OUT/scenarios/bays25.toml" --x-m $X10 --method fe --elements-per-bay 64 --out "$OUT/runs/fig10-fe"
$PLOT --x f_hz --y abs_m_per_n --log-y --title "Fig. 10: receptance, 25 bays, mid-section" \
    --x-label "f [Hz]" --y-label "|H| [m/N]" --out "$OUT/fig/fig10-receptance" \
    "$OUT/runs/fig10-modal/frf.csv=modal, Timoshenko rail, static correction" \
    "$OUT/runs/fig10-plain/frf.csv=modal, Timoshenko rail, plain (the paper's)" \
    "$OUT/runs/fig10-euler/frf.csv=modal, shear-stiff rail" \
    "$OUT/runs/fig10-fe/frf.csv=FE, 64 elements per bay"

echo "== the default track (51 sleepers, 32.5 m), mid-bay in the middle: modal vs FE"
X0=16.575
for n in 90 240; do
    $RM frf --x-m $X0 --rail-modes $n --method modal --out "$OUT/runs/frf-default-modal-$n" --quiet
done
$RM frf "$OUT/scenarios/bays50-plain.toml" --x-m $X0 --method modal --out "$OUT/runs/frf-default-plain-90" --quiet
$RM frf --x-m $X0 --method fe --elements-per-bay 64 --out "$OUT/runs/frf-default-fe" --quiet
$PLOT --x f_hz --y abs_m_per_n --log-y --title "receptance, default track, mid-bay" \
    --x-label "f [Hz]" --y-label "|H| [m/N]" --out "$OUT/fig/receptance-default" \
    "$OUT/runs/frf-default-modal-90/frf.csv=modal, 90 rail modes" \
    "$OUT/runs/frf-default-modal-240/frf.csv=modal, 240 rail modes" \
    "$OUT/runs/frf-default-plain-90/frf.csv=plain modal, 90 rail modes" \
    "$OUT/runs/frf-default-fe/frf.csv=FE, 64 elements per bay"

echo "== Fig. 11: undamped 3-bay track, 0.65/sqrt(2) m from the second sleeper"
X11=$(python3 -c "print(0.65 + 0.65 / 2 ** 0.5)")
for n in 4 10; do
    $RM frf "$OUT/scenarios/bays3-undamped.toml" --x-m "$X11" --rail-modes $n --method modal \
        --out "$OUT/runs/fig11-modal-$n"
done
$RM frf "$OUT/scenarios/bays3-undamped.toml" --x-m "$X11" --method fe --out "$OUT/runs/fig11-fe"
$PLOT --x f_hz --y abs_m_per_n --log-y --title "Fig. 11: undamped 3-bay track" \
    --x-label "f [Hz]" --y-label "|H| [m/N]" --out "$OUT/fig/fig11-truncation" \
    "$OUT/runs/fig11-modal-4/frf.csv=4 rail modes" "$OUT/runs/fig11-modal-10/frf.csv=10 rail modes" \
    "$OUT/runs/fig11-fe/frf.csv=FE"

echo "== Fig. 12: rail modes needed (the paper's plain modal rail, and with the static correction)"
for v in plain corrected; do
    mkdir -p "$OUT/runs/fig12-$v"
    scenario=""; [ $v = plain ] && scenario="$OUT/scenarios/bays50-plain.toml"
    $RM modes-needed $scenario --bays 3,5,10,15,20,25,30,40,50 --fmax-hz 1000,2000,3000,4000 \
        --tolerance-pct 2 --out "$OUT/runs/fig12-$v" --quiet | tee "$OUT/runs/fig12-$v/table.txt"
    for f in "$OUT/runs/fig12-$v/"*.svg "$OUT/runs/fig12-$v/"*.png; do
        [ -f "$f" ] && cp "$f" "$OUT/fig/fig12-$v-$(basename "$f")"
    done
done

echo "== Fig. 13: contact force, rounded flat and corrugation, several speeds (railmodal study)"
# The rounded flat: one study of 2 speeds x 2 track models, the strike over the middle
# sleeper, each run past one passage with its history kept (runs/run-NNNN, in the study's
# order: the model outermost, then speed). results.csv has the peaks, the figure the histories.
cat > "$OUT/scenarios/fig13-flat-study.toml" <<'TOML'
[grid]
speed_kmh = [50, 100]
strike_phase = [0.0]
model = ["modal", "fe"]
[[grid.flat]]
kind = "rounded"
length_m = [0.15]
depth_m = [2.15e-3]
[output]
keep_histories = true
TOML
# The corrugation: a base scenario with it and no flat (a run without a flat is the base
# scenario's whole run, here over the corrugated 14-20 m).
cat > "$OUT/scenarios/fig13-corrugation.toml" <<'TOML'
[irregularity.flat]
kind = "none"
[[irregularity.corrugation]]
wavelength_m = 0.05
amplitude_m = 50e-6
from_m = 14.0
to_m = 20.0
TOML
cat > "$OUT/scenarios/fig13-corrugation-study.toml" <<'TOML'
base = "fig13-corrugation.toml"
[grid]
speed_kmh = [50, 100]
[output]
keep_histories = true
TOML
rm -rf "$OUT/runs/fig13-flat" "$OUT/runs/fig13-corrugation"
$RM study "$OUT/scenarios/fig13-flat-study.toml" --out "$OUT/runs/fig13-flat" --quiet
$RM study "$OUT/scenarios/fig13-corrugation-study.toml" --out "$OUT/runs/fig13-corrugation" --quiet
F13=$OUT/runs/fig13-flat/runs
C13=$OUT/runs/fig13-corrugation/runs
$PLOT --x x_m_1 --y force_n_1 --y-scale 1e-3 --x-min 15.5 --x-max 17.5 \
    --title "Fig. 13: rounded flat 150 mm x 2.15 mm" --x-label "wheel position [m]" \
    --y-label "contact force [kN]" --out "$OUT/fig/fig13-flat" \
    "$F13/run-0001/history.csv=50 km/h, modal" "$F13/run-0003/history.csv=50 km/h, FE" \
    "$F13/run-0002/history.csv=100 km/h, modal" "$F13/run-0004/history.csv=100 km/h, FE"
$PLOT --x x_m_1 --y force_n_1 --y-scale 1e-3 --x-min 13.5 --x-max 20.5 \
    --title "Fig. 13: corrugation 50 mm, 50 um peak to peak" --x-label "wheel position [m]" \
    --y-label "contact force [kN]" --out "$OUT/fig/fig13-corrugation" \
    "$C13/run-0001/history.csv=50 km/h" \
    "$C13/run-0002/history.csv=100 km/h"

echo "== validation.md"
python3 scripts/validation_table.py "$OUT" > "$OUT/validation.md"
if [ $UPDATE_DOCS = yes ]; then
    cp "$OUT/validation.md" docs/validation.md
    echo "figures in $OUT/fig, numbers in $OUT/validation.md, copied to docs/validation.md"
else
    echo "figures in $OUT/fig, numbers in $OUT/validation.md (--update-docs copies them to docs/)"
fi
