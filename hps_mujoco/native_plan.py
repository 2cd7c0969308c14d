"""Plans of the native engine: what the compiled callback reads and writes for one MjData.

A plan is an int64 and a float64 array whose slots (the ``I_*`` and ``F_*`` indices of
:mod:`hps_mujoco.native_kernels`) hold sizes, counters and the addresses of every array the
callback uses; the plan keeps those arrays alive. What depends only on the batch layout (tendon and
dof indices, wrap coefficients, seat coefficients, the accumulators' initial row) is built once per
layout and cached (:func:`_static`); per call only the strut table, the tire table, the road inputs,
the accumulators and the trace buffer are new. :func:`results` and :func:`trace_arrays` turn a
finished plan into the metric arrays of :class:`hps_mujoco.reduce.Reducer` and into trace arrays.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from typing import Any

import mujoco
import numpy as np

from .batch import BatchLayout
from .comfort import WK_MAX_SAMPLE_RATE, WK_MIN_SAMPLE_RATE, wk_sos
from .passive import stage_fractions
from .road_inputs import RoadInputs
from .strut import StrutCoefficients

_STATIC: "OrderedDict[int, tuple[BatchLayout, dict]]" = OrderedDict()
_STATIC_LOCK = threading.Lock()


def _static(lay: BatchLayout) -> dict:
    """The layout-only arrays of a plan (cached per layout object, which the cache keeps alive)."""
    with _STATIC_LOCK:
        hit = _STATIC.get(id(lay))
        if hit is not None and hit[0] is lay:
            _STATIC.move_to_end(id(lay))
            return hit[1]
    n, K, M, D = lay.n, lay.K, lay.M, len(lay.body_dof)
    st: dict = {"sten": lay.strut_tendon.reshape(-1).astype(np.int64), "tten": lay.tire_tendon.reshape(-1).astype(np.int64)}
    for name, wraps, m in (("s", lay.strut_wraps, K), ("t", lay.tire_wraps, M)):
        w = max(len(t) for t in wraps)
        dof = np.zeros((n, m, w), dtype=np.int64)
        coef = np.zeros((n, m, w))
        for j, terms in enumerate(wraps):
            for q, (d_, c_) in enumerate(terms):
                dof[:, j, q], coef[:, j, q] = d_, c_
        st[name + "w"], st[name + "dof"], st[name + "coef"] = w, dof.reshape(-1), coef.reshape(-1)
    st["bdof"] = np.stack([lay.body_dof[r] for r in lay.body_dof], axis=-1).astype(np.int64).reshape(-1)
    st["bq"] = np.ascontiguousarray(lay.body_qpos.reshape(-1).astype(np.int64))
    seat = np.array([u.seat_xy for u in lay.units])
    st["seatc"] = np.stack([np.ones(n) if r == "heave" else (-seat[:, 0] if r == "pitch" else seat[:, 1])
                            for r in lay.body_dof], axis=-1).reshape(-1)
    st["cqpos"] = lay.copy_qpos.reshape(-1).astype(np.int64)
    NA, NE = 4 * D + 6 + 5 * K + 4 * M, 2 + 7 * K + 3 * M      # accumulator and event columns per copy
    c, j = np.divmod(np.arange(n * K), K)
    st["sacc"], st["sev"] = c * NA + 4 * D + 6 + 5 * j, c * NE + 2 + 7 * j
    c, j = np.divmod(np.arange(n * M), M)
    st["tacc"], st["tev"] = c * NA + 4 * D + 6 + 5 * K + 4 * j, c * NE + 2 + 7 * K + 3 * j
    for name in ("sacc", "sev", "tacc", "tev"):
        st[name] = st[name].astype(np.int64)
    row = np.zeros(4 * D + 6 + 5 * K + 4 * M)        # accumulators before the first sample
    for r in range(D):
        row[4 * r + 1], row[4 * r + 2] = np.inf, -np.inf
    o = 4 * D
    row[o + 1], row[o + 2] = np.inf, -np.inf
    o += 6
    for j in range(K):
        row[o + 5 * j + 1], row[o + 5 * j + 2:o + 5 * j + 5] = np.inf, -np.inf
    o += 5 * K
    for j in range(M):
        row[o + 4 * j + 1], row[o + 4 * j + 2] = np.inf, -np.inf
    st["acc0"] = np.tile(row, (n, 1))
    st["trace_cols"] = 3 * n * D + 2 * n * K + 5 * n * M + lay.copy_qpos.size
    for a in st.values():
        if isinstance(a, np.ndarray):
            a.flags.writeable = False
    with _STATIC_LOCK:
        _STATIC[id(lay)] = (lay, st)
        while len(_STATIC) > 16:
            _STATIC.popitem(last=False)
    return st


def _private(shape: tuple[int, ...], dtype: Any = np.float64, fill: np.ndarray | None = None) -> np.ndarray:
    """A zeroed array (or a copy of ``fill``) on cache lines of its own: the callback writes it every
    step, so it must not share a 64-byte line with another thread's arrays (false sharing)."""
    dtype = np.dtype(dtype)
    size = int(np.prod(shape)) * dtype.itemsize
    buf = np.zeros(size + 256, dtype=np.uint8)
    off = 128 - buf.ctypes.data % 64
    out = buf[off:off + size].view(dtype).reshape(shape)
    if fill is not None:
        out[...] = fill
    return out


