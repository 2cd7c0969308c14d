"""Rerun recordings (.rrd) of rollouts and optimisation studies, written without a viewer.

Open a recording with the viewer that ships with rerun-sdk: ``rerun PATH.rrd``
(or ``python -m rerun PATH.rrd``). The recording carries a default blueprint (the layout the
viewer opens on); "Reset blueprint" in the viewer returns to it.

Entity paths and timelines (``<label>`` is a candidate's label, ``c0``, ``c1``, ... by default;
labels are reduced to the characters ``A-Z a-z 0-9 _ - .``):

timeline ``sim_time`` (a duration, seconds from the start of the rollout), sent with
``send_columns``, one row per (decimated) trace sample:

    sim/road                      road elevation under the tire, m (shared: every candidate
                                  of a batch sees the same road)
    sim/<label>/sprung_position   body displacement from static equilibrium, m
    sim/<label>/unsprung_position wheel displacement from static equilibrium, m
    sim/<label>/sma               sprung mass acceleration, m/s^2
    sim/<label>/dtl               dynamic tire load, kN
    sim/<label>/srs               suspension rattle space, m
    sim/<label>/strut_force/total    strut force, kN (extension positive as in the traces)
    sim/<label>/strut_force/gas      its gas-spring part, kN
    sim/<label>/strut_force/damping  its damping (orifice + check valve) part, kN
    sim/<label>/strut_force/end_stop its end-stop part, kN
    sim/<label>/gas_pressure      gas pressure, MPa
    sim/<label>/valve_open        check valve open (1) or closed (0)

3-D, same timeline, decimated to ``rate_3d_hz`` (50 Hz by default): static ``Boxes3D`` with a
``Transform3D`` translation per sample (z up, m, sizes of ``mjcf/*.xml``; candidate i stands at
x = 3 i m like the batch model's copies):

    world/<label>                 static offset of the candidate
    world/<label>/plate           road plate (top face at the road elevation)
    world/<label>/wheel           wheel (centre 0.7 m above the plate at equilibrium)
    world/<label>/body            sprung body (centre 1.6 m at equilibrium)

timeline ``generation`` (a sequence, 1 = after the first generation), one row per generation:

    optimise/archive/front        Points2D of the feasible front (archive.csv) in objective
                                  space, normalised: (RMS SMA / ref, RMS DTL / ref); the 2-D view's
                                  y axis points down (rerun convention). Hover for the design.
    optimise/archive/initial      static marker at (1, 1) when the reference is the initial design
    optimise/archive/axes         static axis arrows with the reference values in their labels
    optimise/front/min_rms_sma    best RMS SMA on the front, m/s^2 (NaN for an empty front)
    optimise/front/min_rms_dtl    best RMS DTL on the front, kN
    optimise/hypervolume, optimise/archive_size, optimise/feasible_fraction,
    optimise/evaluations          the columns of log.csv

Several rollouts or studies share one recording under other prefixes: ``hps reproduce``
(:func:`record_reproduction`) logs its class-C and bump rollouts under ``sim/class_c``,
``world/class_c`` and ``sim/bump``, ``world/bump``, and each study under ``optimise/<algorithm>``.

Size: a 22 s rollout at dt = 1 ms (22 000 samples) takes about 5.7 MB per candidate at full rate
(the 12 series dominate; the 50 Hz 3-D part is about 80 kB); ``decimate=5`` gives about 1.3 MB.

Only this package imports rerun; ``hps_mujoco`` never does.
"""

from __future__ import annotations

import csv
import json
import math
import re
import uuid
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from hps_mujoco.output import check_writable, staged
from hps_mujoco.params import ParameterError

APPLICATION_ID = "hps-mujoco"
SIM_TIMELINE = "sim_time"
GENERATION_TIMELINE = "generation"

# Geometry of mjcf/quarter_vehicle.xml and mjcf/plate_road.xml (half sizes and equilibrium centres, m);
# the wheel cylinder (radius 0.7, half width 0.3) is drawn as its bounding box.
PLATE_HALF_SIZE = (1.0, 0.6, 0.02)
PLATE_CENTRE_Z = -0.02
WHEEL_HALF_SIZE = (0.7, 0.3, 0.7)
WHEEL_CENTRE_Z = 0.7
BODY_HALF_SIZE = (0.9, 0.7, 0.25)
BODY_CENTRE_Z = 1.6
COPY_SPACING_M = 3.0  # = hps_mujoco.model.COPY_SPACING_M

# Candidate colours (matplotlib's tab10).
PALETTE = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
           (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207))

