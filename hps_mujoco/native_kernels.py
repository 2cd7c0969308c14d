"""Compiled callbacks of the native engine (numba), for any vehicle: K struts and M tires per copy.

One C callback serves every registered ``MjData`` at once: :func:`passive_cb`, MuJoCo's passive
stage. It computes the strut forces (eq. 16 with the check valve, the gas spring and its linear
continuation, the end stops and the force clip), the road input along every tire tendon
(interpolated inside a step) and the unilateral tire's cancellation. It is also the recorder: once
per step it accumulates every metric of the sample at t_k, runs the ISO 2631-1 Wk weighting as
second-order sections and writes trace rows when asked (:func:`record_state`, :func:`record_acc`,
:func:`flush`). It finds its data by looking up the ``mjData*`` it receives in one registry table
(:data:`REGISTRY`); a data it does not know is passed on by the Python side
(:mod:`hps_mujoco.native`), which then installs a dispatcher.

The table lives in a NumPy array whose address the compiled code reaches through the external
symbol ``hps_native_registry`` (``llvmlite.binding.add_symbol``, set at import in every process),
so the compiled functions can be cached on disk (numba ``cache=True``): no address is baked in.
Each registry row holds the data's address and the addresses of its int64 and float64 plans; a
plan holds the addresses and sizes of every array a callback reads or writes (layout below, the
``I_*`` and ``F_*`` indices). The arithmetic follows :class:`hps_mujoco.strut.StrutForceKernel`
and :class:`hps_mujoco.reduce.Reducer` operation by operation, the NumPy reference it is tested
against.
"""

from __future__ import annotations

import numpy as np
import llvmlite.binding as llvm
from llvmlite import ir
from numba import carray, cfunc, njit, types
from numba.extending import intrinsic

MAX_DATA = 256                       # rows of the registry (MjData registered at once)
# rows: data address, int plan, float plan, in use; the last row's first entry is the high-water
# mark (rows at and above it are free), so a lookup scans only the rows ever used
REGISTRY = np.zeros((MAX_DATA + 1, 4), dtype=np.int64)
llvm.add_symbol("hps_native_registry", REGISTRY.ctypes.data)

# int64 plan: sizes, counters and array addresses
(I_N, I_K, I_M, I_D, I_NSTAGE, I_CALLS, I_STEP, I_T, I_SETTLE, I_STRUTS_ON,
 I_TENLEN, I_TENVEL, I_QFRC, I_QACC, I_QPOS, I_QVEL,
 I_STEN, I_TTEN, I_SW, I_SDOF, I_SCOEF, I_TW, I_TDOF, I_TCOEF,
 I_SC, I_TP, I_RIDX, I_RZ, I_RRATE, I_BDOF, I_BQPOS, I_SEATC,
 I_ACCF, I_ACCI, I_WKS, I_WKSOS, I_WKZ, I_TRACE, I_TCAP, I_TCOLS, I_STOPS_AT_TRAVEL,
 I_CQPOS, I_NQC, I_PEND, I_ISO, I_SACC, I_SEV, I_TACC, I_TEV, I_SIZE) = range(50)
# float64 plan
F_DT, F_SIZE = 0, 4
# strut coefficient columns (table (n K, NSC))
(SC_KAVG, SC_KHALF, SC_LGAS, SC_LOFF, SC_LOADV, SC_V0A2, SC_R, SC_LOAD, SC_KGAS, SC_LLO, SC_LHI, SC_KSTOP,
 SC_REST, SC_TCOMP, SC_TEXT, SC_XCOMP, SC_XEXT, SC_XGAS, SC_NEARHI, SC_NEARLO, NSC) = range(21)
# tire parameter columns (table (n M, NTP))
TP_K, TP_L0, TP_UNI, TP_STATIC, NTP = range(5)
FORCE_CLIP_N = 1e8


@intrinsic
def _registry(typingctx):
    sig = types.CPointer(types.int64)()

    def codegen(context, builder, signature, args):
        mod = builder.module
        gv = mod.globals.get("hps_native_registry")
        if gv is None:
            gv = ir.GlobalVariable(mod, ir.IntType(64), name="hps_native_registry")
            gv.linkage = "external"
        return builder.bitcast(gv, context.get_value_type(types.CPointer(types.int64)))
    return sig, codegen