class Plan:
    """Everything the compiled callback reads and writes for one MjData: int64 and float64 plans
    whose slots hold the addresses of the arrays kept alive here (see native_kernels)."""

    def __init__(self, k: Any, model: mujoco.MjModel, data: mujoco.MjData, lay: BatchLayout,
                 coeffs: StrutCoefficients, rest: np.ndarray, road: RoadInputs, unilateral: np.ndarray,
                 integrator: str, settle_step: int, dt: float, strut_callback: bool, trace_rows: int) -> None:
        n, K, M = lay.n, lay.K, lay.M
        D = len(lay.body_dof)
        self.n, self.K, self.M, self.D = n, K, M, D
        st = _static(lay)
        keep = self._keep = [st]

        def addr(a: np.ndarray) -> int:
            a = np.ascontiguousarray(a)
            keep.append(a)
            return a.ctypes.data

        ip = _private((k.I_SIZE,), np.int64)
        fp = np.zeros(k.F_SIZE)
        fp[k.F_DT] = dt
        ip[k.I_N], ip[k.I_K], ip[k.I_M], ip[k.I_D] = n, K, M, D
        ip[k.I_NSTAGE] = len(stage_fractions(integrator))
        ip[k.I_T] = road.rate.shape[1]
        ip[k.I_SETTLE] = settle_step
        ip[k.I_STRUTS_ON] = int(strut_callback)
        for slot, arr in ((k.I_TENLEN, data.ten_length), (k.I_TENVEL, data.ten_velocity), (k.I_QFRC, data.qfrc_passive),
                          (k.I_QACC, data.qacc), (k.I_QPOS, data.qpos), (k.I_QVEL, data.qvel)):
            ip[slot] = arr.ctypes.data                       # MjData's own buffers (views)
        ip[k.I_STEN], ip[k.I_TTEN] = st["sten"].ctypes.data, st["tten"].ctypes.data
        ip[k.I_SW], ip[k.I_SDOF], ip[k.I_SCOEF] = st["sw"], st["sdof"].ctypes.data, st["scoef"].ctypes.data
        ip[k.I_TW], ip[k.I_TDOF], ip[k.I_TCOEF] = st["tw"], st["tdof"].ctypes.data, st["tcoef"].ctypes.data
        ip[k.I_SC] = addr(strut_table(k, coeffs, rest.reshape(-1)))
        static = lay.tire_stiffness * lay.tire_spring_length
        self.tire_static = lay.tire_load           # N (n, M): the statics' loads, as the NumPy reducer divides by
        tp = np.stack([lay.tire_stiffness, lay.tire_spring_length, unilateral.astype(float), static], axis=-1)
        ip[k.I_TP] = addr(tp.reshape(n * M, k.NTP))
        ip[k.I_RIDX] = addr(road.index.reshape(-1).astype(np.int64))
        ip[k.I_RZ], ip[k.I_RRATE] = addr(road.z), addr(road.rate)
        ip[k.I_BDOF], ip[k.I_BQPOS], ip[k.I_SEATC] = st["bdof"].ctypes.data, st["bq"].ctypes.data, st["seatc"].ctypes.data
        self.acc = _private(st["acc0"].shape, fill=st["acc0"])
        self.events = _private((n, 2 + 7 * K + 3 * M), np.int64)
        ip[k.I_ACCF], ip[k.I_ACCI] = self.acc.ctypes.data, self.events.ctypes.data
        fs = 1.0 / dt
        self.wk = WK_MIN_SAMPLE_RATE * (1 - 1e-12) <= fs <= WK_MAX_SAMPLE_RATE * (1 + 1e-12)
        sos = wk_sos(fs) if self.wk else np.zeros((4, 6))
        if sos.shape != (4, 6):
            raise RuntimeError(f"the native recorder runs four Wk sections, the design has {sos.shape[0]}")
        ip[k.I_WKS] = 4 if self.wk else 0
        ip[k.I_WKSOS] = addr(sos)
        self.wz = _private((n, 4, 2))
        ip[k.I_WKZ] = self.wz.ctypes.data
        stops = bool(np.all(coeffs.x_comp == coeffs.travel_comp) and np.all(coeffs.x_ext == coeffs.travel_ext))
        ip[k.I_STOPS_AT_TRAVEL] = int(stops)
        ip[k.I_ISO] = int(coeffs.isothermal)   # as the NumPy kernel: the V0/V form only if the whole batch is isothermal
        self.trace_cols = st["trace_cols"]
        ip[k.I_CQPOS], ip[k.I_NQC] = st["cqpos"].ctypes.data, lay.copy_qpos.shape[1]
        for slot, name in ((k.I_SACC, "sacc"), (k.I_SEV, "sev"), (k.I_TACC, "tacc"), (k.I_TEV, "tev")):
            ip[slot] = st[name].ctypes.data
        self.trace = np.zeros((trace_rows, self.trace_cols)) if trace_rows else None
        ip[k.I_TRACE] = self.trace.ctypes.data if trace_rows else 0
        ip[k.I_TCAP], ip[k.I_TCOLS] = trace_rows, self.trace_cols
        self.ip, self.fp = ip, fp
        self.data_address = data._address

    def unstable_in_chunk(self) -> np.ndarray:
        """Copies flagged unstable since the last call (n,) bool; clears the flags."""
        bad = self.events[:, 1] != 0
        self.events[:, 1] = 0
        return bad