# trace series: entity suffix -> (Traces attribute, scale to the logged unit, unit, title)
SERIES: dict[str, tuple[str, float, str, str]] = {
    "sprung_position": ("sprung_position", 1.0, "m", "sprung position"),
    "unsprung_position": ("unsprung_position", 1.0, "m", "unsprung position"),
    "sma": ("sprung_acceleration", 1.0, "m/s^2", "SMA"),
    "dtl": ("dynamic_tire_load", 1e-3, "kN", "DTL"),
    "srs": ("suspension_rattle_space", 1.0, "m", "SRS"),
    "strut_force/total": ("strut_force", 1e-3, "kN", "strut force"),
    "strut_force/gas": ("gas_force", 1e-3, "kN", "gas force"),
    "strut_force/damping": ("damping_force", 1e-3, "kN", "damping force"),
    "strut_force/end_stop": ("end_stop_force", 1e-3, "kN", "end-stop force"),
    "gas_pressure": ("gas_pressure", 1e-6, "MPa", "gas pressure"),
    "valve_open": ("valve_open", 1.0, "1 = open", "valve open"),
}

_LABEL_BAD = re.compile(r"[^A-Za-z0-9_.\-]+")


# ---------------------------------------------------------------------------------------------
# helpers

def _color(i: int, shade: float = 0.0) -> tuple[int, int, int]:
    """Candidate colour; shade > 0 blends toward white, < 0 toward black."""
    c = np.asarray(PALETTE[i % len(PALETTE)], dtype=float)
    c = c + (255.0 - c) * shade if shade >= 0 else c * (1.0 + shade)
    return tuple(int(round(v)) for v in np.clip(c, 0, 255))


def entity_labels(labels: Sequence[str] | None, n: int) -> list[str]:
    """Entity-path-safe, unique labels for n candidates (``c0``, ``c1``, ... when None)."""
    if labels is None:
        return [f"c{i}" for i in range(n)]
    labels = [str(x) for x in labels]
    if len(labels) != n:
        raise ParameterError(f"{len(labels)} labels given for {n} candidates")
    out: list[str] = []
    for i, lab in enumerate(labels):
        s = _LABEL_BAD.sub("_", lab.strip()).strip("_") or f"c{i}"
        if s in (".", ".."):
            s = f"c{i}"
        base, k = s, 2
        while s in out:
            s = f"{base}_{k}"
            k += 1
        out.append(s)
    return out


def _duration_ns(t: np.ndarray) -> np.ndarray:
    # rerun converts float seconds by truncation; round to whole nanoseconds first
    return np.round(np.asarray(t, dtype=float) * 1e9).astype(np.int64).astype("timedelta64[ns]")


def _sim_time(t: np.ndarray) -> rr.TimeColumn:
    return rr.TimeColumn(SIM_TIMELINE, duration=_duration_ns(t))


def _send_scalars(rec: rr.RecordingStream, path: str, index: rr.TimeColumn, values: np.ndarray) -> None:
    rec.send_columns(path, indexes=[index],
                     columns=rr.Scalars.columns(scalars=np.ascontiguousarray(values, dtype=np.float64)),
                     strict=True)


def check_rrd_path(path: str | Path, what: str = "--rerun") -> Path:
    """Validate a recording path before any work: it ends in ``.rrd``, its folder exists and it
    is not a folder. Raises ParameterError."""
    return check_writable(path, (".rrd",), what)


# ---------------------------------------------------------------------------------------------
# simulation traces