@intrinsic
def _f64(typingctx, addr):
    sig = types.CPointer(types.float64)(types.int64)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.float64)))
    return sig, codegen


@intrinsic
def _i64(typingctx, addr):
    sig = types.CPointer(types.int64)(types.int64)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.int64)))
    return sig, codegen


@njit(cache=True, nogil=True)
def _lookup(d):
    reg = carray(_registry(), (MAX_DATA + 1, 4))
    for i in range(reg[MAX_DATA, 0]):
        if reg[i, 3] != 0 and reg[i, 0] == d:
            return i
    return -1


# Arrays are reached as raw pointers (``_f64(address)[i]``): no wraparound or bounds arithmetic per
# access; every index is computed from the plan's sizes. Per-copy values are loaded into locals
# before the copy's first store, because the compiler must assume any store may alias any pointer.
#
# Per copy, float accumulators (n, NA), NA = 4 D + 6 + 5 K + 4 M: body role r: sum2 acc, lo acc,
# hi acc, sum2 pos; seat: sum2, lo, hi; Wk: sum2, sum4, peak; strut j: sum2 srs, lo, hi, max
# compression, max extension; tire j: sum2 dtl, lo, hi, max |dtl|. Int events (n, NE),
# NE = 2 + 7 K + 3 M: window count, unstable-in-chunk flag; strut j: beyond-stroke flag, stroke
# entries, in-stop flag, stop entries, in-gas flag, gas entries, any of the three flags up; tire j:
# airborne flag, lift-offs, samples without contact. Trace row (TC = 3 n D + 2 n K + 5 n M + n nq):
# body (pos, vel, acc), struts (compression, rate), tires (patch, patch rate, road, force, dynamic
# load), each copy's qpos.
#
# The recorder runs inside the passive callback (no sensor callback, so MuJoCo does not run its
# acceleration-stage sensor pipeline, mj_rnePostConstraint included). The sample at t_k has two parts:
#   * its state part (positions, velocities, tendon lengths and rates, tire forces, events) at the
#     first evaluation of step k;
#   * its acceleration part (body and seat accelerations, the Wk filter): the accelerations MuJoCo
#     computed from that state are still in d->qacc when the passive stage runs next: for RK4 at
#     the second evaluation of the same step, for Euler and implicitfast at the first evaluation of
#     step k + 1, or after the last step of a chunk (:func:`flush`, called by the engine).
# One pass over the copies (:func:`_pass`) does whichever parts are due and the forces.


@njit(cache=True, nogil=True, inline="always")
def strut_force(L, Ld, sc, b, iso):
    """Extension force N of the strut whose coefficient row starts at ``sc[b]``, at length L m and
    rate Ld m/s (``iso``: the isothermal V0/V form): the operations of
    :meth:`hps_mujoco.strut.StrutForceKernel.from_length` in the same order, then the force clip."""
    f = Ld * (Ld * sc[b + SC_KHALF] - abs(Ld) * sc[b + SC_KAVG])
    u = max(L, sc[b + SC_LGAS])
    t = u + sc[b + SC_LOFF]
    if iso:
        t = sc[b + SC_LOADV] / t
    else:
        t = (sc[b + SC_V0A2] / t) ** sc[b + SC_R] * sc[b + SC_LOAD]
    f = f + t
    f = f + (u - L) * sc[b + SC_KGAS]
    kstop = sc[b + SC_KSTOP]
    if kstop > 0.0:
        t = max(min(L, sc[b + SC_LHI]), sc[b + SC_LLO])
        f = f + (t - L) * kstop
    return max(min(f, FORCE_CLIP_N), -FORCE_CLIP_N)


@njit(cache=True, nogil=True, inline="always")
def _sum2_lo_hi(acc, q, v):
    """Accumulate v into the sum of squares acc[q], the minimum acc[q + 1], the maximum acc[q + 2]."""
    acc[q] += v * v
    if v < acc[q + 1]:
        acc[q + 1] = v
    if v > acc[q + 2]:
        acc[q + 2] = v


