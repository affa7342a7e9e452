"""Exudyn reference: Kane, Ryan & Banerjee (1987) spin-up of a cantilever on a hub.

Independent of flexarm.  Model (Exudyn, geometrically nonlinear ANCF):

* beam: ``ObjectANCFCable2D`` (Bernoulli-Euler, axial strain |r'|-1, material curvature),
  ``ne`` equal elements, L = 10 m, rho*A = 1.2 kg/m, EI = 14000 N m^2, EA = 2.8e7 N,
  full Gauss integration (``useReducedOrderIntegration = 0``), no damping; horizontal plane,
  no gravity; hub radius 0 (clamp on the hub axis); beam straight and at rest at t = 0.
* hub: ``ObjectRigidBody2D`` whose x, y are held at 0 and whose angle follows the prescribed
  theta(t) through ``ObjectConnectorCoordinate`` with ``offsetUserFunction``;
  theta(t) = (Ws/Ts)[t^2/2 + (Ts/2pi)^2 (cos(2 pi t/Ts) - 1)] for t <= Ts,
  theta = Ws Ts/2 + Ws (t - Ts) after; Ts = 15 s.
* clamp: ``ObjectJointGeneric`` between the beam's first node (``MarkerNodeRigid``: position
  and slope angle) and the hub, constraining x, y and the rotation (the slope's length, i.e.
  the axial strain at the root, stays free).
* integrator: generalized-alpha, index-3 constraints, spectral radius 0.95, constant step h,
  full Newton with increment-based stopping (``residualMode = 1``, rel = abs tol
  1e-10), sparse LU (EigenSparse), one thread.

Outputs (hub frame: x along the hub's x axis, y = 90 deg ahead in the rotation sense):
``t, theta, v_tip`` (tip y in the hub frame; negative = lagging), ``u_tip`` (tip x in the
hub frame minus L), ``M_root`` (bending moment EI*kappa at x = 0 from the first element)
and ``M_joint`` (the clamp's reaction torque on the beam), every 0.02 s.

Stored settings (regenerate with ``python tests/reference/exudyn_spinup.py`` from the repo
root, about 80 s on one core; ``--quick`` runs ne = 8, h = 5e-3 per speed and writes
nothing into tests/data):
  Ws = 4, 6, 10 rad/s, t = 0..20 s;
  convergence in elements ne = 8, 16, 32, 64 at h = 2.5e-3 s; in time h = 5e-3, 2.5e-3,
  1.25e-3 s at ne = 32; the stored curve is ne = 32, h = 1.25e-3 s.
Developed with Exudyn 1.13.6 (PyPI wheel), Python 3.11.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import exudyn_common as C  # noqa: E402

import exudyn as exu  # noqa: E402
from exudyn.itemInterface import (  # noqa: E402
    MarkerBodyRigid, MarkerNodeCoordinate, MarkerNodeRigid, NodePoint2DSlope1, NodePointGround,
    NodeRigidBody2D, ObjectANCFCable2D, ObjectConnectorCoordinate, ObjectJointGeneric,
    ObjectRigidBody2D, SensorBody, SensorNode, SensorObject,
)

L = 10.0
RHOA = 1.2
EI = 14000.0
EA = 2.8e7
TS = 15.0


def theta(t: float, ws: float):
    """Prescribed hub angle, rate and acceleration."""
    if t <= TS:
        c = TS / (2 * math.pi)
        w = 2 * math.pi / TS
        th = ws / TS * (t * t / 2 + c * c * (math.cos(w * t) - 1))
        thd = ws / TS * (t - c * math.sin(w * t))
        thdd = ws / TS * (1 - math.cos(w * t))
    else:
        th = ws * TS / 2 + ws * (t - TS)
        thd, thdd = ws, 0.0
    return th, thd, thdd


def run(ws: float, ne: int, h: float, t_end: float = 20.0, rho_inf: float = 0.95,
        tol: float = 1e-10):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()

    le = L / ne
    nodes = [mbs.AddNode(NodePoint2DSlope1(referenceCoordinates=[i * le, 0, 1, 0]))
             for i in range(ne + 1)]
    elems = [mbs.AddObject(ObjectANCFCable2D(
        length=le, massPerLength=RHOA, bendingStiffness=EI,
        axialStiffness=EA, useReducedOrderIntegration=0,
        nodeNumbers=[nodes[i], nodes[i + 1]])) for i in range(ne)]

    # hub: rigid body, position fixed, angle prescribed
    nHub = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[0, 0, 0]))
    oHub = mbs.AddObject(ObjectRigidBody2D(mass=1.0, inertia=1.0, nodeNumber=nHub))
    nG = mbs.AddNode(NodePointGround(referenceCoordinates=[0, 0, 0]))
    mG = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nG, coordinate=0))
    for k in range(2):
        mk = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nHub, coordinate=k))
        mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[mG, mk]))
    mPhi = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nHub, coordinate=2))

    def uf_angle(mbs_, t, itemNumber, lOffset):
        return theta(t, ws)[0]

    def uf_angle_t(mbs_, t, itemNumber, lOffset):
        return theta(t, ws)[1]

    mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[mG, mPhi], offsetUserFunction=uf_angle,
                                            offsetUserFunction_t=uf_angle_t))

    # clamp: beam root node rigidly attached (x, y, rotation) to the hub
    mRoot = mbs.AddMarker(MarkerNodeRigid(nodeNumber=nodes[0]))
    mHub = mbs.AddMarker(MarkerBodyRigid(bodyNumber=oHub, localPosition=[0, 0, 0]))
    oClamp = mbs.AddObject(ObjectJointGeneric(markerNumbers=[mHub, mRoot],
                                              constrainedAxes=[1, 1, 0, 0, 0, 1]))

    sTip = mbs.AddSensor(SensorNode(nodeNumber=nodes[-1], storeInternal=True,
                                    outputVariableType=exu.OutputVariableType.Position))
    sHub = mbs.AddSensor(SensorNode(nodeNumber=nHub, storeInternal=True,
                                    outputVariableType=exu.OutputVariableType.Coordinates))
    sM = mbs.AddSensor(SensorBody(bodyNumber=elems[0], localPosition=[0, 0, 0], storeInternal=True,
                                  outputVariableType=exu.OutputVariableType.TorqueLocal))
    sJ = mbs.AddSensor(SensorObject(objectNumber=oClamp, storeInternal=True,
                                    outputVariableType=exu.OutputVariableType.TorqueLocal))
    mbs.Assemble()

    settings = C.implicit_settings(t_end, h, rho_inf=rho_inf, tol=tol, output_period=h)
    stats = C.solve_dynamic(mbs, settings)

    tip = mbs.GetSensorStoredData(sTip)
    hub = mbs.GetSensorStoredData(sHub)
    t = tip[:, 0]
    th = hub[:, 3]
    x, y = tip[:, 1], tip[:, 2]
    c, s = np.cos(th), np.sin(th)
    u_tip = c * x + s * y - L
    v_tip = -s * x + c * y
    m_root = mbs.GetSensorStoredData(sM)[:, 1]
    m_joint = mbs.GetSensorStoredData(sJ)[:, -1]
    th_exact = np.array([theta(tt, ws)[0] for tt in t])
    stats["max_hub_angle_error"] = float(np.max(np.abs(th - th_exact)))
    return dict(t=t, theta=th, v_tip=v_tip, u_tip=u_tip, m_root=m_root, m_joint=m_joint,
                stats=stats)


def summary(r):
    vp, tp = C.peak_abs(r["t"], r["v_tip"])
    return {"peak_abs_v_tip": vp, "t_peak": tp, "v_tip_end": float(r["v_tip"][-1]),
            "min_u_tip": float(np.min(r["u_tip"])),
            "peak_abs_M_root": C.peak_abs(r["t"], r["m_root"])[0],
            "peak_abs_M_joint": C.peak_abs(r["t"], r["m_joint"])[0]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="one coarse run per speed, no files")
    ap.add_argument("--speeds", type=float, nargs="*", default=[4.0, 6.0, 10.0])
    ap.add_argument("--t-end", type=float, default=20.0)
    args = ap.parse_args(argv)

    if args.quick:
        for ws in args.speeds:
            r = run(ws, 8, 5e-3, args.t_end)
            print(ws, summary(r), r["stats"])
        return

    ne_list = [8, 16, 32, 64]
    h_el = 2.5e-3
    h_list = [5e-3, 2.5e-3, 1.25e-3]
    ne_fine = 32
    out_dt = 0.02
    meta_all = {}
    for ws in args.speeds:
        runs = {}
        for ne in ne_list:
            runs[(ne, h_el)] = run(ws, ne, h_el, args.t_end)
        for h in h_list:
            if (ne_fine, h) not in runs:
                runs[(ne_fine, h)] = run(ws, ne_fine, h, args.t_end)
        table = []
        for (ne, h), r in sorted(runs.items()):
            row = {"ne": ne, "h": h, **summary(r), **r["stats"]}
            table.append(row)
            print(f"Ws={ws} ne={ne} h={h}: peak|v|={row['peak_abs_v_tip']:.6f} at "
                  f"{row['t_peak']:.3f}s, wall {row['wall_time_s']} s", flush=True)
        best = runs[(ne_fine, min(h_list))]
        pk = lambda k: summary(runs[k])["peak_abs_v_tip"]  # noqa: E731
        # element convergence at h_el (order observed from 8/16/32), time convergence at ne_fine
        ext_e, err_e, p_e = C.richardson([L / n for n in ne_list], [pk((n, h_el)) for n in ne_list],
                                         order=2.0)
        ext_t, err_t, p_t = C.richardson(h_list, [pk((ne_fine, h)) for h in h_list], order=2.0)
        diff_e = abs(pk((ne_fine, h_el)) - pk((ne_list[-2], h_el)))
        diff_t = abs(pk((ne_fine, h_list[-1])) - pk((ne_fine, h_list[-2])))
        est = max(err_e, diff_e / 3) + max(err_t, diff_t / 3)
        tt = np.arange(0.0, args.t_end + 1e-9, out_dt)
        cols = [tt] + [C.resample(best["t"], best[k], tt)
                       for k in ("theta", "v_tip", "u_tip", "m_root", "m_joint")]
        tag = f"spinup_ws{int(ws)}"
        C.write_csv(C.DATA_DIR / f"{tag}.csv",
                    ["t_s", "theta_rad", "v_tip_m", "u_tip_m", "M_root_Nm", "M_joint_Nm"], cols)
        meta = {
            "case": "Kane-Ryan-Banerjee spin-up, Exudyn ANCF cable reference",
            "file": f"{tag}.csv", "Ws_rad_s": ws, "Ts_s": TS, "t_end_s": args.t_end,
            "beam": {"L_m": L, "rhoA_kg_m": RHOA, "EI_Nm2": EI, "EA_N": EA, "hub_radius_m": 0.0},
            "stored_run": {"ne": ne_fine, "h_s": min(h_list), "output_dt_s": out_dt},
            "integrator": {"type": "generalized-alpha (index 3)", "spectral_radius": 0.95,
                           "residualMode": 1, "newton_tol_rel_abs": 1e-10, "max_iterations": 25,
                           "linear_solver": "EigenSparse", "threads": 1},
            "exudyn_version": C.exudyn_version(),
            "peak_abs_v_tip_m": pk((ne_fine, min(h_list))),
            "peak_abs_v_tip_extrapolated_m": {"elements_order2": ext_e, "time_order2": ext_t,
                                              "observed_order_elements": p_e,
                                              "observed_order_time": p_t},
            "recommended_peak_abs_v_tip_m": ext_t,
            "peak_abs_v_tip_estimated_error_m": est,
            "peak_abs_v_tip_estimated_rel_error": est / pk((ne_fine, min(h_list))),
            "error_estimate": "est = max(|Richardson_ne - value(ne32, h=2.5e-3)|, |ne32 - ne16|/3) "
                              "+ max(|Richardson_h - value(h=1.25e-3)|, |h1.25e-3 - h2.5e-3|/3); "
                              "recommended = order-2 Richardson in h at ne = 32",
            "note": "M_joint (clamp reaction torque) is the accurate root bending moment; "
                    "M_root (EI*kappa of the root element at x = 0) converges only slowly "
                    "in ne (about first order) and has the opposite sign",
            "convergence_table": table,
            "columns": {"t_s": "time", "theta_rad": "hub angle (Exudyn, = prescribed)",
                        "v_tip_m": "tip transverse deflection in the hub frame (neg. = lagging)",
                        "u_tip_m": "tip axial displacement in the hub frame (x_tip - L)",
                        "M_root_Nm": "bending moment EI*kappa at x=0 from the root element",
                        "M_joint_Nm": "clamp reaction torque on the beam (sign as Exudyn)"},
        }
        C.write_json(C.DATA_DIR / f"{tag}.json", meta)
        meta_all[ws] = meta
    return meta_all


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"total wall time {time.perf_counter() - t0:.1f} s")