def log_traces(rec: rr.RecordingStream, traces: Any, labels: Sequence[str] | None = None,
               max_candidates: int = 8, decimate: int = 1, prefix: str = "sim", *,
               world: str = "world", rate_3d_hz: float | None = 50.0, exaggerate_3d: float = 1.0,
               index_offset: int = 0) -> list[str]:
    """Log the time histories of a :class:`hps_mujoco.rollout.Traces` on timeline ``sim_time``.

    labels: one per candidate of ``traces`` (default ``c0``, ``c1``, ...); the first
    ``max_candidates`` are logged. decimate: keep every decimate-th sample of the scalar series
    (1 = all). rate_3d_hz: sample rate of the 3-D boxes (None or 0: no 3-D part); never finer than
    the series. exaggerate_3d: scale of the displacements in 3-D (1 = true scale). index_offset:
    colour/x-position index of the first candidate (to log several batches into one recording).
    Returns the labels logged (the entity path parts).
    """
    time = np.asarray(traces.time, dtype=float)
    T = int(time.shape[0])
    if T == 0:
        raise ParameterError("the traces hold no samples")
    n = int(np.asarray(traces.sprung_position).reshape(T, -1).shape[1])
    names = entity_labels(labels, n)
    decimate = int(decimate)
    if decimate < 1:
        raise ParameterError(f"decimate = {decimate} must be >= 1")
    if int(max_candidates) < 1:
        raise ParameterError(f"max_candidates = {max_candidates} must be >= 1")
    if not (math.isfinite(exaggerate_3d) and exaggerate_3d > 0):
        raise ParameterError(f"exaggerate_3d = {exaggerate_3d!r} must be > 0")
    keep = min(n, int(max_candidates))
    names = names[:keep]

    sel = np.arange(0, T, decimate)
    idx = _sim_time(time[sel])
    rec.log(f"{prefix}/road", rr.SeriesLines(names="road [m]", colors=(90, 90, 90)), static=True, strict=True)
    _send_scalars(rec, f"{prefix}/road", idx, np.asarray(traces.road, dtype=float)[sel])

    shades = {"strut_force/gas": 0.45, "strut_force/damping": -0.45, "strut_force/end_stop": 0.75,
              "unsprung_position": -0.4}
    for j, lab in enumerate(names):
        ci = index_offset + j
        for suffix, (attr, scale, unit, title) in SERIES.items():
            values = np.asarray(getattr(traces, attr)).reshape(T, -1)[sel, j].astype(np.float64) * scale
            path = f"{prefix}/{lab}/{suffix}"
            style: dict[str, Any] = {"names": f"{lab} {title} [{unit}]", "colors": _color(ci, shades.get(suffix, 0.0))}
            if suffix == "valve_open":
                style["interpolation_mode"] = "StepAfter"
            rec.log(path, rr.SeriesLines(**style), static=True, strict=True)
            _send_scalars(rec, path, idx, values)

    if rate_3d_hz:
        _log_boxes(rec, traces, names, time, decimate, float(rate_3d_hz), exaggerate_3d, world, index_offset)
    return names


def _log_boxes(rec: rr.RecordingStream, traces: Any, names: list[str], time: np.ndarray, decimate: int,
               rate_hz: float, scale: float, world: str, index_offset: int) -> None:
    T = time.shape[0]
    dt = float(time[1] - time[0]) if T > 1 else 1.0
    step = max(decimate, int(round(1.0 / (rate_hz * dt))) if rate_hz > 0 else T)
    sel = np.arange(0, T, step)
    idx = _sim_time(time[sel])
    rec.log(world, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True, strict=True)
    road = np.asarray(traces.road, dtype=float)[sel]
    xs = np.asarray(traces.sprung_position).reshape(T, -1)
    xu = np.asarray(traces.unsprung_position).reshape(T, -1)
    for j, lab in enumerate(names):
        ci = index_offset + j
        base = f"{world}/{lab}"
        rec.log(base, rr.Transform3D(translation=(COPY_SPACING_M * ci, 0.0, 0.0)), static=True, strict=True)
        parts = (("plate", PLATE_HALF_SIZE, PLATE_CENTRE_Z, road, (110, 110, 120)),
                 ("wheel", WHEEL_HALF_SIZE, WHEEL_CENTRE_Z, xu[sel, j], (40, 40, 40)),
                 ("body", BODY_HALF_SIZE, BODY_CENTRE_Z, xs[sel, j], _color(ci)))
        for part, half, z0, disp, color in parts:
            path = f"{base}/{part}"
            rec.log(path, rr.Boxes3D(half_sizes=[half], colors=[color], labels=[lab] if part == "body" else None,
                                     fill_mode="solid"), static=True, strict=True)
            tr = np.zeros((sel.shape[0], 3))
            tr[:, 2] = z0 + scale * np.nan_to_num(np.asarray(disp, dtype=float))
            rec.send_columns(path, indexes=[idx], columns=rr.Transform3D.columns(translation=tr), strict=True)


def log_summaries(rec: rr.RecordingStream, labels: Sequence[str], rows: Sequence[Mapping[str, Any]],
                  prefix: str = "sim") -> None:
    """Log one static markdown table per candidate at ``<prefix>/<label>/summary`` (e.g. the
    design and metrics dicts that ``hps simulate`` prints)."""
    for lab, row in zip(labels, rows):
        lines = ["| quantity | value |", "|---|---|"]
        for k, v in row.items():
            lines.append(f"| {k} | {'-' if v is None else (f'{v:.6g}' if isinstance(v, float) else v)} |")
        rec.log(f"{prefix}/{lab}/summary", rr.TextDocument("\n".join(lines), media_type=rr.MediaType.MARKDOWN),
                static=True, strict=True)


# ---------------------------------------------------------------------------------------------
# optimisation archive