@njit(cache=True, nogil=True, inline="always")
def _section(wz, z, x, b0, b1, b2, a1, a2):
    """One direct form II transposed second-order section (as scipy's sosfilt), state wz[z], wz[z + 1]."""
    z0, z1 = wz[z], wz[z + 1]
    y = b0 * x + z0
    wz[z], wz[z + 1] = b1 * x - a1 * y + z1, b2 * x - a2 * y
    return y


@njit(cache=True, nogil=True, inline="always")
def _scatter(qfrc, dof, coef, i, w, f):
    """qfrc[dof] += coef f over the ``w`` wrap terms of element ``i`` (zero terms are padding)."""
    if w == 1:
        qfrc[dof[i]] += coef[i] * f
    elif w == 2:
        c0, c1 = coef[2 * i], coef[2 * i + 1]
        if c0 != 0.0:
            qfrc[dof[2 * i]] += c0 * f
        if c1 != 0.0:
            qfrc[dof[2 * i + 1]] += c1 * f
    else:
        for q in range(i * w, i * w + w):
            c = coef[q]
            if c != 0.0:
                qfrc[dof[q]] += c * f


@njit(cache=True, nogil=True)
def _pass(ip, fp, ka, ks, step, forces, tau):
    """One pass: the acceleration part of sample ``ka`` (if >= 0), the state part of sample ``ks``
    (if >= 0), and (if ``forces``) the strut forces and the road inputs at t = step dt + tau.
    Flat loops over copies, struts and tires (the accumulator and event offsets of each strut and
    tire are in the plan), so the per-element work is straight-line code."""
    n, K, M, D = ip[I_N], ip[I_K], ip[I_M], ip[I_D]
    T = ip[I_T]
    NA = 4 * D + 6 + 5 * K + 4 * M
    NE = 2 + 7 * K + 3 * M
    ten_len, ten_vel = _f64(ip[I_TENLEN]), _f64(ip[I_TENVEL])
    qfrc, qacc, qpos, qvel = _f64(ip[I_QFRC]), _f64(ip[I_QACC]), _f64(ip[I_QPOS]), _f64(ip[I_QVEL])
    acc, ev = _f64(ip[I_ACCF]), _i64(ip[I_ACCI])
    do_acc, do_state = ka >= 0, ks >= 0
    wa = ka >= ip[I_SETTLE]
    ws = do_state and ks >= ip[I_SETTLE]
    # a trace row only while the buffer has room (after a MuJoCo reset the calls can outnumber the
    # steps; the rollout then raises, it never writes past the buffer)
    cap, tcols = ip[I_TCAP], ip[I_TCOLS]
    tra = ip[I_TRACE] != 0 and do_acc and ka < cap
    trs = ip[I_TRACE] != 0 and do_state and ks < cap
    tr = _f64(ip[I_TRACE] if (tra or trs) else ip[I_ACCF])
    basea, bases = ka * tcols, ks * tcols
    bdof, bq, seatc = _i64(ip[I_BDOF]), _i64(ip[I_BQPOS]), _f64(ip[I_SEATC])
    wk = do_acc and ip[I_WKS] != 0
    sos, wz = _f64(ip[I_WKSOS]), _f64(ip[I_WKZ])
    b00, b01, b02, a01, a02 = sos[0], sos[1], sos[2], sos[4], sos[5]
    b10, b11, b12, a11, a12 = sos[6], sos[7], sos[8], sos[10], sos[11]
    b20, b21, b22, a21, a22 = sos[12], sos[13], sos[14], sos[16], sos[17]
    b30, b31, b32, a31, a32 = sos[18], sos[19], sos[20], sos[22], sos[23]
    if do_acc or ws or trs:
        for c in range(n):
            ca = c * NA
            if do_acc:          # body and seat accelerations, the Wk weighting
                if D == 1:
                    av = qacc[bdof[c]]
                    seat = 0.0 + seatc[c] * av
                    if not np.isfinite(av):
                        ev[c * NE + 1] = 1
                    if wa:
                        _sum2_lo_hi(acc, ca, av)
                    if tra:
                        tr[basea + c * 3 + 2] = av
                else:
                    seat = 0.0
                    for r in range(D):
                        av = qacc[bdof[c * D + r]]
                        seat = seat + seatc[c * D + r] * av
                        if not np.isfinite(av):
                            ev[c * NE + 1] = 1
                        if wa:
                            _sum2_lo_hi(acc, ca + 4 * r, av)
                        if tra:
                            tr[basea + (c * D + r) * 3 + 2] = av
                o = ca + 4 * D
                if wa:
                    _sum2_lo_hi(acc, o, seat)
                if wk:      # ISO 2631-1 Wk: four direct form II transposed sections (as scipy's sosfilt)
                    zb = c * 8
                    x = _section(wz, zb, seat, b00, b01, b02, a01, a02)
                    x = _section(wz, zb + 2, x, b10, b11, b12, a11, a12)
                    x = _section(wz, zb + 4, x, b20, b21, b22, a21, a22)
                    x = _section(wz, zb + 6, x, b30, b31, b32, a31, a32)
                    if wa:
                        x2 = x * x
                        acc[o + 3] += x2
                        acc[o + 4] += x2 * x2
                        ax = abs(x)
                        if ax > acc[o + 5]:
                            acc[o + 5] = ax
            if ws or trs:       # body positions, window count
                if ws:
                    ev[c * NE] += 1
                for r in range(D):
                    pv = qpos[bq[c * D + r]]
                    if ws:
                        acc[ca + 4 * r + 3] += pv * pv
                    if trs:
                        tr[bases + (c * D + r) * 3] = pv
                        tr[bases + (c * D + r) * 3 + 1] = qvel[bdof[c * D + r]]
    # struts: recorder (state part) and forces
    sten, sc = _i64(ip[I_STEN]), _f64(ip[I_SC])
    sacc, sev = _i64(ip[I_SACC]), _i64(ip[I_SEV])
    sw, sdof, scoef = ip[I_SW], _i64(ip[I_SDOF]), _f64(ip[I_SCOEF])
    struts_on = forces and ip[I_STRUTS_ON] != 0
    iso = ip[I_ISO] != 0
    stops_at_travel = ip[I_STOPS_AT_TRAVEL] != 0
    if do_state or struts_on:
        for i in range(n * K):
            b = i * NSC
            t = sten[i]
            L = ten_len[t]
            Ld = ten_vel[t]
            if do_state:
                srs = L - sc[b + SC_REST]
                x = -srs
                nearhi, nearlo = sc[b + SC_NEARHI], sc[b + SC_NEARLO]
                q, p = sacc[i], sev[i]
                if not (abs(x) < 0.5) or not (abs(Ld) < 10.0):
                    ev[p - 7 * (i % K) - 1] = 1            # the copy's unstable flag
                if x > acc[q + 3]:
                    acc[q + 3] = x
                if srs > acc[q + 4]:
                    acc[q + 4] = srs
                if ws:
                    _sum2_lo_hi(acc, q, srs)
                # events: only near a limit, or while a flag is up (most steps skip all of it)
                if x > nearhi or x < nearlo or ev[p + 6] != 0:
                    beyond = x > sc[b + SC_TCOMP] or x < -sc[b + SC_TEXT]
                    if beyond and ev[p] == 0:
                        ev[p + 1] += 1
                        if stops_at_travel:
                            ev[p + 3] += 1
                    ev[p] = 1 if beyond else 0
                    if not stops_at_travel:
                        ins = x > sc[b + SC_XCOMP] or x < -sc[b + SC_XEXT]
                        if ins and ev[p + 2] == 0:
                            ev[p + 3] += 1
                        ev[p + 2] = 1 if ins else 0
                    g = x > sc[b + SC_XGAS]
                    if g and ev[p + 4] == 0:
                        ev[p + 5] += 1
                    ev[p + 4] = 1 if g else 0
                    ev[p + 6] = 1 if (ev[p] != 0 or ev[p + 2] != 0 or ev[p + 4] != 0) else 0
                if trs:
                    tr[bases + 3 * n * D + i * 2] = x
                    tr[bases + 3 * n * D + i * 2 + 1] = -Ld
            if struts_on:
                _scatter(qfrc, sdof, scoef, i, sw, strut_force(L, Ld, sc, b, iso))
    # tires: recorder (state part) and road inputs
    tten, tp = _i64(ip[I_TTEN]), _f64(ip[I_TP])
    tacc, tev = _i64(ip[I_TACC]), _i64(ip[I_TEV])
    ridx, rz, rr = _i64(ip[I_RIDX]), _f64(ip[I_RZ]), _f64(ip[I_RRATE])
    tw, tdof, tcoef = ip[I_TW], _i64(ip[I_TDOF]), _f64(ip[I_TCOEF])
    kk = min(ks, T - 1) if do_state else 0              # road sample of the state part
    kf = min(step, T - 1)                               # road sample of the forces
    if do_state or forces:
        for i in range(n * M):
            b = i * NTP
            u = ridx[i]
            kt, l0, uni = tp[b + TP_K], tp[b + TP_L0], tp[b + TP_UNI] != 0.0
            tl = ten_len[tten[i]]
            if do_state:
                zt = rz[u * (T + 1) + kk]
                tire = kt * ((l0 + zt) - tl)
                if uni and tire < 0.0:
                    tire = 0.0
                dtl = tire - tp[b + TP_STATIC]
                q, p = tacc[i], tev[i]
                air = uni and tire <= 0.0
                if uni:
                    if air and ev[p] == 0:
                        ev[p + 1] += 1
                    ev[p] = 1 if air else 0
                if ws:
                    _sum2_lo_hi(acc, q, dtl)
                    ad = abs(dtl)          # the largest |dynamic load|; divided by the static load at the end
                    if ad > acc[q + 3]:
                        acc[q + 3] = ad
                    if air:
                        ev[p + 2] += 1
                if trs:
                    off = bases + 3 * n * D + 2 * n * K + i * 5
                    tr[off] = tl
                    tr[off + 1] = ten_vel[tten[i]]
                    tr[off + 2] = zt
                    tr[off + 3] = tire
                    tr[off + 4] = dtl
            if forces:          # the road input along the tire, interpolated inside the step
                z = rz[u * (T + 1) + kf] + tau * rr[u * T + kf]
                kz = kt * z
                if uni:
                    cc = l0 - tl
                    cc = cc + z
                    if cc < 0.0:
                        kz = kz - cc * kt
                _scatter(qfrc, tdof, tcoef, i, tw, kz)
    if trs:
        nq = ip[I_NQC]
        cq = _i64(ip[I_CQPOS])
        off = bases + 3 * n * D + 2 * n * K + 5 * n * M
        for q in range(n * nq):
            tr[off + q] = qpos[cq[q]]


