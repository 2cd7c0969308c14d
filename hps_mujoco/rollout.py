"""Batched headless rollouts: N candidate struts on one road in one MuJoCo model.

One model holds N attached copies of the quarter vehicle on its actuated plate
(:func:`hps_mujoco.model.build_plate_batch`); one vectorised passive callback adds all N strut
forces per step. Every copy sees the same road. The state is recorded in chunks and reduced to
metrics as it goes, so memory stays bounded unless full traces are requested.

Road modes: ``plate`` (default, the paper's excitation: the road moves a plate under a standing
wheel) and ``hfield`` (the vehicle drives forward at speed v over a MuJoCo heightfield built from the
road's spatial profile, :mod:`hps_mujoco.hfield`; its tire is always unilateral). Both share the
recording and the reduction to metrics below; only the model and the per-step drive differ.

Timing: the sample k of every signal is at t_k = k dt: the state before step k, the sensors MuJoCo
evaluated from it (also for RK4, whose final ``qacc`` is not the acceleration at t_k), and the
road under it. Metrics cover t_k >= settle. Sprung mass acceleration is ``qacc`` (Euler,
implicitfast) or the body accelerometer's reading minus g (RK4).
"""

from __future__ import annotations

import math
from contextlib import nullcontext
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Callable, Sequence

import mujoco
import numpy as np

from .hfield import HfieldBatchLayout, HfieldRoad, build_hfield_batch, hfield_surface_height, make_hfield_road
from .metrics import METRIC_KEYS, RunningStats, count_entries
from .model import PlateBatchLayout, as_index, build_plate_batch, check_integrator, check_timestep
from .params import ParameterError, QuarterVehicleParams, StrutParams
from .passive import StrutHandler, passive_forces
from .roads import Road, check_covers
from .strut import StrutCoefficients, gas_limit_exceeded, strut_force_parts

# A candidate whose deflection or deflection rate passes these is declared unstable (diverged).
UNSTABLE_DEFLECTION_M = 0.5
UNSTABLE_VELOCITY_MPS = 10.0
MAX_STEPS = 50_000_000
ROAD_MODES = ("plate", "hfield")