def _read_csv(path: Path) -> dict[str, np.ndarray]:
    try:
        with open(path, newline="") as fh:
            reader = csv.DictReader(fh)
            rows = list(reader)
            fields = reader.fieldnames or []
    except FileNotFoundError:
        raise ParameterError(f"{str(path)!r} does not exist") from None
    out: dict[str, np.ndarray] = {}
    for f in fields:
        try:
            out[f] = np.array([float(r[f]) if r[f] not in ("", None) else np.nan for r in rows], dtype=float)
        except ValueError:
            raise ParameterError(f"{str(path)!r}: column {f!r} is not numeric") from None
    return out


def _as_columns(data: Any) -> dict[str, np.ndarray]:
    if isinstance(data, (str, Path)):
        return _read_csv(Path(data))
    if isinstance(data, Mapping):
        return {k: np.asarray(v, dtype=float).reshape(-1) for k, v in data.items()}
    rows = list(data)
    if not rows:
        return {}
    return {k: np.array([np.nan if r.get(k) is None else float(r[k]) for r in rows]) for k in rows[0]}


def _initial_reference(folder: Path) -> tuple[float, float] | None:
    try:
        sel = json.loads((folder / "selected.json").read_text())
        f = sel["initial"]["final"]
        ref = (float(f["rms_sma"]), float(f["rms_dtl"]))
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return ref if all(math.isfinite(v) and v > 0 for v in ref) else None


