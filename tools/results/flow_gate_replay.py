#!/usr/bin/env python3
"""Replays a run with the per-frame flow gate (sfvo_infer --min-flow-consistency) from its files:
per-frame translation error against the ground truth, the frames with the largest errors and their
consistent-flow shares, and the RPE_t a gate at S = 0.1, 0.3, 0.5 would give if each gated frame
took the previous frame's motion (the odometry's constant velocity; its warm start is not replayed).

    flow_gate_replay.py EST.tum GROUNDTRUTH.tum HEALTH.csv

EuRoC-layout runs (TUM files; the ground truth starts after the first image). Session 35.
"""
import sys, csv, numpy as np
def quat_to_R(qx,qy,qz,qw):
    x,y,z,w=qx,qy,qz,qw
    return np.array([[1-2*(y*y+z*z),2*(x*y-z*w),2*(x*z+y*w)],[2*(x*y+z*w),1-2*(x*x+z*z),2*(y*z-x*w)],[2*(x*z-y*w),2*(y*z+x*w),1-2*(x*x+y*y)]])
def load(p):
    out={}
    for l in open(p):
        if l.startswith('#') or not l.strip(): continue
        v=[float(x) for x in l.split()]
        T=np.eye(4); T[:3,:3]=quat_to_R(*v[4:8]); T[:3,3]=v[1:4]; out[round(v[0],6)]=T
    return out
est, gt, health = sys.argv[1:4]
E=load(est); G=load(gt)
ts=sorted(set(E)&set(G))
rows=list(csv.DictReader(open(health)))
errs=[]
for i in range(1,len(ts)):
    a,b=ts[i-1],ts[i]
    dE=np.linalg.inv(E[a])@E[b]; dG=np.linalg.inv(G[a])@G[b]
    err=np.linalg.inv(dG)@dE
    errs.append(np.linalg.norm(err[:3,3]))
errs=np.array(errs)
# EuRoC's ground truth starts after the first image: errs[j] is the motion into est frame j+2, health row j+1.
off=len(E)-len(ts)
rows=rows[off:]
n=min(len(errs),len(rows)); errs=errs[:n]
fw=np.array([float(r['flow_consistent_fw']) for r in rows][:n])
bw=np.array([float(r['flow_consistent_bw']) for r in rows][:n])
mn=np.minimum(fw,bw)
print('frames',len(errs),'share min(fw,bw) median %.3f p10 %.3f min %.3f'%(np.median(mn),np.percentile(mn,10),mn.min()))
order=np.argsort(-errs)[:8]
for k in order: print('frame %d err %.3f fw %.3f bw %.3f'%(k+1+off,errs[k],fw[k],bw[k]))
print('corr(err, min share) %.2f'%np.corrcoef(errs,mn)[0,1])
# What a pair-level gate would do: frames whose smaller consistent share is below tau keep the
# previous frame's estimated motion (constant velocity), as the odometry does with an unhealthy pair.
def rel(T,a,b): return np.linalg.inv(T[a])@T[b]
for tau in (0.1, 0.3, 0.5):
    e2=[]; prev=None
    for j in range(1,len(ts)):
        a,b=ts[j-1],ts[j]
        dE=rel(E,a,b)
        if j-1<len(mn) and mn[j-1]<tau and prev is not None: dE=prev
        prev=dE
        err=np.linalg.inv(rel(G,a,b))@dE
        e2.append(np.linalg.norm(err[:3,3]))
    e2=np.array(e2[:len(mn)])
    print('tau %.1f gated %d frames: RPE_t rmse %.4f (ungated %.4f), median %.4f, max %.3f'%(tau,(mn<tau).sum(),np.sqrt((e2**2).mean()),np.sqrt((errs**2).mean()),np.median(e2),e2.max()))