@dataclass(frozen=True)
class RolloutSettings:
    """Time settings: duration s (total simulated), settle s (start of the metrics window),
    dt s (time step), integrator (``euler``, ``implicitfast`` or ``rk4``), chunk_steps (steps
    reduced at a time; affects memory only)."""

    duration: float = 22.0
    settle: float = 2.0
    dt: float = 1e-3
    integrator: str = "rk4"
    chunk_steps: int = 4096

    def __post_init__(self) -> None:
        check_timestep(self.dt)
        check_integrator(self.integrator)
        for name in ("duration", "settle"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ParameterError(f"{name} = {v!r} s must be a finite number >= 0")
        if self.duration <= 0:
            raise ParameterError(f"duration = {self.duration!r} s must be > 0")
        if self.duration <= self.settle:
            raise ParameterError(f"duration = {self.duration!r} s must be longer than settle = {self.settle!r} s")
        if self.duration - self.settle < 2 * self.dt:
            raise ParameterError("the metrics window (duration - settle) must hold at least two time steps")
        if self.n_steps > MAX_STEPS:
            raise ParameterError(f"duration / dt = {self.n_steps} steps exceeds the limit {MAX_STEPS}")
        if int(self.chunk_steps) < 1:
            raise ParameterError(f"chunk_steps = {self.chunk_steps!r} must be >= 1")

    @property
    def n_steps(self) -> int:
        """Number of steps (and of samples): round(duration / dt)."""
        return int(round(self.duration / self.dt))

    @property
    def settle_step(self) -> int:
        """Index of the first sample in the metrics window."""
        return int(math.ceil(self.settle / self.dt - 1e-9))


@dataclass(frozen=True)
class Traces:
    """Time histories, SI units: ``time`` (T,) s; ``road`` (T,) m; all others (T, n)."""

    time: np.ndarray
    road: np.ndarray
    sprung_position: np.ndarray
    unsprung_position: np.ndarray
    sprung_velocity: np.ndarray
    unsprung_velocity: np.ndarray
    sprung_acceleration: np.ndarray
    dynamic_tire_load: np.ndarray
    tire_force: np.ndarray
    suspension_rattle_space: np.ndarray
    strut_deflection: np.ndarray
    strut_velocity: np.ndarray
    strut_force: np.ndarray
    gas_force: np.ndarray
    damping_force: np.ndarray
    end_stop_force: np.ndarray
    gas_pressure: np.ndarray
    valve_open: np.ndarray

    def columns(self, candidate: int) -> dict[str, np.ndarray]:
        """Name -> (T,) array for one candidate (for CSV/NPZ writers and plots)."""
        out: dict[str, np.ndarray] = {"time_s": self.time, "road_m": self.road}
        for name, unit in TRACE_UNITS.items():
            out[f"{name}_{unit}"] = getattr(self, name)[:, candidate]
        return out


TRACE_UNITS = {
    "sprung_position": "m", "unsprung_position": "m", "sprung_velocity": "mps",
    "unsprung_velocity": "mps", "sprung_acceleration": "mps2", "dynamic_tire_load": "n",
    "tire_force": "n", "suspension_rattle_space": "m", "strut_deflection": "m",
    "strut_velocity": "mps", "strut_force": "n", "gas_force": "n", "damping_force": "n",
    "end_stop_force": "n", "gas_pressure": "pa", "valve_open": "bool",
}


@dataclass(frozen=True)
class BatchResult:
    """Per-candidate results of a batched rollout; every array has shape (n,).

    ``metrics`` maps each of METRIC_KEYS (SI: m/s^2, N, m) to an array, NaN where the candidate is
    unstable (check ``stable``; writers turn those into null). ``end_stop_hits`` / ``gas_limit_hits``
    count entries into the stop region / the gas model's singular region over the whole run;
    ``max_compression`` / ``max_extension`` m are the extreme strut travels from equilibrium;
    ``contact_loss_fraction`` / ``lift_off_events`` describe tire lift-off (zero for a bilateral tire).
    """

    metrics: dict[str, np.ndarray]
    stable: np.ndarray
    end_stop_hits: np.ndarray
    gas_limit_hits: np.ndarray
    stroke_exceedances: np.ndarray
    max_compression: np.ndarray
    max_extension: np.ndarray
    contact_loss_fraction: np.ndarray
    lift_off_events: np.ndarray
    settings: RolloutSettings
    traces: Traces | None = None
    info: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return int(self.stable.shape[0])

    @property
    def clean(self) -> np.ndarray:
        """Stable and never hit an end stop or the gas limit, (n,) bool."""
        return self.stable & (self.end_stop_hits == 0) & (self.gas_limit_hits == 0)

    def candidate(self, i: int) -> dict:
        """JSON-ready metrics of candidate i (None for values of an unstable candidate)."""
        ok = bool(self.stable[i])
        d: dict = {k: (float(self.metrics[k][i]) if ok else None) for k in METRIC_KEYS}
        d.update(end_stop_hits=int(self.end_stop_hits[i]), stable=ok,
                 gas_limit_hits=int(self.gas_limit_hits[i]),
                 stroke_exceedances=int(self.stroke_exceedances[i]),
                 max_compression=float(self.max_compression[i]) if ok else None,
                 max_extension=float(self.max_extension[i]) if ok else None,
                 contact_loss_fraction=float(self.contact_loss_fraction[i]),
                 lift_off_events=int(self.lift_off_events[i]))
        return d


@lru_cache(maxsize=8)
def _cached_batch(vehicles: tuple[QuarterVehicleParams, ...], dt: float, integrator: str
                  ) -> tuple[mujoco.MjModel, PlateBatchLayout]:
    # The strut designs are not part of the model, so one compiled model serves every call with
    # the same vehicles and time settings (an optimiser calls with the same batch size each time).
    return build_plate_batch(list(vehicles), dt=dt, integrator=integrator)


_HFIELD_CACHE: dict[tuple, tuple[mujoco.MjModel, HfieldBatchLayout]] = {}
_HFIELD_CACHE_SIZE = 4


def _cached_hfield_batch(vehicles: tuple[QuarterVehicleParams, ...], dt: float, integrator: str,
                         road: HfieldRoad) -> tuple[mujoco.MjModel, HfieldBatchLayout]:
    # The heightfield is part of the model, so the key includes the road grid (by digest).
    key = (vehicles, dt, integrator, road.digest, road.ncol)
    hit = _HFIELD_CACHE.pop(key, None)
    if hit is None:
        hit = build_hfield_batch(list(vehicles), road, dt=dt, integrator=integrator)
        while len(_HFIELD_CACHE) >= _HFIELD_CACHE_SIZE:
            _HFIELD_CACHE.pop(next(iter(_HFIELD_CACHE)))
    _HFIELD_CACHE[key] = hit          # most recently used last
    return hit


def _as_vehicles(vehicle: QuarterVehicleParams | Sequence[QuarterVehicleParams], n: int) -> tuple[QuarterVehicleParams, ...]:
    if isinstance(vehicle, QuarterVehicleParams):
        return (vehicle,) * n
    v = tuple(vehicle)
    if len(v) != n:
        raise ParameterError(f"{len(v)} vehicles given for {n} struts")
    return v


def simulate_batch(struts: Sequence[StrutParams], road: Road,
                   vehicle: QuarterVehicleParams | Sequence[QuarterVehicleParams] = QuarterVehicleParams(),
                   settings: RolloutSettings = RolloutSettings(), *, traces: bool = False,
                   progress: Callable[[float], None] | None = None,
                   strut_callback: bool = True, road_mode: str = "plate", speed: float | None = None,
                   hfield_spacing: float | None = None) -> BatchResult:
    """Simulate ``len(struts)`` candidates on ``road``, all in one MuJoCo model.

    struts: one StrutParams per candidate; vehicle: one for all or one per candidate; settings:
    time settings; traces: also return full time histories; progress: called with the completed
    fraction after every chunk; strut_callback=False leaves the strut force out (benchmark floor).
    road_mode: ``plate`` or ``hfield``; for ``hfield``, speed m/s is the drive speed of roads that
    have none of their own (sine, time-sampled; default 10 m/s) and hfield_spacing m the grid
    spacing (default speed * dt, at most that); both are unused by the plate mode.
    Returns a :class:`BatchResult`. A candidate that diverges is flagged unstable and frozen at
    equilibrium; the others keep their results.
    """
    n = len(struts)
    if n == 0:
        raise ParameterError("no candidates to simulate (need at least one strut design)")
    if road_mode not in ROAD_MODES:
        raise ParameterError(f"road_mode = {road_mode!r} is not one of {', '.join(ROAD_MODES)}")
    vehicles = _as_vehicles(vehicle, n)
    s = settings
    n_steps = s.n_steps
    hfield = road_mode == "hfield"
    if hfield:
        hroad = make_hfield_road(road, n_steps * s.dt, s.dt, speed=speed, spacing=hfield_spacing)
        model, lay = _cached_hfield_batch(vehicles, s.dt, s.integrator, hroad)
    else:
        check_covers(road, n_steps * s.dt)
        model, lay = _cached_batch(vehicles, s.dt, s.integrator)
    data = mujoco.MjData(model)
    mujoco.mj_fwdPosition(model, data)     # tendon lengths only: no passive stage, no foreign callback
    rest = data.ten_length[lay.strut_tendon].copy()         # strut length at static equilibrium
    coeffs = StrutCoefficients.from_params(list(struts), [v.static_strut_load for v in vehicles])

    if hfield:
        # the carriages drive at x = v t; the tire patches ride on the heightfield surface under the
        # wheels (every lane holds the same profile, so one lane's surface serves all copies)
        drive_x = np.arange(n_steps + 1) * s.dt * hroad.speed
        road_z = hfield_surface_height(model, int(lay.road_geom[0]), drive_x, float(lay.lane_y[0]))
    else:
        road_z = np.asarray(road.elevation(np.arange(n_steps + 1) * s.dt), dtype=float)
    if road_z.shape != (n_steps + 1,) or not np.all(np.isfinite(road_z)):
        raise ParameterError(f"road {road.describe()} gave non-finite elevations")
    road_rate = np.diff(road_z) / s.dt

    # the heightfield tire is always unilateral; the plate tire is as the vehicle says
    unilateral = np.ones(n, dtype=bool) if hfield else np.array([v.tire_unilateral for v in vehicles])
    handler = StrutHandler(model, data, lay.strut_tendon, rest, coeffs,
                           unilateral_tires=lay.tire_tendon[unilateral],
                           prescribed_dofs=lay.road_dof if s.integrator == "rk4" else None)
    road_q = data.qpos[as_index(lay.road_qpos)]
    road_v = data.qvel[as_index(lay.road_dof)]

    chunk = max(1, min(int(s.chunk_steps), n_steps))
    # Recorded every step, as (chunk, n) buffers, the few quantities the metrics need: strut length
    # and rate, tire length, sprung mass acceleration, all at t_k. They are read after mj_step:
    # with Euler/implicitfast, MuJoCo's ten_length, ten_velocity and qacc are then the ones computed
    # from the state at t_k; after RK4 they belong to its last stage, so RK4 reads the tendon
    # sensors and the body accelerometer instead (sensors are evaluated in the first stage, at t_k;
    # the accelerometer reads proper acceleration, so g is subtracted). Full qpos/qvel rows (the
    # state at t_k, before the step) are recorded only for traces.
    # whole MjData arrays are copied (one contiguous copy each is cheaper than strided gathers);
    # `signals` then picks each copy's entries out of a chunk by basic slicing
    if s.integrator == "rk4":
        sources = [data.sensordata]
        signals = [(0, as_index(lay.strut_length_sensor)), (0, as_index(lay.strut_rate_sensor)),
                   (0, as_index(lay.tire_length_sensor)), (0, as_index(lay.accelerometer_z))]
        acc_offset = vehicles[0].gravity
    else:
        sources = [data.ten_length, data.ten_velocity, data.qacc]
        signals = [(0, as_index(lay.strut_tendon)), (1, as_index(lay.strut_tendon)),
                   (0, as_index(lay.tire_tendon)), (2, as_index(lay.sprung_dof))]
        acc_offset = 0.0
    bufs = [np.empty((chunk, v.shape[0])) for v in sources]
    after = list(zip(bufs, sources))
    qpos, qvel = data.qpos, data.qvel
    before = [(np.empty((chunk, model.nq)), qpos), (np.empty((chunk, model.nv)), qvel)] if traces else []
    step = mujoco.mj_step

    stats = {k: RunningStats(n) for k in ("sma", "dtl", "srs")}
    stable = np.ones(n, dtype=bool)
    stop_hits = np.zeros(n, dtype=int)
    gas_hits = np.zeros(n, dtype=int)
    stroke_hits = np.zeros(n, dtype=int)
    beyond = np.zeros(n, dtype=bool)
    lift_offs = np.zeros(n, dtype=int)
    no_contact = np.zeros(n, dtype=int)
    in_stop = np.zeros(n, dtype=bool)
    in_gas = np.zeros(n, dtype=bool)
    airborne = np.zeros(n, dtype=bool)
    max_comp = np.full(n, -np.inf)
    max_ext = np.full(n, -np.inf)
    kept: list[dict[str, np.ndarray]] = []
    static_tire = lay.tire_stiffness * lay.tire_spring_length
    settle_step = s.settle_step

    any_unilateral = bool(unilateral.any())
    stops_at_travel = bool(np.all(coeffs.x_comp == coeffs.travel_comp) and np.all(coeffs.x_ext == coeffs.travel_ext))

    def reduce(k0: int, rows: int) -> None:
        # reduce a chunk of recorded samples to the running metrics and event counts, with as few
        # passes over the (rows, n) arrays as possible (this is a visible share of a rollout)
        nonlocal in_stop, in_gas, airborne, beyond
        strut_len, strut_rate, tire_len, acc = (bufs[i][:rows, sel] for i, sel in signals)
        sma = acc - acc_offset if acc_offset else acc
        srs = strut_len - rest                       # x_s - x_u from equilibrium; compression x = -srs
        tire = lay.tire_stiffness * (lay.tire_spring_length - tire_len)
        if any_unilateral:
            tire = np.where(unilateral, np.maximum(tire, 0.0), tire)
        dtl = tire - static_tire
        srs_lo, srs_hi = srs.min(axis=0), srs.max(axis=0)
        x_hi, x_lo = -srs_lo, -srs_hi
        v_lo, v_hi = strut_rate.min(axis=0), strut_rate.max(axis=0)
        # NaN fails every comparison, so a non-finite sample counts as divergence too
        ok = ((np.maximum(x_hi, -x_lo) < UNSTABLE_DEFLECTION_M)
              & (np.maximum(v_hi, -v_lo) < UNSTABLE_VELOCITY_MPS) & np.isfinite(sma.sum(axis=0)))
        newly = ~ok & stable
        if newly.any():
            stable[newly] = False
            # freeze the diverged copies at equilibrium so they stay bounded for the rest of the run
            qpos[lay.sprung_qpos[newly]] = 0.0
            qpos[lay.unsprung_qpos[newly]] = 0.0
            qvel[lay.sprung_dof[newly]] = 0.0
            qvel[lay.unsprung_dof[newly]] = 0.0
        # event counts; each test is skipped when no candidate can have crossed in this chunk
        if np.any(x_hi > coeffs.travel_comp) or np.any(x_lo < -coeffs.travel_ext) or beyond.any():
            x = -srs
            c, beyond = count_entries((x > coeffs.travel_comp) | (x < -coeffs.travel_ext), beyond)
            stroke_hits[:] += c
            if stops_at_travel:
                stop_hits[:] += c
        if not stops_at_travel and (np.any(x_hi > coeffs.x_comp) or np.any(x_lo < -coeffs.x_ext) or in_stop.any()):
            x = -srs
            c, in_stop = count_entries((x > coeffs.x_comp) | (x < -coeffs.x_ext), in_stop)
            stop_hits[:] += c
        if np.any(x_hi > coeffs.x_gas_lim) or in_gas.any():
            c, in_gas = count_entries(gas_limit_exceeded(-srs, coeffs), in_gas)
            gas_hits[:] += c
        air = None
        if any_unilateral:
            air = unilateral & (tire <= 0.0)
            c, airborne = count_entries(air, airborne)
            lift_offs[:] += c
        np.maximum(max_comp, x_hi, out=max_comp)
        np.maximum(max_ext, -x_lo, out=max_ext)
        w0 = max(0, settle_step - k0)
        if w0 < rows:
            stats["sma"].update(sma[w0:])
            stats["dtl"].update(dtl[w0:])
            stats["srs"].update(srs[w0:], (srs_lo, srs_hi) if w0 == 0 else None)
            if air is not None:
                no_contact[:] += air[w0:].sum(axis=0)
        if traces:
            q, v = before[0][0][:rows], before[1][0][:rows]
            kept.append(dict(road=q[:, lay.road_qpos[0]].copy(), xs=q[:, lay.sprung_qpos], xu=q[:, lay.unsprung_qpos],
                             vs=v[:, lay.sprung_dof], vu=v[:, lay.unsprung_dof], sma=np.array(sma), dtl=dtl,
                             tire=tire, srs=srs, x=-srs, xdot=-strut_rate.copy()))

    # joints whose motion is prescribed before every step: (view into qpos/qvel, value per step)
    prescribed = [(road_q, road_z), (road_v, road_rate)]
    if hfield:
        prescribed += [(data.qpos[as_index(lay.drive_qpos)], drive_x),
                       (data.qvel[as_index(lay.drive_dof)], np.full(n_steps, hroad.speed))]
    with passive_forces(data, handler) if strut_callback else nullcontext():
        j = 0
        k0 = 0
        for k in range(n_steps):
            for view, values in prescribed:
                view[:] = values[k]
            for buf, view in before:
                buf[j] = view
            step(model, data)
            for buf, view in after:
                buf[j] = view
            j += 1
            if j == chunk or k == n_steps - 1:
                reduce(k0, j)
                k0 += j
                j = 0
                if progress is not None:
                    progress((k + 1) / n_steps)
    if data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number or data.warning[mujoco.mjtWarning.mjWARN_BADQPOS].number \
            or data.warning[mujoco.mjtWarning.mjWARN_BADQVEL].number:
        raise RuntimeError("MuJoCo reset the simulation after a non-finite state; results are invalid")

    metrics = {
        "rms_sma": stats["sma"].rms, "rms_dtl": stats["dtl"].rms, "rms_srs": stats["srs"].rms,
        "pkpk_sma": stats["sma"].pkpk, "pkpk_dtl": stats["dtl"].pkpk, "pkpk_srs": stats["srs"].pkpk,
        "peak_abs_srs": stats["srs"].peak_abs,
    }
    metrics = {k: np.where(stable, v, np.nan) for k, v in metrics.items()}
    window = max(stats["sma"].count, 1)
    tr = _assemble_traces(kept, s, coeffs) if traces else None
    return BatchResult(metrics=metrics, stable=stable, end_stop_hits=stop_hits, gas_limit_hits=gas_hits,
                       stroke_exceedances=stroke_hits,
                       max_compression=max_comp, max_extension=max_ext,
                       contact_loss_fraction=no_contact / window, lift_off_events=lift_offs,
                       settings=s, traces=tr,
                       info={"road": road.describe(), "n_steps": n_steps, "n_candidates": n, "road_mode": road_mode,
                             **({"hfield": hroad.info()} if hfield else {})})


def _assemble_traces(kept: list[dict[str, np.ndarray]], s: RolloutSettings, coeffs: StrutCoefficients) -> Traces:
    cat = {k: np.concatenate([c[k] for c in kept]) for k in kept[0]}
    parts = strut_force_parts(cat["x"], cat["xdot"], coeffs)
    return Traces(time=np.arange(cat["road"].shape[0]) * s.dt, road=cat["road"],
                  sprung_position=cat["xs"], unsprung_position=cat["xu"], sprung_velocity=cat["vs"],
                  unsprung_velocity=cat["vu"], sprung_acceleration=cat["sma"],
                  dynamic_tire_load=cat["dtl"], tire_force=cat["tire"],
                  suspension_rattle_space=cat["srs"], strut_deflection=cat["x"],
                  strut_velocity=cat["xdot"], strut_force=parts["total"], gas_force=parts["gas"],
                  damping_force=parts["damping"], end_stop_force=parts["end_stop"],
                  gas_pressure=parts["pressure"], valve_open=parts["valve_open"])