def log_archive(rec: rr.RecordingStream, archive: Any, log_rows: Any = None, prefix: str = "optimise", *,
                reference: tuple[float, float] | None = None) -> int:
    """Log an optimisation's archive on timeline ``generation``.

    archive: a study folder (reads archive.csv, log.csv and, for the reference, selected.json),
    the path of archive.csv, a mapping of columns or a list of row dicts with the columns
    generation, d0_mm, dv1_mm, h0_mm, rms_sma (m/s^2), rms_dtl (N). log_rows: log.csv (path,
    columns or rows: generation, evaluations, hypervolume, archive_size, feasible_fraction), or
    None (the folder's log.csv if there is one). reference: (rms_sma, rms_dtl) the 2-D front is
    divided by; default the initial design's (selected.json), else the archive's largest values.
    Returns the number of generations logged.
    """
    folder: Path | None = None
    if isinstance(archive, (str, Path)) and Path(archive).is_dir():
        folder = Path(archive)
        archive = folder / "archive.csv"
        if log_rows is None and (folder / "log.csv").exists():
            log_rows = folder / "log.csv"
    elif isinstance(archive, (str, Path)):
        folder = Path(archive).parent
    arc = _as_columns(archive)
    missing = {"generation", "rms_sma", "rms_dtl"} - set(arc)
    if arc and missing:
        raise ParameterError(f"archive lacks the columns {', '.join(sorted(missing))}")
    lg = _as_columns(log_rows) if log_rows is not None else {}
    if lg and "generation" not in lg:
        raise ParameterError("log lacks the column generation")

    gen_a = arc.get("generation", np.empty(0)).astype(int) if arc else np.empty(0, dtype=int)
    gens = np.unique(np.concatenate([gen_a, lg["generation"].astype(int) if lg else np.empty(0, dtype=int)]))
    if gens.size == 0:
        raise ParameterError("the archive and the log hold no generation")
    if gens.min() >= 1:  # one row per generation 1..G, also for generations with an empty front
        gens = np.arange(1, int(gens.max()) + 1)
    index = rr.TimeColumn(GENERATION_TIMELINE, sequence=gens)

    sma = arc.get("rms_sma", np.empty(0))
    dtl = arc.get("rms_dtl", np.empty(0))
    ref_is_initial = False
    if reference is None and folder is not None:
        reference = _initial_reference(folder)
        ref_is_initial = reference is not None
    if reference is None:
        fin = np.isfinite(sma) & np.isfinite(dtl)
        reference = (float(np.max(sma[fin])) if fin.any() else 1.0, float(np.max(dtl[fin])) if fin.any() else 1.0)
    ref_sma, ref_dtl = (float(v) for v in reference)
    if not (math.isfinite(ref_sma) and math.isfinite(ref_dtl) and ref_sma > 0 and ref_dtl > 0):
        raise ParameterError(f"reference = {reference!r} must hold two finite values > 0")

    # front per generation (rows sorted by generation; generations without rows get empty batches)
    order = np.argsort(gen_a, kind="stable")
    gsorted = gen_a[order]
    counts = np.array([int(np.sum(gsorted == g)) for g in gens])
    in_gens = np.isin(gsorted, gens)
    order = order[in_gens]
    front = f"{prefix}/archive/front"
    rec.log(front, rr.Points2D.from_fields(radii=0.012, colors=[_color(1)], show_labels=False), static=True,
            strict=True)
    if counts.sum() > 0:
        pos = np.column_stack([sma[order] / ref_sma, dtl[order] / ref_dtl])
        labels = []
        for i in order:
            d = ", ".join(f"{k[:-3]} {arc[k][i]:.3f} mm" for k in ("d0_mm", "dv1_mm", "h0_mm") if k in arc)
            labels.append(f"{d}; RMS SMA {sma[i]:.4f} m/s^2, RMS DTL {dtl[i] * 1e-3:.4f} kN")
        rec.send_columns(front, indexes=[index],
                         columns=rr.Points2D.columns(positions=pos, labels=labels).partition(counts), strict=True)
    # static reference frame of the 2-D view
    ax = f"{prefix}/archive/axes"
    rec.log(ax, rr.Arrows2D(origins=[[0.0, 0.0], [0.0, 0.0]], vectors=[[1.5, 0.0], [0.0, 1.5]],
                            colors=[(150, 150, 150), (150, 150, 150)], radii=0.004,
                            labels=[f"RMS SMA / {ref_sma:.4g} m/s^2", f"RMS DTL / {ref_dtl * 1e-3:.4g} kN (down)"],
                            show_labels=True), static=True, strict=True)
    if ref_is_initial:
        rec.log(f"{prefix}/archive/initial", rr.Points2D([[1.0, 1.0]], radii=0.02, colors=[(214, 39, 40)],
                                                         labels=["initial design"], show_labels=True),
                static=True, strict=True)

    # best objective values on the front per generation
    best_sma = np.full(gens.shape, np.nan)
    best_dtl = np.full(gens.shape, np.nan)
    for k, g in enumerate(gens):
        m = gen_a == g
        if m.any():
            best_sma[k] = np.nanmin(sma[m]) if np.isfinite(sma[m]).any() else np.nan
            best_dtl[k] = np.nanmin(dtl[m]) * 1e-3 if np.isfinite(dtl[m]).any() else np.nan
    for name, vals, unit, c in (("min_rms_sma", best_sma, "m/s^2", 0), ("min_rms_dtl", best_dtl, "kN", 1)):
        path = f"{prefix}/front/{name}"
        rec.log(path, rr.SeriesLines(names=f"{name} [{unit}]", colors=_color(c)), static=True, strict=True)
        _send_scalars(rec, path, index, vals)

    # log.csv columns, on the same generations
    if lg:
        lgen = lg["generation"].astype(int)
        for k, (name, unit) in enumerate((("hypervolume", "normalised"), ("archive_size", "designs"),
                                          ("feasible_fraction", "1"), ("evaluations", "rollouts"))):
            if name not in lg:
                continue
            vals = np.full(gens.shape, np.nan)
            pos_in = np.searchsorted(gens, lgen)
            ok = (pos_in < gens.size) & (gens[np.minimum(pos_in, gens.size - 1)] == lgen)
            vals[pos_in[ok]] = lg[name][ok]
            path = f"{prefix}/{name}"
            rec.log(path, rr.SeriesLines(names=f"{name} [{unit}]", colors=_color(k + 2)), static=True, strict=True)
            _send_scalars(rec, path, index, vals)
    return int(gens.size)


# ---------------------------------------------------------------------------------------------
# blueprint

def _simulation_part(prefix: str, world: str, labels: Sequence[str], title: str) -> rrb.Container:
    def ts(name: str, suffixes: Iterable[str], road: bool = False) -> rrb.TimeSeriesView:
        contents = ([f"/{prefix}/road"] if road else []) + [f"/{prefix}/{lab}/{s}" for lab in labels for s in suffixes]
        return rrb.TimeSeriesView(origin="/", contents=contents, name=name)

    return rrb.Horizontal(
        rrb.Tabs(
            rrb.Vertical(ts("Sprung mass acceleration [m/s^2]", ["sma"]), ts("Dynamic tire load [kN]", ["dtl"]),
                         ts("Suspension rattle space [m]", ["srs"]), name="Ride and road holding"),
            rrb.Vertical(ts("Strut force: total, gas, damping, end stop [kN]",
                            ["strut_force/total", "strut_force/gas", "strut_force/damping", "strut_force/end_stop"]),
                         ts("Gas pressure [MPa]", ["gas_pressure"]), ts("Check valve open", ["valve_open"]),
                         row_shares=[2, 1, 1], name="Strut"),
            active_tab=0),
        rrb.Vertical(rrb.Spatial3DView(origin=f"/{world}", name="Quarter vehicles (3-D)"),
                     ts("Road and positions [m]", ["sprung_position", "unsprung_position"], road=True),
                     row_shares=[3, 2]),
        column_shares=[3, 2], name=title)


