"""Why coal: depth accuracy and speed of coal vs python-fcl on the HERI II fingertip meshes.

Run:  EEGRASP_SHARED=../shared PYTHONPATH=. python benchmarks/bench_collision.py

Poses: 2000 random rotations of SFP1_2 around LFP2_3 with centres jittered by 4 mm (most overlap).
Ground truth for convex hulls: the exact penetration depth = distance from the origin to the
boundary of the Minkowski difference (scipy ConvexHull), computed on a subset. python-fcl is
optional (not a project dependency); its rows are skipped when it is not installed.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
SHARED = Path(os.environ.get("EEGRASP_SHARED", REPO.parent / "shared"))
MESHES = SHARED / "reference" / "rosee" / "configs" / "meshes" / "heri_II"


def main() -> None:
    """Print timings (µs per query) and depth errors against the exact Minkowski depth."""
    import coal

    from eegrasp.hand.collision import _bvh, _mesh_solid, _transform
    from eegrasp.hand.geometry import read_stl

    va, fa = read_stl(MESHES / "LFP2_3.STL")
    vb, fb = read_stl(MESHES / "SFP1_2.STL")
    ca, ma, ha = _mesh_solid(va, fa)
    cb, mb, hb = _mesh_solid(vb, fb)
    ma, mb = _bvh(va, fa), _bvh(vb, fb)  # OBBRSS
    oa_, ob_ = _bvh(va, fa, "OBB"), _bvh(vb, fb, "OBB")  # what the backend uses for the contact test
    rng = np.random.default_rng(0)
    n = 2000
    Ts = []
    for k in range(n):
        T = np.eye(4)
        T[:3, :3] = Rotation.random(random_state=k).as_matrix()
        T[:3, 3] = va.mean(axis=0) - T[:3, :3] @ vb.mean(axis=0) + rng.normal(0, 0.004, 3)
        Ts.append(T)
    eye = coal.Transform3s()

    def timed(fn, label):
        t = time.perf_counter()
        out = [fn(T) for T in Ts]
        print(f"  {label:<46}{(time.perf_counter() - t) / n * 1e6:>8.1f} µs/query")
        return out

    print(f"HERI II tips: {len(va)} vertices, {len(fa)} faces; hull {len(ha)} vertices; {n} poses")
    req = coal.CollisionRequest()
    req.enable_contact = True
    req.num_max_contacts = 1
    reqb = coal.CollisionRequest()
    reqb.enable_contact = False

    def coal_hull(T):
        r = coal.CollisionResult()
        return -r.getContact(0).penetration_depth if coal.collide(ca, eye, cb, _transform(T), req, r) else None

    def coal_mesh_bool(T):
        return coal.collide(ma, eye, mb, _transform(T), reqb, coal.CollisionResult())

    def coal_mesh_bool_obb(T):
        return coal.collide(oa_, eye, ob_, _transform(T), reqb, coal.CollisionResult())

    def coal_mesh_depth(T):
        r = coal.CollisionResult()
        rq = coal.CollisionRequest()
        rq.enable_contact = True
        rq.num_max_contacts = 100000
        if not coal.collide(ma, eye, mb, _transform(T), rq, r):
            return None
        return max(-c.penetration_depth for c in r.getContacts())

    print("coal")
    d_coal = timed(coal_hull, "hull–hull EPA depth")
    timed(coal_mesh_bool, "mesh–mesh BVH boolean (OBBRSS)")
    timed(coal_mesh_bool_obb, "mesh–mesh BVH boolean (OBB)")
    d_cmesh = timed(coal_mesh_depth, "mesh–mesh BVH all contacts (max depth)")
    try:
        import fcl
    except ImportError:
        fcl = None
        print("python-fcl not installed: skipped")
    d_fcl = d_fmesh = None
    if fcl is not None:
        def fhull(v):
            h = ConvexHull(v)
            faces = np.hstack([np.full((len(h.simplices), 1), 3), h.simplices]).ravel()
            return fcl.Convex(v, len(h.simplices), faces)

        oa, ob = fcl.CollisionObject(fhull(ha)), fcl.CollisionObject(fhull(hb))
        ba = fcl.BVHModel()
        ba.beginModel(len(va), len(fa))
        ba.addSubModel(va, fa)
        ba.endModel()
        bb = fcl.BVHModel()
        bb.beginModel(len(vb), len(fb))
        bb.addSubModel(vb, fb)
        bb.endModel()
        oma, omb = fcl.CollisionObject(ba), fcl.CollisionObject(bb)

        def fcl_hull(T):
            ob.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
            r = fcl.CollisionResult()
            return r.contacts[0].penetration_depth if fcl.collide(oa, ob, fcl.CollisionRequest(enable_contact=True),
                                                                  r) else None

        def fcl_mesh_bool(T):
            omb.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
            return fcl.collide(oma, omb, fcl.CollisionRequest(), fcl.CollisionResult())

        def fcl_mesh_depth(T):
            omb.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
            r = fcl.CollisionResult()
            if not fcl.collide(oma, omb, fcl.CollisionRequest(num_max_contacts=100000, enable_contact=True), r):
                return None
            return max(c.penetration_depth for c in r.contacts)

        print("python-fcl")
        d_fcl = timed(fcl_hull, "hull–hull EPA depth (libccd)")
        timed(fcl_mesh_bool, "mesh–mesh BVH boolean")
        d_fmesh = timed(fcl_mesh_depth, "mesh–mesh BVH all contacts (max depth)")

    idx = [k for k in range(n) if d_coal[k] is not None][:150]
    exact = []
    for k in idx:
        T = Ts[k]
        D = (ha[:, None, :] - (hb @ T[:3, :3].T + T[:3, 3])[None, :, :]).reshape(-1, 3)
        exact.append(float(np.min(-ConvexHull(D).equations[:, 3])))
    exact_a = np.array(exact)

    def report(label, vals):
        v = np.array([vals[k] if vals[k] is not None else np.nan for k in idx])
        rel = np.abs(v - exact_a) / exact_a
        print(f"  {label:<46} median rel err {np.nanmedian(rel):.1e}, max {np.nanmax(rel):.1e}")

    print(f"depth vs exact Minkowski depth on {len(idx)} overlapping poses (median exact {np.median(exact_a):.4f} m)")
    report("coal hull EPA", d_coal)
    report("coal mesh BVH (triangle contacts)", d_cmesh)
    if d_fcl is not None and d_fmesh is not None:
        report("fcl hull EPA (libccd)", d_fcl)
        report("fcl mesh BVH (triangle contacts)", d_fmesh)


if __name__ == "__main__":
    main()
