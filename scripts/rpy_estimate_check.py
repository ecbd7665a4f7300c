#!/usr/bin/env python3
"""How honest the error estimate is with hydrodynamic interactions (RPY,
radius 0.03): for each scene, a reference from raw runs at 161 and 321
beads (400 steps per cycle) and 161 beads at 800, extrapolated in n and dt
at second order, then tolerance-driven solves at 1e-2 and 1e-3, each
printed with its estimated error, its true error against the reference and
their ratio (docs/numerics.md, "Hydrodynamics"). Raw runs are cached in
/tmp between invocations; the references take about 20 minutes on 2 cores.

    cargo build --release && python3 scripts/rpy_estimate_check.py [heave_sp4 heave_sp8 torque60_sp4]
"""
import json, subprocess, sys, time
import pathlib
BIN=str(pathlib.Path(__file__).resolve().parent.parent/'target/release/filament')
import os
CACHE='/tmp/filament-rpy-estimate-cache.json'
cache=json.load(open(CACHE)) if os.path.exists(CACHE) else {}
def run(spec):
    key=json.dumps(spec,sort_keys=True)
    if key in cache and spec.get('error_estimate') is False: return cache[key]
    t=time.time()
    p=subprocess.run([BIN,'run','-'],input=json.dumps(spec),capture_output=True,text=True)
    if p.returncode: raise SystemExit(p.stderr)
    d=json.loads(p.stdout); d['_wall']=time.time()-t
    if spec.get('error_estimate') is False:
        cache[key]={'cycle_averages':d['cycle_averages'],'_wall':d['_wall']}; json.dump(cache,open(CACHE,'w'))
    return d
scenes={
 'heave_sp4':{"drive":{"kind":"heave","amplitude":0.1},"sp":4.0},
 'heave_sp8':{"drive":{"kind":"heave","amplitude":0.1},"sp":8.0},
 'torque60_sp4':{"drive":{"kind":"torque","max_angle_deg":60.0},"sp":4.0},
}
which=sys.argv[1:] or list(scenes)
out={}
for name in which:
    base=dict(scenes[name]); base["hydrodynamics"]={"model":"rpy","radius":0.03}
    res={}
    for (n,s) in [(161,400),(321,400),(161,800)]:
        sp=dict(base, beads=n, steps_per_cycle=s, error_estimate=False, tolerance=1e-7, cycles=60)
        d=run(sp); res[f'{n}_{s}']={k:d['cycle_averages'][k] for k in ('velocity','power','efficiency')}
        res[f'{n}_{s}']['wall']=d['_wall']
        print(name,n,s,res[f'{n}_{s}'],flush=True)
    ref={}
    for k in ('velocity','power','efficiency'):
        a=res['161_400'][k]; b=res['321_400'][k]; c=res['161_800'][k]
        ref[k]=b+(b-a)/3+(c-a)/3
        ref[k+'_spread']=abs(b-a)/3+abs(c-a)/3
    for tol in (1e-2,1e-3):
        d=run(dict(base, tolerance=tol))
        est=d['error_estimate']
        row={'tol':tol,'res':d['resolution'],'wall':d['_wall']}
        for k in ('velocity','power','efficiency'):
            v=d['cycle_averages'][k]; true=abs(v-ref[k])
            row[k]=(v, est[k], true, est[k]/true if true else None)
        print(name, json.dumps(row), flush=True)
        res[f'tol{tol}']=row
    res['ref']=ref
    out[name]=res
json.dump(out,sys.stdout,indent=1)