def _optimisation_part(opt_prefix: str, title: str) -> rrb.Container:
    def ots(name: str, path: str) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(origin="/", contents=[f"/{opt_prefix}/{path}"], name=name)

    return rrb.Horizontal(
        rrb.Spatial2DView(origin=f"/{opt_prefix}/archive",
                          name="Archive per generation: RMS SMA (right) vs RMS DTL (down), normalised"),
        rrb.Vertical(ots("Hypervolume", "hypervolume"), ots("Archive size", "archive_size"),
                     ots("Feasible fraction", "feasible_fraction"),
                     rrb.Tabs(ots("Best RMS SMA [m/s^2]", "front/min_rms_sma"),
                              ots("Best RMS DTL [kN]", "front/min_rms_dtl"))),
        column_shares=[3, 2], name=title)


def blueprint_for(simulations: Sequence[tuple[str, str, Sequence[str], str]] = (),
                  optimisations: Sequence[tuple[str, str]] = (), *, simulation_first: bool = False) -> rrb.Blueprint:
    """A blueprint with one top-level tab per simulation ``(prefix, world, labels, title)`` and per
    optimisation ``(prefix, title)``; the first tab is active and the time panel shows its
    timeline (``sim_time`` or ``generation``)."""
    sims = [_simulation_part(p, w, list(labs), t) for p, w, labs, t in simulations if len(labs)]
    opts = [_optimisation_part(p, t) for p, t in optimisations]
    parts = sims + opts if simulation_first else opts + sims
    if not parts:
        return rrb.Blueprint(auto_layout=True, auto_views=True)
    root = parts[0] if len(parts) == 1 else rrb.Tabs(*parts, active_tab=0)
    timeline = SIM_TIMELINE if (sims and (simulation_first or not opts)) else GENERATION_TIMELINE
    return rrb.Blueprint(root, rrb.TimePanel(timeline=timeline), collapse_panels=False)


def default_blueprint(labels: Sequence[str], has_optimisation: bool = False, prefix: str = "sim",
                      world: str = "world", opt_prefix: str = "optimise") -> rrb.Blueprint:
    """The layout the viewer opens on.

    Simulation (labels given): time series of SMA / DTL / SRS (first tab) and of strut force split
    into total / gas / damping / end-stop, gas pressure and valve state (second tab), beside the
    3-D quarter vehicles and the road and positions; time panel on ``sim_time``.
    Optimisation: the archive in objective space per generation, with hypervolume, archive size,
    feasible fraction and the best objectives; time panel on ``generation``. With both, they are
    two top-level tabs, the optimisation first (switch the timeline to ``sim_time`` for the other).
    """
    sims = [(prefix, world, list(labels), "Simulation (timeline: sim_time)")] if len(labels) else []
    opts = [(opt_prefix, "Optimisation (timeline: generation)")] if has_optimisation else []
    return blueprint_for(sims, opts)


# ---------------------------------------------------------------------------------------------
# files

def save_recording(path: str | Path, build: Callable[[rr.RecordingStream], Any], *,
                   blueprint: rrb.Blueprint | None = None, application_id: str = APPLICATION_ID,
                   recording_name: str | None = None) -> Path:
    """Record into ``path`` (.rrd) without a viewer: create a RecordingStream, call
    ``build(rec)``, send the blueprint (``blueprint``, else what ``build`` returns if it is an
    ``rrb.Blueprint``), and move the finished file into place atomically. If anything raises,
    no file (partial or temporary) is left and an existing ``path`` is untouched."""
    p = check_rrd_path(path, "recording")
    rec = rr.RecordingStream(application_id, recording_id=uuid.uuid4())
    if not rec.is_enabled():
        raise ParameterError("rerun logging is disabled in this environment (RERUN=off); no recording written")
    with staged(p) as tmp:
        try:
            rec.save(tmp)
            if recording_name:
                rec.send_recording_name(recording_name)
            out = build(rec)
            bp = blueprint if blueprint is not None else (out if isinstance(out, rrb.Blueprint) else None)
            if bp is not None:
                rec.send_blueprint(bp, make_active=True, make_default=True)
            rec.flush()
        finally:
            rec.disconnect()  # closes the file and writes its footer (also on failure)
    return p


