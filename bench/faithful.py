"""Faithfulness of the deviation meshing: per configuration MESH:K:METRIC (comma-separated
argument), the output vertex count V and symmetric Hausdorff distance H (% of the diagonal,
`vsamesh eval --samples 200000`) of `--chord-criterion deviation` (1 %) and of the paper's
criterion, and of meshoptimizer's QEM simplifier at the deviation output's V. One JSON line
per configuration on stdout (bench/faithful.jsonl holds the run quoted in the README).

Usage: python bench/faithful.py fandisk:50:l21,armadillo:200:l2 > out.jsonl
Needs: numpy, trimesh, meshoptimizer; target/release/vsamesh; ../shared/meshes.
"""
import json, subprocess, sys, os, numpy as np, trimesh, meshoptimizer as mo
from pathlib import Path
REPO = Path(__file__).resolve().parent.parent
BIN = str(REPO / "target/release/vsamesh"); M = str(REPO.parent / "shared/meshes") + "/"
FILES={"fandisk":"fandisk.obj","mech-holes-shark":"mech-holes-shark.off","armadillo":"armadillo.obj","max-planck":"max-planck-decimated.obj","homer":"homer.obj","blade":"blade.off","bunny":"stanford-bunny.obj","dragon":"stanford-dragon.ply"}
def ev(a,b):
    e=subprocess.run([BIN,"eval",a,b,"--json","--samples","200000"],capture_output=True,text=True)
    return json.loads(e.stdout)["hausdorff_relative"]*100
def vs(mesh,k,metric,extra,tag):
    out=os.environ.get("TMPDIR", "/tmp") + f"/sw_{tag}.obj"
    r=subprocess.run([BIN,"approximate",M+FILES[mesh],"-k",str(k),"--metric",metric,"-o",out,"--json","-q","--threads","2"]+extra,capture_output=True,text=True)
    if r.returncode: return {"failed": r.stderr[-200:]}
    j=json.loads(r.stdout); o=j["output"]
    return {"V":o["vertices"],"H":ev(M+FILES[mesh],out),"valid":o["valid"],"mesh_s":j["timings"]["meshing_s"],"total_s":j["timings"]["total_s"]}
def qem(mesh,V):
    t=trimesh.load(M+FILES[mesh],process=False,force="mesh"); v=np.asarray(t.vertices); f=np.asarray(t.faces)
    tf=max(4,2*V); res=None
    for _ in range(2):
        idx=f.astype(np.uint32).ravel(); dest=np.zeros_like(idx)
        n=mo.simplify(dest,idx,v.astype(np.float32),target_index_count=3*int(tf),target_error=1.0)
        tri=dest[:n].reshape(-1,3); used,inv=np.unique(tri,return_inverse=True)
        vo,fo=v[used],inv.reshape(-1,3)
        tf=max(4,int(tf*V/max(1,len(vo))))
    trimesh.Trimesh(vo,fo,process=False).export(os.environ.get("TMPDIR", "/tmp") + "/sw_qem.off")
    return {"V":len(vo),"H":ev(M+FILES[mesh],os.environ.get("TMPDIR", "/tmp") + "/sw_qem.off")}
for c in sys.argv[1].split(","):
    mesh,k,metric=c.split(":")
    row={"mesh":mesh,"k":int(k),"metric":metric}
    row["default"]=vs(mesh,k,metric,["--chord-criterion","deviation"],"d")
    row["paper"]=vs(mesh,k,metric,["--chord-criterion","paper"],"p")
    if "V" in row["default"]:
        row["meshopt"]=qem(mesh,row["default"]["V"])
    print(json.dumps(row),flush=True)