def strut_table(k: Any, c: StrutCoefficients, rest: np.ndarray) -> np.ndarray:
    """(n, NSC) coefficient table of the compiled strut kernel: the same derived constants as
    :class:`hps_mujoco.strut.StrutForceKernel` (so the same arithmetic), plus the limits the
    recorder needs."""
    t = np.zeros((c.n, k.NSC))
    t[:, k.SC_KAVG] = (c.k_comp + c.k_reb) / 2
    t[:, k.SC_KHALF] = (c.k_comp - c.k_reb) / 2
    t[:, k.SC_LGAS] = rest - c.x_gas_lim
    t[:, k.SC_LOFF] = c.v0 / c.a2 - rest
    t[:, k.SC_LOADV] = c.static_load * c.v0 / c.a2
    t[:, k.SC_V0A2] = c.v0 / c.a2
    t[:, k.SC_R] = c.r
    t[:, k.SC_LOAD] = c.static_load
    t[:, k.SC_KGAS] = c.k_gas_lim
    t[:, k.SC_LLO] = rest - c.x_comp
    t[:, k.SC_LHI] = rest + c.x_ext
    t[:, k.SC_KSTOP] = c.k_stop
    t[:, k.SC_REST] = rest
    t[:, k.SC_TCOMP], t[:, k.SC_TEXT] = c.travel_comp, c.travel_ext
    t[:, k.SC_XCOMP], t[:, k.SC_XEXT], t[:, k.SC_XGAS] = c.x_comp, c.x_ext, c.x_gas_lim
    # the recorder's event bookkeeping runs only beyond the nearest limit on either side
    t[:, k.SC_NEARHI] = np.minimum(np.minimum(c.travel_comp, c.x_comp), c.x_gas_lim)
    t[:, k.SC_NEARLO] = -np.minimum(c.travel_ext, c.x_ext)
    return t


