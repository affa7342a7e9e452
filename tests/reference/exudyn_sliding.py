"""Exudyn reference: an elastic bar sliding through a (rotating) hub clamp.

Independent of flexarm.  There is no variable-length beam element in Exudyn, so the whole
bar (total length Lt) is modelled Lagrangian with ``ne`` equal ``ObjectANCFCable2D``
elements (geometrically nonlinear Bernoulli-Euler ANCF cable) and passes through the hub:

* hub: ``ObjectRigidBody2D`` at the origin whose x, y are held at 0 and whose angle follows
  theta(t) (``ObjectConnectorCoordinate`` with ``offsetUserFunction``).
* clamp: ``ObjectJointSliding2D`` between the hub (``MarkerBodyRigid``) and the bar, with
  ``constrainRotation=True`` (the bar's slope at the sliding point is kept along the hub's
  x axis) and zero axial force: the bar point at the hub and the slope there are
  constrained, the sliding coordinate s (material coordinate of the clamp point, measured
  from the bar's inner end) is a free algebraic unknown.
* drive ("carriage"): a rigid body whose position R(theta) [L(t) - Lt, 0] and angle theta(t)
  are prescribed, joined to the bar's inner-end node by ``ObjectJointGeneric``
  (x, y, rotation).  The part behind the hub is thus held straight and along the hub axis
  at both of its ends (the paper's rigid tail); the free part 0 <= x <= L(t) is a
  cantilever whose material length outside the hub is Lt - s.
* integrator: generalized-alpha, index-3 constraints, spectral radius 0.95, constant step
  h, full Newton with increment-based stopping (``residualMode = 1``, rel = abs tol
  1e-10), sparse LU (EigenSparse), one thread.

Beam: Lt = 3.657 m, rho = 4.015 kg/m, EI = 756.65 N m^2, EA = E A = 70e9 * 1.451e-3 N;
horizontal plane, no gravity, no damping.

Case ``deploy`` (paper's deploying beam): hub fixed (theta = 0); L(t) = 1.8 + 0.5 t,
t = 0..3.6 s.  Initial state: static equilibrium (Exudyn static solve of the full model)
under a transverse tip force P scaled so that the tip deflection is D = -0.005 m (the
linear shape x^2 (3 L0 - x) D / (2 L0^3)); the force is removed at t = 0.  Initial
velocity of every material point: 0.5 m/s along the hub axis, zero transverse
(``--ic ak96`` instead gives the material points the transverse velocity that
flexarm's q_dot(0) = 0 convention implies in the continuum limit,
w(x) = (Ldot/L0) [-v(x)/2 + (L0 - x) v'(x)], see README.md).
Case ``retract`` (rotating retraction): theta = 0.785 t from t = 0, L(t) = 3.0 - 0.2 t,
t = 0..5 s; straight bar; every material point starts with the velocity of the rotating
frame plus -0.2 m/s along the bar (zero velocity relative to the rotating frame).

Outputs every 0.005 s: t, L(t) (prescribed), L_fe = Lt - s (free material length in the
FE model), hub angle, v_tip (tip position component along the hub's y axis) and u_tip
(tip x in the hub frame minus L(t)).

Accuracy: the clamp sits inside elements and the cubic ANCF interpolation cannot carry the
curvature jump at the clamp, so the error is first order in the element length; results of
ne = 64 .. 512 are Richardson-extrapolated (order 1) in the metadata.

Stored settings (regenerate from the repo root with
``python tests/reference/exudyn_sliding.py`` (both cases, about 12 min on one core) and
``python tests/reference/exudyn_sliding.py --case deploy --ic ak96 --ne 128 256 512
--h-check 5e-4`` (about 4 min); ``--quick`` runs ne = 32, h = 2e-3 only and writes nothing;
``--reuse`` rebuilds the CSV/JSON from raw runs cached in /tmp/exudyn_sliding_cache):
  deploy:  ne = 64, 128, 256, 512 at h = 2.5e-4 s; time-step check at ne = 128 with
           h = 1e-3, 5e-4 s;
  retract: ne = 64, 128, 256, 512, 1024 at h = 5e-4 s; time-step check at ne = 128 with
           h = 1e-3, 2.5e-4 s.
The CSV holds every mesh's v_tip (columns v_tip_ne64_m ...) plus the pointwise order-1
Richardson curve of the two finest meshes (v_tip_extrap_m); L_fe_m, theta_rad and u_tip_m
are from the finest mesh.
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
    Force, MarkerBodyCable2DCoordinates, MarkerBodyRigid, MarkerNodeCoordinate, MarkerNodePosition,
    MarkerNodeRigid, NodeGenericData, NodePoint2DSlope1, NodePointGround, NodeRigidBody2D,
    ObjectANCFCable2D, ObjectConnectorCoordinate, ObjectJointGeneric, ObjectJointSliding2D,
    ObjectRigidBody2D, SensorNode, SensorObject,
)

LT = 3.657
RHO = 4.015
EI = 756.65
EA = 70e9 * 1.451e-3

CASES = {
    # L0, Ldot, omega (constant hub rate), t_end, tip deflection D at t = 0
    "deploy": dict(L0=1.8, Ldot=0.5, omega=0.0, t_end=3.6, D=-0.005),
    "retract": dict(L0=3.0, Ldot=-0.2, omega=0.785, t_end=5.0, D=0.0),
}


def static_shape(x, L0, D):
    """Linear static cantilever shape under a tip force, tip deflection D, and its slope."""
    v = x * x * (3 * L0 - x) * D / (2 * L0 ** 3)
    dv = x * (6 * L0 - 3 * x) * D / (2 * L0 ** 3)
    return v, dv


CACHE = Path("/tmp/exudyn_sliding_cache")  # raw runs, so that the report can be redone


def run_cached(case, ne, h, ic, reuse):
    f = CACHE / f"{case}_{ic}_{ne}_{h:g}.npz"
    if reuse and f.exists():
        d = np.load(f, allow_pickle=True)
        return {k: (d[k].item() if k == "info" else d[k]) for k in d.files}
    r = run(case, ne, h, ic=ic)
    CACHE.mkdir(exist_ok=True)
    np.savez(f, **r)
    return r


def run(case: str, ne: int, h: float, *, ic: str = "material", rho_inf: float = 0.95,
        tol: float = 1e-10, t_end: float | None = None):
    p = CASES[case]
    L0, Ld, om = p["L0"], p["Ldot"], p["omega"]
    t_end = p["t_end"] if t_end is None else t_end
    D = p["D"]

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    le = LT / ne
    x0 = L0 - LT  # inner end in the hub frame at t = 0
    nodes = [mbs.AddNode(NodePoint2DSlope1(referenceCoordinates=[x0 + i * le, 0, 1, 0]))
             for i in range(ne + 1)]
    elems = [mbs.AddObject(ObjectANCFCable2D(
        length=le, massPerLength=RHO, bendingStiffness=EI, axialStiffness=EA,
        useReducedOrderIntegration=0, nodeNumbers=[nodes[i], nodes[i + 1]])) for i in range(ne)]

    frozen = {"on": False}  # True during the static pre-load: drives held at their t=0 values

    def tt(t):
        return 0.0 if frozen["on"] else t

    def th(t):
        return om * tt(t)

    def xc(t):  # carriage (inner end) position along the hub axis
        return x0 + Ld * tt(t)

    nG = mbs.AddNode(NodePointGround(referenceCoordinates=[0, 0, 0]))
    mG = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nG, coordinate=0))

    def prescribe(node, k, f, f_t):
        mk = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=k))
        mbs.AddObject(ObjectConnectorCoordinate(
            markerNumbers=[mG, mk], offsetUserFunction=lambda m, t, i, o: f(t),
            offsetUserFunction_t=lambda m, t, i, o: f_t(t)))

    # hub
    nHub = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[0, 0, 0], initialVelocities=[0, 0, om]))
    oHub = mbs.AddObject(ObjectRigidBody2D(mass=1.0, inertia=1.0, nodeNumber=nHub))
    prescribe(nHub, 0, lambda t: 0.0, lambda t: 0.0)
    prescribe(nHub, 1, lambda t: 0.0, lambda t: 0.0)
    prescribe(nHub, 2, th, lambda t: om)

    # carriage at the inner end (node coordinates are displacements from [x0, 0, 0])
    nCar = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[x0, 0, 0],
                                       initialVelocities=[Ld, om * x0, om]))
    oCar = mbs.AddObject(ObjectRigidBody2D(mass=1.0, inertia=1.0, nodeNumber=nCar))
    prescribe(nCar, 0, lambda t: xc(t) * math.cos(th(t)) - x0,
              lambda t: Ld * math.cos(th(t)) - om * xc(t) * math.sin(th(t)))
    prescribe(nCar, 1, lambda t: xc(t) * math.sin(th(t)),
              lambda t: Ld * math.sin(th(t)) + om * xc(t) * math.cos(th(t)))
    prescribe(nCar, 2, th, lambda t: om)
    mbs.AddObject(ObjectJointGeneric(
        markerNumbers=[mbs.AddMarker(MarkerBodyRigid(bodyNumber=oCar, localPosition=[0, 0, 0])),
                       mbs.AddMarker(MarkerNodeRigid(nodeNumber=nodes[0]))],
        constrainedAxes=[1, 1, 0, 0, 0, 1]))

    # sliding clamp at the hub
    cm = [mbs.AddMarker(MarkerBodyCable2DCoordinates(bodyNumber=e)) for e in elems]
    s0 = LT - L0
    i0 = min(int(s0 / le), ne - 1)
    nData = mbs.AddNode(NodeGenericData(initialCoordinates=[i0, s0], numberOfDataCoordinates=2))
    mHub = mbs.AddMarker(MarkerBodyRigid(bodyNumber=oHub, localPosition=[0, 0, 0]))
    oSl = mbs.AddObject(ObjectJointSliding2D(
        markerNumbers=[mHub, cm[i0]], slidingMarkerNumbers=cm,
        slidingMarkerOffsets=[i * le for i in range(ne)], nodeNumber=nData,
        constrainRotation=True, axialForce=0.0))

    mTip = mbs.AddMarker(MarkerNodePosition(nodeNumber=nodes[-1]))
    lTip = mbs.AddLoad(Force(markerNumber=mTip, loadVector=[0, 0, 0]))

    sTip = mbs.AddSensor(SensorNode(nodeNumber=nodes[-1], storeInternal=True,
                                    outputVariableType=exu.OutputVariableType.Position))
    sHub = mbs.AddSensor(SensorNode(nodeNumber=nHub, storeInternal=True,
                                    outputVariableType=exu.OutputVariableType.Coordinates))
    sS = mbs.AddSensor(SensorObject(objectNumber=oSl, storeInternal=True,
                                    outputVariableType=exu.OutputVariableType.SlidingCoordinate))
    mbs.Assemble()

    info = {"ne": ne, "h": h, "ic": ic}
    sd = mbs.systemData
    if D != 0.0:
        # static pre-load: tip force scaled (linear problem, one correction) to tip deflection D
        frozen["on"] = True
        ss = exu.SimulationSettings()
        ss.staticSolver.verboseMode = 0
        ss.staticSolver.newton.residualMode = 1  # increment-based (residual stalls)
        ss.staticSolver.newton.relativeTolerance = 1e-12
        ss.staticSolver.newton.absoluteTolerance = 1e-12
        ss.staticSolver.numberOfLoadSteps = 1
        ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
        ss.solution.file.write = False
        P = 3 * EI * D / L0 ** 3
        for _ in range(3):
            mbs.SetLoadParameter(lTip, "loadVector", [0, P, 0])
            if not mbs.SolveStatic(ss):
                raise RuntimeError("static pre-load failed")
            y_tip = mbs.GetNodeOutput(nodes[-1], exu.OutputVariableType.Position)[1]
            if abs(y_tip - D) < 1e-12:
                break
            P *= D / y_tip
        info.update(static_tip_force_N=P, static_tip_force_linear_N=3 * EI * D / L0 ** 3,
                    static_tip_deflection_m=float(y_tip))
        q = sd.GetODE2Coordinates(configuration=exu.ConfigurationType.Current)
        sd.SetODE2Coordinates(q, configuration=exu.ConfigurationType.Initial)
        sd.SetAECoordinates(sd.GetAECoordinates(configuration=exu.ConfigurationType.Current),
                            configuration=exu.ConfigurationType.Initial)
        sd.SetDataCoordinates(sd.GetDataCoordinates(configuration=exu.ConfigurationType.Current),
                              configuration=exu.ConfigurationType.Initial)
        mbs.SetLoadParameter(lTip, "loadVector", [0, 0, 0])
        frozen["on"] = False

    # initial velocities of the bar's material points (node positions and slopes)
    qd = np.array(sd.GetODE2Coordinates_t(configuration=exu.ConfigurationType.Initial))
    for n in nodes:
        pos = mbs.GetNodeOutput(n, exu.OutputVariableType.Position,
                                configuration=exu.ConfigurationType.Initial)
        x = pos[0]
        w, dw = 0.0, 0.0
        if ic == "ak96" and D != 0.0 and x > 0:
            v, dv = static_shape(x, L0, D)
            ddv = (6 * L0 - 6 * x) * D / (2 * L0 ** 3)
            w = (Ld / L0) * (-0.5 * v + (L0 - x) * dv)
            dw = (Ld / L0) * (-0.5 * dv - dv + (L0 - x) * ddv)
        # rigid rotation (omega) about the hub axis plus axial Ld plus transverse field w;
        # slope rates: omega x r' (+ dw/dx); for omega = 0 the slope rate is (0, dw/dx)
        vel = [Ld - om * pos[1], om * x + w, 0.0, dw]
        if om != 0.0:
            sl = mbs.GetNodeOutput(n, exu.OutputVariableType.Coordinates,
                                   configuration=exu.ConfigurationType.Initial)
            ref = mbs.GetNodeParameter(n, "referenceCoordinates")
            slope = np.array(sl[2:4]) + np.array(ref[2:4])
            vel[2] = -om * slope[1]
            vel[3] = om * slope[0] + dw
        idx = sd.GetNodeLTGODE2(n)
        qd[idx] = vel
    sd.SetODE2Coordinates_t(qd, configuration=exu.ConfigurationType.Initial)

    settings = C.implicit_settings(t_end, h, rho_inf=rho_inf, tol=tol, output_period=h)
    stats = C.solve_dynamic(mbs, settings)

    tip = mbs.GetSensorStoredData(sTip)
    t = tip[:, 0]
    ang = mbs.GetSensorStoredData(sHub)[:, 3]
    sg = mbs.GetSensorStoredData(sS)[:, 1]
    c, s = np.cos(ang), np.sin(ang)
    Lp = L0 + Ld * t
    v_tip = -s * tip[:, 1] + c * tip[:, 2]
    u_tip = c * tip[:, 1] + s * tip[:, 2] - Lp
    info.update(stats)
    info["max_hub_angle_error"] = float(np.max(np.abs(ang - om * t)))
    info["max_abs_L_fe_minus_L"] = float(np.max(np.abs((LT - sg) - Lp)))
    return dict(t=t, L=Lp, L_fe=LT - sg, theta=ang, v_tip=v_tip, u_tip=u_tip, info=info)


DEFAULTS = {  # stored settings of the convergence study
    "deploy": dict(ne=[64, 128, 256, 512], h=2.5e-4, h_check=[1e-3, 5e-4]),
    "retract": dict(ne=[64, 128, 256, 512, 1024], h=5e-4, h_check=[1e-3, 2.5e-4]),
}

WINDOWS = {"deploy": [(0, 1), (1, 2), (2, 3), (3, 3.6)],
           "retract": [(0, 1), (1, 2), (2, 3), (3, 4), (4, 5)]}


def window_stats(case, t, v):
    """Peak |v_tip| and local period per window.  period_s: mean of the full periods
    z_{i+2} - z_i between zero crossings of v_tip whose midpoints lie in the window;
    period_half_s: 2 x mean half period z_{i+1} - z_i (midpoints in the window; meaningful
    for the deploy case, which oscillates about zero, biased by the Coriolis offset in the
    retract case)."""
    out = []
    for a, b in WINDOWS[case]:
        amp, tp = C.peak_abs(t, v, a, b)
        out.append({"window_s": [a, b], "peak_abs_v_tip_m": amp, "t_peak_s": tp,
                    "period_s": C.local_period(t, v, a, b),
                    "period_half_s": C.local_half_period(t, v, a, b)})
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="ne = 32 only, no files written")
    ap.add_argument("--case", choices=list(CASES), nargs="*", default=list(CASES))
    ap.add_argument("--ne", type=int, nargs="*", default=None,
                    help="meshes (default: DEFAULTS[case]['ne'])")
    ap.add_argument("--h", type=float, default=None, help="step for the mesh study")
    ap.add_argument("--h-check", type=float, nargs="*", default=None,
                    help="extra steps at --ne-check for the time-step study")
    ap.add_argument("--ne-check", type=int, default=128)
    ap.add_argument("--ic", choices=["material", "ak96"], default="material")
    ap.add_argument("--reuse", action="store_true",
                    help="reuse raw runs cached in /tmp/exudyn_sliding_cache")
    args = ap.parse_args(argv)
    out_dt = 0.005
    for case in args.case:
        if args.quick:
            r = run(case, 32, 2e-3, ic=args.ic)
            print(case, r["info"])
            for w in window_stats(case, r["t"], r["v_tip"]):
                print("  ", w)
            continue
        d = DEFAULTS[case]
        a = argparse.Namespace(**vars(args))
        a.ne = d["ne"] if args.ne is None else args.ne
        a.h = d["h"] if args.h is None else args.h
        a.h_check = d["h_check"] if args.h_check is None else args.h_check
        args_c = a
        runs = {}
        for ne in args_c.ne:
            runs[(ne, args_c.h)] = run_cached(case, ne, args_c.h, args_c.ic, args.reuse)
            print(case, runs[(ne, args_c.h)]["info"], flush=True)
        for h in args_c.h_check:
            runs[(args_c.ne_check, h)] = run_cached(case, args_c.ne_check, h, args_c.ic, args.reuse)
            print(case, runs[(args_c.ne_check, h)]["info"], flush=True)
        report(case, args_c, runs, out_dt)


def report(case, args, runs, out_dt):
    p = CASES[case]
    tt = np.arange(0.0, p["t_end"] + 1e-9, out_dt)
    ws = {k: window_stats(case, r["t"], r["v_tip"]) for k, r in runs.items()}
    table = []
    for (ne, h), r in sorted(runs.items()):
        table.append({"ne": ne, "element_length_m": LT / ne, "h_s": h, "windows": ws[(ne, h)],
                      "zero_crossings_s": [round(z, 5) for z in
                                           C.zero_crossings(r["t"], r["v_tip"])],
                      **r["info"]})
    ne_sorted = sorted(n for (n, h) in runs if h == args.h)
    hs = [LT / n for n in ne_sorted]
    fine, second = ne_sorted[-1], ne_sorted[-2]
    rf, rs = runs[(fine, args.h)], runs[(second, args.h)]
    vf = C.resample(rf["t"], rf["v_tip"], tt)
    vs = C.resample(rs["t"], rs["v_tip"], tt)
    v_ext = 2 * vf - vs  # order-1 Richardson of the curve (element length ratio 2)
    hc = sorted(h for (n, h) in runs if n == args.ne_check)
    ext = []
    for k, (a, b) in enumerate(WINDOWS[case]):
        row = {"window_s": [a, b]}
        for q in ("peak_abs_v_tip_m", "period_s", "period_half_s"):
            vals = [ws[(n, args.h)][k][q] for n in ne_sorted]
            if any(v is None for v in vals):
                continue
            e, err_e, p_obs = C.richardson(hs, vals, order=1.0)
            hv = {h: ws[(args.ne_check, h)][k][q] for h in hc}
            # time-step error of the study's h: difference to the neighbouring checked step
            # (the finer one if run, else the coarser one), no order assumed
            nb = [h for h in hc if h < args.h] or [h for h in hc if h > args.h]
            nb = max(nb) if nb and nb[0] < args.h else (min(nb) if nb else None)
            err_t = (abs(hv[args.h] - hv[nb]) if nb is not None and hv[nb] is not None
                     and hv[args.h] is not None else 0.0)
            spread = float(np.ptp(vals[-3:]))
            if p_obs is not None and 0.5 <= p_obs <= 2.0:
                rec, err_rec = e, err_e / 2 + err_t  # asymptotic: trust the extrapolation
            else:  # not monotone / not asymptotic: keep the finest, spread as error
                rec, err_rec = vals[-1], max(spread, err_e) + err_t
            row[q] = {"by_ne": dict(zip(ne_sorted, vals)), "extrapolated": e,
                      "element_error_estimate_of_finest": err_e, "observed_order": p_obs,
                      "spread_of_three_finest": spread,
                      f"by_h_at_ne{args.ne_check}": {str(h): v for h, v in hv.items()},
                      "time_step_error_estimate": err_t,
                      "recommended": rec, "recommended_error_estimate": err_rec,
                      }
        row["peak_abs_v_tip_m"]["of_extrapolated_curve"] = C.peak_abs(tt, v_ext, a, b)[0]
        ext.append(row)
    zf = C.zero_crossings(rf["t"], rf["v_tip"])
    zs = C.zero_crossings(rs["t"], rs["v_tip"])
    n = min(len(zf), len(zs))
    z_ext = {"finest_ne": fine, "finest": [round(z, 5) for z in zf],
             "extrapolated_order1": [round(2 * zf[i] - zs[i], 5) for i in range(n)]
             if np.all(np.abs(zf[:n] - zs[:n]) < 0.05) else None}
    header = ["t_s", "L_m", "L_fe_m", "theta_rad", "u_tip_m"] + \
        [f"v_tip_ne{n}_m" for n in ne_sorted] + ["v_tip_extrap_m"]
    cols = [tt, p["L0"] + p["Ldot"] * tt, C.resample(rf["t"], rf["L_fe"], tt),
            C.resample(rf["t"], rf["theta"], tt), C.resample(rf["t"], rf["u_tip"], tt)] + \
        [C.resample(runs[(n, args.h)]["t"], runs[(n, args.h)]["v_tip"], tt) for n in ne_sorted] + \
        [v_ext]
    tag = f"sliding_{case}" + ("" if args.ic == "material" else f"_ic_{args.ic}")
    C.write_csv(C.DATA_DIR / f"{tag}.csv", header, cols)
    meta = {
        "case": {"deploy": "deploying beam, fixed hub (Al-Bedoor & Khulief fast deployment)",
                 "retract": "rotating retraction, theta_dot = 0.785 rad/s"}[case],
        "file": f"{tag}.csv",
        "beam": {"Lt_m": LT, "rho_kg_m": RHO, "EI_Nm2": EI, "EA_N": EA},
        "motion": {"L0_m": p["L0"], "Ldot_m_s": p["Ldot"], "theta_dot_rad_s": p["omega"],
                   "t_end_s": p["t_end"]},
        "initial_condition": {"tip_deflection_m": p["D"], "velocity_field": args.ic},
        "integrator": {"type": "generalized-alpha (index 3)", "spectral_radius": 0.95,
                       "residualMode": 1, "newton_tol_rel_abs": 1e-10, "max_iterations": 25,
                       "linear_solver": "EigenSparse", "threads": 1, "h_s": args.h},
        "exudyn_version": C.exudyn_version(),
        "meshes_ne": ne_sorted, "time_step_check": {"ne": args.ne_check, "h_s": hc},
        "output_dt_s": out_dt,
        "extrapolation": "per window: Richardson order 1 in element length from the two finest "
                         "meshes (element_error_estimate_of_finest = |extrapolated - finest|); "
                         "time-step error of the mesh study's h from order-2 extrapolation in h "
                         "at ne_check = |f(h) - f(neighbouring checked h)|; recommended = "
                         "extrapolated if the observed order of the three finest meshes is in "
                         "[0.5, 2] (error = half the extrapolation correction + time-step error), "
                         "else the finest mesh's value (error = max(spread of the three finest, "
                         "correction) + time-step error)",
        "windows": ext,
        "zero_crossings_s": z_ext,
        "runs": table,
    }
    C.write_json(C.DATA_DIR / f"{tag}.json", meta)
    for row in ext:
        print(case, row["window_s"], {q: (row[q]["by_ne"], row[q]["extrapolated"])
                                      for q in row if q != "window_s"})


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"total wall time {time.perf_counter() - t0:.1f} s")