@njit(cache=True, nogil=True)
def passive_kernel(d):
    """Passive stage for the data at address ``d`` (forces, and the recorder once per step);
    returns False if it is not registered."""
    row = _lookup(d)
    if row < 0:
        return False
    reg = _registry()
    ip = _i64(reg[row * 4 + 1])
    fp = _f64(reg[row * 4 + 2])
    call = ip[I_CALLS]
    ip[I_CALLS] = call + 1
    nstage = ip[I_NSTAGE]
    if nstage == 1:                        # Euler / implicitfast: one evaluation per step
        step, stage = call, 0
    else:                                  # RK4: four
        step, stage = call >> 2, call & 3
    ka, ks = -1, -1
    if stage == 0:
        if ip[I_PEND] != 0:                # Euler / implicitfast: the previous step's accelerations
            ka = step - 1
        ks = step
        ip[I_STEP] = step + 1
        ip[I_PEND] = 1 if nstage == 1 else 0
    elif stage == 1:                       # RK4: this step's accelerations, before stage 2 overwrites them
        ka = step
    k = min(step, ip[I_T] - 1)
    frac = 0.0 if stage == 0 else (1.0 if stage == 3 else 0.5)
    _pass(ip, fp, ka, ks, step, True, (step - k + frac) * fp[F_DT])
    return True


@njit(cache=True, nogil=True)
def flush(d):
    """Record the accelerations of the last step of a chunk (Euler, implicitfast) for the data at
    address ``d``; called by the engine after every chunk. False if ``d`` is not registered."""
    row = _lookup(d)
    if row < 0:
        return False
    reg = _registry()
    ip = _i64(reg[row * 4 + 1])
    if ip[I_PEND] != 0:
        ip[I_PEND] = 0
        _pass(ip, _f64(reg[row * 4 + 2]), ip[I_STEP] - 1, -1, 0, False, 0.0)
    return True


@cfunc(types.void(types.int64, types.int64), cache=True, nogil=True)
def passive_cb(m, d):
    passive_kernel(d)
