#!/usr/bin/env python3
"""Tsit5's default tolerances against a tight run (issue 11; docs/user-guide.md, "Known
problems"): one passage of a flat striking over a sleeper and mid-bay, rounded (150 x 2.15 mm)
and fresh (92.7 mm, Hertz contact) flats, 30/100/150 km/h, wheelset (51 sleepers) and car (101),
each with the old default atol 1e-9, the default 1e-11 and rtol 1e-10 / atol 1e-14; prints
the peak's deviation from the tight run and the step counts (about 2 min on 2 cores).

Usage: python3 scripts/tsit5_tolerance_sweep.py OUT   (needs cargo build --release -p railmodal)
"""
import concurrent.futures as cf
import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
B = str(ROOT / "target" / "release" / "railmodal")
OUT = Path(sys.argv[1])
OUT.mkdir(parents=True, exist_ok=True)
TOLS = {"old": ("1e-6", "1e-9"), "new": ("1e-6", "1e-11"), "ref": ("1e-10", "1e-14")}
base = subprocess.run([B, "scenario", "--default"], capture_output=True, text=True, check=True).stdout
base = re.sub(r"(?m)^rtol = [^ ]+ ( *# tsit5)", r"rtol = RTOL \1", base)
base = re.sub(r"(?m)^atol = [^ ]+ ( *# tsit5)", r"atol = ATOL \1", base)
def scen(veh,tol):
    p=OUT / f"s-{veh}-{tol}.toml"
    s=base.replace("RTOL", TOLS[tol][0]).replace("ATOL", TOLS[tol][1])
    if veh=="car":
        s=re.sub(r'(?m)^sleepers = \d+','sleepers = 101',s); s=re.sub(r'(?m)^kind = "wheelset"','kind = "car"',s)
        s=re.sub(r"(?m)^rail_seat_sleepers = \[\d+\]", "rail_seat_sleepers = [48]", s)
    p.write_text(s); return str(p)
def run(case):
    veh,flat,phase,v,tol=case
    sl=15 if veh=="wheelset" else 47
    x=(sl+phase)*0.65
    out=str(OUT / f"r-{veh}-{flat}-{phase}-{v}-{tol}")
    args=[B,"simulate",scen(veh,tol),"--integrator","tsit5","--flat",flat,"--flat-position-m",f"{x:.4f}",
          "--start-m",f"{x-2.275:.4f}","--to-m",f"{x+1.075:.4f}","--speed-kmh",str(v),"--out",out,"--quiet"]
    args+= ["--flat-length-m","0.15","--flat-depth-m","0.00215"] if flat=="rounded" else ["--flat-length-m","0.0927"]
    r=subprocess.run(args,capture_output=True,text=True)
    if r.returncode: return case,None
    d=json.load(open(out+"/summary.json")); return case,(d["peak_contact_force_n"][0],d["steps"])
cases=[(veh,flat,ph,v,tol) for veh in ["wheelset","car"] for flat in ["rounded","fresh"] for ph in [0.0,0.5] for v in [30,100,150] for tol in TOLS]
for t in TOLS:
    for veh in ["wheelset","car"]: scen(veh,t)
res={}
with cf.ThreadPoolExecutor(2) as ex:
    for case,r in ex.map(run,cases): res[case]=r
worst={"old":0,"new":0}
for veh in ["wheelset","car"]:
  for flat in ["rounded","fresh"]:
    for ph in [0.0,0.5]:
      for v in [30,100,150]:
        r={t:res[(veh,flat,ph,v,t)] for t in TOLS}
        if any(x is None for x in r.values()): print(veh,flat,ph,v,"FAILED",r); continue
        ref=r["ref"][0]; d={t:100*(r[t][0]/ref-1) for t in ["old","new"]}
        for t in d: worst[t]=max(worst[t],abs(d[t]))
        print(f"{veh:8s} {flat:7s} phase {ph:3.1f} {v:3d} km/h  ref {ref/1e3:7.2f} kN  old {d['old']:+.3f} %  new {d['new']:+.3f} %  steps old {r['old'][1]} new {r['new'][1]} ref {r['ref'][1]}")
print("worst |peak dev| old %.3f %%, new %.3f %%"%(worst["old"],worst["new"]))