def record_simulation(path: str | Path, result: Any, labels: Sequence[str] | None = None, *,
                      rows: Sequence[Mapping[str, Any]] | None = None, max_candidates: int = 8,
                      decimate: int = 1, rate_3d_hz: float | None = 50.0, exaggerate_3d: float = 1.0,
                      recording_name: str | None = "hps simulate") -> Path:
    """Save a :class:`hps_mujoco.rollout.BatchResult` (run with ``traces=True``) to ``path``.
    rows: optional per-candidate dicts (design and metrics) shown as static markdown tables."""
    p = check_rrd_path(path)
    if getattr(result, "traces", None) is None:
        raise ParameterError("the result holds no traces; simulate with traces=True to record it")

    def build(rec: rr.RecordingStream) -> rrb.Blueprint:
        names = log_traces(rec, result.traces, labels, max_candidates=max_candidates, decimate=decimate,
                           rate_3d_hz=rate_3d_hz, exaggerate_3d=exaggerate_3d)
        if rows is not None:
            log_summaries(rec, names, list(rows)[:len(names)])
        return default_blueprint(names, has_optimisation=False)

    return save_recording(p, build, recording_name=recording_name)


def selected_designs(out_dir: str | Path) -> tuple[list[str], list[tuple[float, float, float]]]:
    """(labels, designs mm) of the initial, weighted and knee designs in a study's selected.json."""
    try:
        sel = json.loads((Path(out_dir) / "selected.json").read_text())
    except (OSError, ValueError) as e:
        raise ParameterError(f"cannot read selected.json in {str(out_dir)!r}: {e}") from None
    labels, designs = [], []
    for name in ("initial", "weighted", "knee"):
        d = sel.get(name)
        if isinstance(d, Mapping) and all(k in d for k in ("d0_mm", "dv1_mm", "h0_mm")):
            labels.append(name)
            designs.append((float(d["d0_mm"]), float(d["dv1_mm"]), float(d["h0_mm"])))
    return labels, designs