def results(plan: Plan, stable: np.ndarray, dt: float, dofs: tuple[str, ...]) -> dict:
    """The metric arrays of a finished plan, in the layout of :meth:`hps_mujoco.reduce.Reducer.results`."""
    n, K, M, D = plan.n, plan.K, plan.M, plan.D
    a, e = plan.acc, plan.events
    count = int(e[0, 0])
    cnt = max(count, 1)

    def nan(v: np.ndarray) -> np.ndarray:
        return np.where(stable.reshape((-1,) + (1,) * (v.ndim - 1)), v, np.nan)

    out: dict = {"stable": stable.copy()}
    for r, role in enumerate(dofs):
        out[f"rms_{role}_acc"] = nan(np.sqrt(a[:, 4 * r] / cnt))
        out[f"pkpk_{role}_acc"] = nan(a[:, 4 * r + 2] - a[:, 4 * r + 1])
        out[f"rms_{role}"] = nan(np.sqrt(a[:, 4 * r + 3] / cnt))
    o = 4 * D
    out["rms_seat_acc"] = nan(np.sqrt(a[:, o] / cnt))
    if plan.wk and count:
        rms = np.sqrt(a[:, o + 3] / count)
        with np.errstate(divide="ignore", invalid="ignore"):
            crest = np.where(rms > 0, a[:, o + 5] / np.where(rms > 0, rms, 1.0), np.nan)
        out.update(wrms_seat_wk=nan(rms), vdv_seat_wk=nan((a[:, o + 4] * dt) ** 0.25),
                   crest_factor_seat_wk=nan(np.where(np.isfinite(rms), crest, np.nan)))
    else:
        out.update({k: np.full(n, np.nan) for k in ("wrms_seat_wk", "vdv_seat_wk", "crest_factor_seat_wk")})
    o += 6
    st = a[:, o:o + 5 * K].reshape(n, K, 5)
    es = e[:, 2:2 + 7 * K].reshape(n, K, 7)
    lo, hi = st[..., 1], st[..., 2]
    out["strut"] = {"rms_srs": nan(np.sqrt(st[..., 0] / cnt)), "pkpk_srs": nan(hi - lo),
                    "peak_abs_srs": nan(np.maximum(np.abs(lo), np.abs(hi))), "end_stop_hits": es[..., 3].copy(),
                    "gas_limit_hits": es[..., 5].copy(), "stroke_exceedances": es[..., 1].copy(),
                    "max_compression": nan(st[..., 3]), "max_extension": nan(st[..., 4])}
    o += 5 * K
    ti = a[:, o:o + 4 * M].reshape(n, M, 4)
    et = e[:, 2 + 7 * K:].reshape(n, M, 3)
    out["tire"] = {"rms_dtl": nan(np.sqrt(ti[..., 0] / cnt)), "pkpk_dtl": nan(ti[..., 2] - ti[..., 1]),
                   "max_dtl_ratio": nan(ti[..., 3] / plan.tire_static), "lift_off_events": et[..., 1].copy(),
                   "contact_loss_fraction": et[..., 2] / cnt}
    return out


def trace_arrays(plan: Plan, rows: int) -> dict:
    """The recorded trace rows of a plan as (T, n, ...) arrays (body (T, n, D, 3), struts (T, n, K, 2),
    tires (T, n, M, 5))."""
    n, K, M, D = plan.n, plan.K, plan.M, plan.D
    t = plan.trace[:rows]
    b = t[:, :3 * n * D].reshape(rows, n, D, 3)
    s = t[:, 3 * n * D:3 * n * D + 2 * n * K].reshape(rows, n, K, 2)
    w = t[:, 3 * n * D + 2 * n * K:3 * n * D + 2 * n * K + 5 * n * M].reshape(rows, n, M, 5)
    q = t[:, 3 * n * D + 2 * n * K + 5 * n * M:].reshape(rows, n, -1)
    return {"body": b, "strut": s, "tire": w, "qpos": q}