def _final_settings(out_dir: Path):
    from optimise.problem import StudySettings

    try:
        cfg = json.loads((out_dir / "front.json").read_text())["config"]["final"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise ParameterError(f"cannot read the final-fidelity settings from front.json in {str(out_dir)!r}: {e}") from None
    known = set(StudySettings.__dataclass_fields__)
    kwargs = {k: (tuple(v) if isinstance(v, list) else v) for k, v in cfg.items() if k in known}
    return StudySettings(**kwargs)


def record_optimisation(path: str | Path, out_dir: str | Path, *, simulate_selected: bool = True,
                        decimate: int = 1, rate_3d_hz: float | None = 50.0,
                        recording_name: str | None = "hps optimise") -> Path:
    """Save a finished study in ``out_dir`` to ``path``: the archive per generation (archive.csv,
    log.csv) and, with simulate_selected, traces of the initial, weighted and knee designs
    (selected.json) re-simulated at the final fidelity (front.json's settings)."""
    p = check_rrd_path(path)
    out = Path(out_dir)
    if not (out / "archive.csv").is_file():
        raise ParameterError(f"no archive.csv in {str(out)!r}")
    labels: list[str] = []
    designs: list[tuple[float, float, float]] = []
    result = None
    if simulate_selected:
        from hps_mujoco.designs import struts_from_designs
        from hps_mujoco.rollout import simulate_batch

        labels, designs = selected_designs(out)
        if designs:
            st = _final_settings(out)
            struts = struts_from_designs(designs, base=st.base_strut())
            result = simulate_batch(struts, st.road_model(), st.vehicle(), st.rollout_settings(), traces=True)

    def build(rec: rr.RecordingStream) -> rrb.Blueprint:
        names: list[str] = []
        if result is not None:
            names = log_traces(rec, result.traces, labels, decimate=decimate, rate_3d_hz=rate_3d_hz)
            rows = [{"design": lab, "d0_mm": d[0], "dv1_mm": d[1], "h0_mm": d[2]} | result.candidate(i)
                    for i, (lab, d) in enumerate(zip(labels, designs))]
            log_summaries(rec, names, rows)
        log_archive(rec, out)
        return default_blueprint(names, has_optimisation=True)

    return save_recording(p, build, recording_name=recording_name)


def record_reproduction(path: str | Path, data: Mapping[str, Any], *, decimate: int = 1,
                        rate_3d_hz: float | None = 50.0, recording_name: str | None = "hps reproduce") -> Path:
    """Save ``hps reproduce``'s result (:func:`optimise.paper.run_reproduction`) to ``path``: the
    class-C and bump rollouts of the compared designs (under ``sim/class_c`` / ``world/class_c`` and
    ``sim/bump`` / ``world/bump``, both on ``sim_time``) and each study's archive (under
    ``optimise/<algorithm>`` on ``generation``)."""
    p = check_rrd_path(path)
    try:
        results = data["results"]
        names = list(results["names"])
    except (KeyError, TypeError):
        raise ParameterError("the reproduction data hold no results to record") from None
    runs = [(key, title, results[key]) for key, title in (("class_c", "Class-C road"), ("bump", "Bump"))
            if results.get(key) is not None and getattr(results[key], "traces", None) is not None]
    studies = [(algo, Path(st["dir"])) for algo, st in (data.get("studies") or {}).items()
               if isinstance(st, Mapping) and st.get("dir") and (Path(st["dir"]) / "archive.csv").is_file()]
    designs = data.get("designs_mm") or {}

    def build(rec: rr.RecordingStream) -> rrb.Blueprint:
        sims, opts = [], []
        for key, title, res in runs:
            labs = log_traces(rec, res.traces, names, max_candidates=len(names), decimate=decimate,
                              prefix=f"sim/{key}", world=f"world/{key}", rate_3d_hz=rate_3d_hz)
            rows = []
            for i, name in enumerate(names):
                d = designs.get(name)
                row = {"design": name} | ({"d0_mm": d[0], "dv1_mm": d[1], "h0_mm": d[2]} if d is not None else {})
                rows.append(row | res.candidate(i))
            log_summaries(rec, labs, rows, prefix=f"sim/{key}")
            sims.append((f"sim/{key}", f"world/{key}", labs, f"{title} (timeline: sim_time)"))
        for algo, d in studies:
            log_archive(rec, d, prefix=f"optimise/{algo}")
            opts.append((f"optimise/{algo}", f"{algo} archive (timeline: generation)"))
        return blueprint_for(sims, opts, simulation_first=True)

    return save_recording(p, build, recording_name=recording_name)


# ---------------------------------------------------------------------------------------------
# reading back

def read_rrd_summary(path: str | Path) -> dict:
    """Summarise an .rrd with rerun's own reader (``rerun.chunk.RrdReader``).

    Returns ``{"application_id", "recording_id", "size_bytes", "blueprint": bool (a blueprint
    store is present), "blueprint_chunks": int, "timelines": {name: rows}, "entities": {path:
    {"timelines": {name: rows}, "range": {name: (min, max)}, "has_static": bool (static data
    too), "components": [...]}}}`` with entity paths as rerun writes them (leading ``/``); rows count the temporal rows
    of each timeline; duration timelines' ranges are in seconds.
    """
    import pyarrow as pa
    from rerun.chunk import RrdReader

    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"{str(p)!r} does not exist")
    reader = RrdReader(p)
    recs = reader.recordings()
    if not recs:
        raise ParameterError(f"{str(p)!r} holds no recording")
    entities: dict[str, dict] = {}
    timelines: dict[str, int] = {}
    for chunk in reader.stream(store=recs[0]):
        e = entities.setdefault(chunk.entity_path, {"timelines": {}, "range": {}, "has_static": False,
                                                    "components": []})
        rb = chunk.to_record_batch()
        for field in rb.schema:
            md = field.metadata or {}
            kind = md.get(b"rerun:kind", b"").decode()
            if kind == "data":
                comp = md.get(b"rerun:component", field.name.encode()).decode()
                if comp not in e["components"]:
                    e["components"].append(comp)
            elif kind == "index":
                name = md.get(b"rerun:index_name", field.name.encode()).decode()
                col = rb.column(field.name)
                e["timelines"][name] = e["timelines"].get(name, 0) + chunk.num_rows
                timelines[name] = timelines.get(name, 0) + chunk.num_rows
                if len(col):
                    vals = col.cast(pa.int64()).to_numpy(zero_copy_only=False)
                    lo, hi = int(vals.min()), int(vals.max())
                    if pa.types.is_duration(field.type) or pa.types.is_timestamp(field.type):
                        lo, hi = round(lo * 1e-9, 9), round(hi * 1e-9, 9)
                    old = e["range"].get(name)
                    e["range"][name] = (lo, hi) if old is None else (min(old[0], lo), max(old[1], hi))
        if chunk.is_static:
            e["has_static"] = True
    bps = reader.blueprints()
    n_bp = sum(1 for _ in reader.stream(store=bps[0])) if bps else 0
    for e in entities.values():
        e["components"].sort()
    return {"application_id": recs[0].application_id, "recording_id": recs[0].recording_id,
            "size_bytes": p.stat().st_size, "blueprint": bool(bps), "blueprint_chunks": n_bp,
            "timelines": timelines, "entities": dict(sorted(entities.items()))}
