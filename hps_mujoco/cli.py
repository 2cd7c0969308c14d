"""The ``hps`` command line: ``hps simulate``, ``hps bench`` (and further subcommands).

Bad input ends with one line ``hps <command>: error: ...`` on stderr and exit code 2, no traceback,
and no output file. Options can also come from a TOML file (``--config PATH.toml``) whose table
``[<command>]`` holds option names with dashes or underscores, e.g. ``[simulate] d0_mm = 13.8``;
command-line options win over the file.
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path
from typing import Any, Sequence

from .cliargs import finite as _finite
from .params import ParameterError, QuarterVehicleParams, StrutParams


class UsageError(Exception):
    """Bad command-line input (exit code 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, no usage block
        raise UsageError(f"{self.prog}: error: {message}")


def _add_common_model_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("strut design (Table 1 defaults)")
    g.add_argument("--d0-mm", type=_finite("--d0-mm", 0.0), default=12.0, help="damping orifice diameter d0, mm (12)")
    g.add_argument("--dv1-mm", type=_finite("--dv1-mm", 0.0), default=8.0, help="check valve seat diameter dv1, mm (8)")
    g.add_argument("--h0-mm", type=_finite("--h0-mm", 0.0), default=80.0, help="initial gas height h0, mm (80)")
    g.add_argument("--polytropic-exponent", type=_finite("--polytropic-exponent", 0.0), default=1.0,
                   help="gas polytropic exponent r, 1 (isothermal, the paper) to 1.67")
    g.add_argument("--no-end-stops", action="store_true",
                   help="no bump/rebound stops (the paper's model); stroke excursions are still reported")
    v = p.add_argument_group("quarter vehicle (section 3.1 defaults)")
    v.add_argument("--sprung-mass", type=_finite("--sprung-mass", 0.0), default=8123.5, help="ms, kg")
    v.add_argument("--unsprung-mass", type=_finite("--unsprung-mass", 0.0), default=1669.5, help="mu, kg")
    v.add_argument("--tire-stiffness", type=_finite("--tire-stiffness", 0.0), default=2.8e6, help="kt, N/m")
    v.add_argument("--unilateral-tire", action="store_true", help="the tire can lift off (default: never, as in the paper)")


def _add_road_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("road and time")
    g.add_argument("--road", default="iso8608:C",
                   help="iso8608:CLASS (A-H) | bump[:HEIGHT_M,LENGTH_M] | sine:AMP_M,FREQ_HZ | file:PATH.csv "
                        "(header time_s,elevation_m, or distance_m,elevation_m); default iso8608:C")
    g.add_argument("--road-generator", choices=("white-noise", "harmonic"), default="white-noise",
                   help="ISO road generator: the paper's filtered white noise (eq. 18; its DTL depends on dt) "
                        "or band-limited harmonic superposition (0.011-2.83 cycles/m)")
    g.add_argument("--noise-intensity", type=_finite("--noise-intensity", 0.0), default=0.5,
                   help="two-sided PSD q of w(t) in eq. 18; 0.5 reproduces the ISO PSD, 1 doubles it")
    g.add_argument("--gq", type=_finite("--gq", 0.0), default=None, help="roughness Gq(n0) m^3, overrides the class value")
    g.add_argument("--speed", type=_finite("--speed", 0.0), default=None,
                   help="vehicle speed m/s (default 10 m/s for ISO roads, 25 km/h for the bump)")
    g.add_argument("--duration", type=_finite("--duration", 0.0), default=None,
                   help="simulated time s (default 22 s; bump: settle + 6 s; file: the profile's span)")
    g.add_argument("--settle", type=_finite("--settle", 0.0, lo_open=False), default=None,
                   help="start of the metrics window s (default 2 s; bump: 0.5 s, the bump starts there; file: 0)")
    g.add_argument("--dt", type=_finite("--dt", 0.0), default=1e-3, help="time step s (1e-3)")
    g.add_argument("--integrator", choices=("euler", "implicitfast", "rk4"), default="rk4", help="MuJoCo integrator (rk4)")
    g.add_argument("--seed", type=int, default=0, help="road seed (0)")


def build_parser() -> argparse.ArgumentParser:
    """The ``hps`` argument parser with all subcommands."""
    parser = _Parser(prog="hps", description="hps-mujoco: hydro-pneumatic suspension testbed on MuJoCo")
    parser.add_argument("--config", type=Path, default=None, help="TOML file with a [<command>] table of options")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    sim = sub.add_parser("simulate", help="simulate one design (or a batch) on a road and print the metrics")
    _add_common_model_options(sim)
    _add_road_options(sim)
    sim.add_argument("--batch", type=Path, default=None, help="CSV of designs (columns d0_mm,dv1_mm,h0_mm), run in one batch")
    sim.add_argument("--json", action="store_true", help="print the metrics as JSON (SI units)")
    sim.add_argument("--traces", type=Path, default=None, help="write time histories to PATH (.npz or .csv)")
    sim.add_argument("--no-progress", action="store_true", help="no progress bar")
    sim.add_argument("--rerun", type=Path, default=None, metavar="PATH.rrd",
                     help="save a rerun recording (traces, 3-D boxes, default layout); open it with `rerun PATH.rrd`")
    sim.add_argument("--rerun-decimate", type=int, default=1, metavar="N",
                     help="keep every N-th sample in the recording (1; 5 makes a 22 s run ~1.3 MB per design)")
    sim.add_argument("--road-mode", choices=("plate", "hfield"), default="plate",
                     help="plate: the road moves a plate under the standing wheel (the paper's excitation); "
                          "hfield: the vehicle drives at the road's speed over a MuJoCo heightfield built from "
                          "the road profile, with a unilateral tire (default plate)")
    sim.add_argument("--hfield-spacing", type=_finite("--hfield-spacing", 0.0), default=None,
                     help="heightfield grid spacing m, at most speed x dt (default speed x dt)")
    sim.set_defaults(func=cmd_simulate)

    opt = sub.add_parser("optimise", help="optimise (d0, dv1, h0) with IMOPSO, MOPSO or NSGA-II (section 4)")
    opt.add_argument("--algorithm", choices=("imopso", "mopso", "nsga2"), default="imopso")
    opt.add_argument("--pop", type=int, default=100, help="population / swarm size (100)")
    opt.add_argument("--gens", type=int, default=300, help="generations (300, Table 3)")
    opt.add_argument("--seed", type=int, default=1, help="algorithm seed (1)")
    opt.add_argument("--road-seed", type=int, default=0, help="road realisation seed, shared by all candidates (0)")
    opt.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")
    opt.add_argument("--scheduler", default=None, help="dask scheduler ADDRESS (tcp://host:port) instead of local processes")
    opt.add_argument("--out", type=Path, required=True, help="output folder (front.csv, front.json, selected.json, log.csv)")
    opt.add_argument("--resume", action="store_true", help="continue the run checkpointed in --out")
    opt.add_argument("--x-max", type=_finite("--x-max", 0.0), default=0.065, help="peak rattle-space limit m (0.065)")
    opt.add_argument("--road", default="iso8608:C", help="road spec as for simulate (iso8608:C)")
    opt.add_argument("--road-generator", choices=("white-noise", "harmonic"), default="white-noise")
    opt.add_argument("--noise-intensity", type=_finite("--noise-intensity", 0.0), default=0.5)
    opt.add_argument("--gq", type=_finite("--gq", 0.0), default=None, help="roughness Gq(n0) m^3")
    opt.add_argument("--speed", type=_finite("--speed", 0.0), default=10.0, help="m/s (10)")
    opt.add_argument("--duration", type=_finite("--duration", 0.0), default=22.0, help="s (22: 20 s of metrics)")
    opt.add_argument("--settle", type=_finite("--settle", 0.0, lo_open=False), default=2.0, help="s (2)")
    opt.add_argument("--dt", type=_finite("--dt", 0.0), default=1e-3, help="search time step s (1e-3)")
    opt.add_argument("--integrator", choices=("euler", "implicitfast", "rk4"), default="euler",
                     help="search integrator (euler); the front is re-evaluated at the final fidelity")
    opt.add_argument("--final-dt", type=_finite("--final-dt", 0.0), default=1e-3, help="final time step s (1e-3)")
    opt.add_argument("--final-integrator", choices=("euler", "implicitfast", "rk4"), default="rk4")
    opt.add_argument("--polytropic-exponent", type=_finite("--polytropic-exponent", 0.0), default=1.0)
    opt.add_argument("--no-end-stops", action="store_true")
    opt.add_argument("--sprung-mass", type=_finite("--sprung-mass", 0.0), default=8123.5, help="kg")
    opt.add_argument("--unsprung-mass", type=_finite("--unsprung-mass", 0.0), default=1669.5, help="kg")
    opt.add_argument("--tire-stiffness", type=_finite("--tire-stiffness", 0.0), default=2.8e6, help="N/m")
    opt.add_argument("--bounds-factor", type=_finite("--bounds-factor"), nargs=2, default=(0.3, 1.7),
                     metavar=("LOW", "HIGH"), help="bounds as factors of the initial design (0.3 1.7)")
    opt.add_argument("--no-progress", action="store_true")
    opt.add_argument("--rerun", type=Path, default=None, metavar="PATH.rrd",
                     help="save a rerun recording: the archive per generation and the initial, weighted and knee "
                          "designs re-simulated at the final fidelity; open it with `rerun PATH.rrd`")
    opt.set_defaults(func=cmd_optimise)

    ba = sub.add_parser("benchmark-algorithms", help="Table 2: ft1 (Zakharov) and ft2 (Griewank), best/mean/std")
    ba.add_argument("--runs", type=int, default=30, help="independent runs (30)")
    ba.add_argument("--gens", type=int, default=300, help="iterations per run (300)")
    ba.add_argument("--pop", type=int, default=100, help="population (100)")
    ba.add_argument("--dim", type=int, default=30, help="search dimension (30)")
    ba.add_argument("--seed", type=int, default=0)
    ba.add_argument("--json", action="store_true")
    ba.set_defaults(func=cmd_benchmark_algorithms)

    rep = sub.add_parser("reproduce", help="the paper's whole pipeline: tables, figures, report (the main job)")
    rep.add_argument("--profile", choices=("quick", "paper"), default="quick",
                     help="quick (minutes, committed calibration) or paper (the paper's sizes, refits)")
    rep.add_argument("--out", type=Path, default=Path("results/reproduce"), help="output folder (results/reproduce)")
    rep.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")
    rep.add_argument("--rerun", type=Path, default=None, help="also save a rerun recording (.rrd)")
    rep.set_defaults(func=cmd_reproduce)

    cal = sub.add_parser("calibrate", help="fit r and the road roughness to the paper's initial columns")
    cal.add_argument("--out", type=Path, default=None, help="write the result JSON here (default: print it)")
    cal.set_defaults(func=cmd_calibrate)

    from .rig import add_rig_parser
    add_rig_parser(sub)

    bench = sub.add_parser("bench", help="microseconds per candidate-step: batched vs naive vs no-callback floor")
    bench.add_argument("--json", action="store_true", help="print JSON")
    bench.add_argument("--steps", type=int, default=2000, help="steps per measurement (2000)")
    bench.add_argument("--repeats", type=int, default=5, help="interleaved rounds, best kept (5)")
    bench.add_argument("--integrator", choices=("euler", "implicitfast", "rk4"), default="euler")
    bench.set_defaults(func=cmd_bench)
    return parser


# ---------------------------------------------------------------------------------------------
# simulate

def model_from_args(a: argparse.Namespace) -> tuple[StrutParams, QuarterVehicleParams]:
    """Base strut and vehicle parameters from parsed options."""
    strut = StrutParams(polytropic_exponent=a.polytropic_exponent, end_stops=not a.no_end_stops)
    vehicle = QuarterVehicleParams(sprung_mass=a.sprung_mass, unsprung_mass=a.unsprung_mass,
                                   tire_stiffness=a.tire_stiffness, tire_unilateral=a.unilateral_tire)
    return strut, vehicle


def road_and_settings_from_args(a: argparse.Namespace):
    """(road, RolloutSettings) from parsed options, with the road-dependent defaults."""
    from .roads import SampledRoad, parse_road
    from .rollout import RolloutSettings

    kind = str(a.road).partition(":")[0].strip().lower()
    settle = a.settle if a.settle is not None else {"bump": 0.5, "file": 0.0}.get(kind, 2.0)
    if a.duration is not None:
        duration = a.duration
    elif kind == "bump":
        duration = settle + 6.0
    else:
        duration = 22.0
    road = parse_road(a.road, speed=a.speed, duration=duration, dt=a.dt, seed=a.seed,
                      generator=a.road_generator, noise_intensity=a.noise_intensity, gq=a.gq,
                      bump_start=settle)
    if isinstance(road, SampledRoad) and a.duration is None:
        # the whole profile, in whole time steps (the last step must not run past its end)
        import math
        duration = math.floor(float(road.time[-1]) / a.dt + 1e-9) * a.dt
    settings = RolloutSettings(duration=duration, settle=settle, dt=a.dt, integrator=a.integrator)
    return road, settings


def _progress_bar(enabled: bool, desc: str):
    if not enabled or not sys.stderr.isatty():
        return None, (lambda: None)
    from tqdm import tqdm
    bar = tqdm(total=100, desc=desc, unit="%", file=sys.stderr, leave=False)

    def update(frac: float) -> None:
        bar.n = round(100 * frac)
        bar.refresh()
    return update, bar.close


def cmd_simulate(a: argparse.Namespace) -> int:
    from .designs import read_designs_csv, struts_from_designs
    from .output import check_writable, dumps
    from .rollout import simulate_batch

    strut, vehicle = model_from_args(a)
    designs = read_designs_csv(a.batch) if a.batch is not None else [(a.d0_mm, a.dv1_mm, a.h0_mm)]
    struts = struts_from_designs(designs, base=strut)
    road, settings = road_and_settings_from_args(a)
    if a.traces is not None:
        check_writable(a.traces, (".npz", ".csv"), "--traces")
    if a.rerun is not None:
        check_writable(a.rerun, (".rrd",), "--rerun")
        if a.rerun_decimate < 1:
            raise ParameterError(f"--rerun-decimate = {a.rerun_decimate} must be >= 1")
    update, close = _progress_bar(not a.no_progress, "simulate")
    try:
        res = simulate_batch(struts, road, vehicle, settings, traces=a.traces is not None or a.rerun is not None,
                             progress=update, road_mode=a.road_mode, speed=a.speed, hfield_spacing=a.hfield_spacing)
    finally:
        close()
    rows = []
    for i, d in enumerate(designs):
        row = {"d0_mm": d[0], "dv1_mm": d[1], "h0_mm": d[2]}
        row.update(res.candidate(i))
        rows.append(row)
    if a.traces is not None:
        write_traces(a.traces, res)
    if a.rerun is not None:
        from viz.rerun_log import record_simulation
        record_simulation(a.rerun, res, rows=rows, decimate=a.rerun_decimate, max_candidates=res.n)
    if a.json:
        print(dumps(rows if a.batch is not None else rows[0]))
    else:
        print(format_table(rows, road.describe(), settings))
    return 0


def write_traces(path: Path, res) -> None:
    """Write a result's traces: one column set per candidate (suffix ``_c<i>`` when n > 1)."""
    from .output import write_columns
    import numpy as np

    tr = res.traces
    cols: dict[str, np.ndarray] = {}
    for i in range(res.n):
        for k, v in tr.columns(i).items():
            if k in ("time_s", "road_m"):
                cols[k] = v
            else:
                cols[k if res.n == 1 else f"{k}_c{i}"] = v
    write_columns(path, cols)


def format_table(rows: list[dict], road: str, settings) -> str:
    """Readable metrics table, one column per design."""
    lines = [f"road: {road}",
             f"time: {settings.duration:g} s, metrics over t >= {settings.settle:g} s, dt = {settings.dt:g} s, "
             f"integrator {settings.integrator}", ""]
    spec = [("d0_mm", "d0", "mm", 1.0, "{:.2f}"), ("dv1_mm", "dv1", "mm", 1.0, "{:.2f}"),
            ("h0_mm", "h0", "mm", 1.0, "{:.1f}"),
            ("rms_sma", "RMS sprung mass acceleration", "m/s^2", 1.0, "{:.4f}"),
            ("rms_dtl", "RMS dynamic tire load", "kN", 1e-3, "{:.4f}"),
            ("rms_srs", "RMS suspension rattle space", "cm", 100.0, "{:.4f}"),
            ("pkpk_sma", "pk-pk sprung mass acceleration", "m/s^2", 1.0, "{:.4f}"),
            ("pkpk_dtl", "pk-pk dynamic tire load", "kN", 1e-3, "{:.4f}"),
            ("pkpk_srs", "pk-pk suspension rattle space", "cm", 100.0, "{:.4f}"),
            ("peak_abs_srs", "peak |rattle space|", "cm", 100.0, "{:.4f}"),
            ("max_compression", "max compression", "cm", 100.0, "{:.3f}"),
            ("max_extension", "max extension", "cm", 100.0, "{:.3f}"),
            ("end_stop_hits", "end-stop hits", "-", 1, "{}"),
            ("gas_limit_hits", "gas-limit hits", "-", 1, "{}"),
            ("stroke_exceedances", "stroke exceeded (60/75 mm)", "-", 1, "{}"),
            ("contact_loss_fraction", "time without tire contact", "%", 100.0, "{:.2f}"),
            ("lift_off_events", "tire lift-offs", "-", 1, "{}"),
            ("stable", "stable", "-", 1, "{}")]
    label_w = max(len(f"{lbl} [{u}]") for _, lbl, u, _, _ in spec)
    for key, lbl, unit, scale, fmt in spec:
        cells = []
        for r in rows:
            v = r.get(key)
            if v is None:
                cells.append("-")
            elif isinstance(v, bool) or isinstance(v, int) and key not in ("d0_mm",):
                cells.append(fmt.format(v))
            else:
                cells.append(fmt.format(v * scale))
        lines.append(f"{lbl + ' [' + unit + ']':<{label_w}}  " + "  ".join(f"{c:>12}" for c in cells))
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# optimise

def study_config_from_args(a: argparse.Namespace):
    """StudyConfig (search + final fidelity) from parsed ``optimise`` options."""
    from optimise.problem import StudySettings
    from optimise.study import StudyConfig

    search = StudySettings(road=a.road, road_generator=a.road_generator, noise_intensity=a.noise_intensity,
                           gq=a.gq, speed=a.speed, duration=a.duration, settle=a.settle, dt=a.dt,
                           integrator=a.integrator, seed=a.road_seed, x_max=a.x_max,
                           polytropic_exponent=a.polytropic_exponent, end_stops=not a.no_end_stops,
                           sprung_mass=a.sprung_mass, unsprung_mass=a.unsprung_mass,
                           tire_stiffness=a.tire_stiffness, bounds_factor=tuple(a.bounds_factor))
    final = search.at_fidelity(a.final_dt, a.final_integrator)
    return StudyConfig(algorithm=a.algorithm, pop=a.pop, gens=a.gens, seed=a.seed, search=search, final=final)


def cmd_optimise(a: argparse.Namespace) -> int:
    import os
    from optimise.study import run_study

    if a.pop < 2:
        raise ParameterError(f"--pop = {a.pop} must be >= 2")
    if a.gens < 1:
        raise ParameterError(f"--gens = {a.gens} must be >= 1")
    workers = a.workers if a.workers is not None else (os.cpu_count() or 1)
    if workers < 1:
        raise ParameterError(f"--workers = {workers} must be >= 1")
    config = study_config_from_args(a)
    if a.rerun is not None:
        from .output import check_writable
        check_writable(a.rerun, (".rrd",), "--rerun")
    bar = None
    if not a.no_progress and sys.stderr.isatty():
        from tqdm import tqdm
        bar = tqdm(total=config.gens, desc=f"optimise {a.algorithm}", unit="gen", file=sys.stderr)

    def progress(gen: int, gens: int, row: dict) -> None:
        if bar is not None:
            bar.n = gen
            bar.set_postfix(hv=f"{row['hypervolume']:.4f}", front=row["archive_size"], evals=row["evaluations"])
            bar.refresh()
        elif not a.no_progress:
            if gen == 1 or gen == gens or gen % max(1, gens // 20) == 0:
                print(f"generation {gen}/{gens}: evaluations {row['evaluations']}, hypervolume "
                      f"{row['hypervolume']:.4f}, front {row['archive_size']}, feasible "
                      f"{row['feasible_fraction']:.0%}", file=sys.stderr)
    try:
        summary = run_study(config, a.out, workers=workers, scheduler=a.scheduler, resume=a.resume, progress=progress)
    finally:
        if bar is not None:
            bar.close()
    if a.rerun is not None:
        from viz.rerun_log import record_optimisation
        record_optimisation(a.rerun, a.out)
    print(f"front: {summary['front_size']} designs, {summary['evaluations']} evaluations, "
          f"{summary['search_seconds']:.1f} s search, {summary['total_seconds']:.1f} s total; written to {summary['out']}/")
    return 0


def cmd_benchmark_algorithms(a: argparse.Namespace) -> int:
    from optimise.algotest import format_table2, run_table2
    from .output import dumps

    for name, v, lo in (("--runs", a.runs, 1), ("--gens", a.gens, 1), ("--pop", a.pop, 2), ("--dim", a.dim, 1)):
        if v < lo:
            raise ParameterError(f"{name} = {v} must be >= {lo}")
    result = run_table2(n_runs=a.runs, n_gen=a.gens, pop_size=a.pop, n_var=a.dim, seed=a.seed)
    print(dumps(result) if a.json else format_table2(result))
    return 0


# ---------------------------------------------------------------------------------------------
# reproduce / calibrate

def cmd_reproduce(a: argparse.Namespace) -> int:
    import os
    import time
    from optimise.paper import PROFILES, run_reproduction
    from .output import check_writable

    workers = a.workers if a.workers is not None else (os.cpu_count() or 1)
    if workers < 1:
        raise ParameterError(f"--workers = {workers} must be >= 1")
    if a.rerun is not None:
        check_writable(a.rerun, (".rrd",), "--rerun")
    if a.out.exists() and not a.out.is_dir():
        raise ParameterError(f"--out {str(a.out)!r} exists and is not a folder")
    a.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()

    def say(msg: str) -> None:
        print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr, flush=True)
    data = run_reproduction(PROFILES[a.profile], a.out, progress=say, workers=workers)
    say("writing figures and report ...")
    from viz.report import write_report
    write_report(data, a.out)
    if a.rerun is not None:
        try:
            from viz.rerun_log import record_reproduction
        except ImportError:
            raise ParameterError("--rerun: rerun logging is not available in this build") from None
        record_reproduction(a.rerun, data)
    print(f"report: {a.out / 'report.md'} ({time.perf_counter() - t0:.0f} s)")
    return 0


def cmd_calibrate(a: argparse.Namespace) -> int:
    from .calibration import calibrate
    from .output import check_writable, dumps, write_json

    if a.out is not None:
        check_writable(a.out, (".json",), "--out")
    res = calibrate(progress=lambda msg: print(msg, file=sys.stderr, flush=True))
    if a.out is not None:
        write_json(a.out, res.to_dict())
        print(f"r = {res.r:.4f}, Gq = {res.gq:.4g} m^3, mean |rel. diff.| {res.mean_abs_relative_difference:.2%}, "
              f"max {res.max_abs_relative_difference:.2%}; written to {a.out}")
    else:
        print(dumps(res.to_dict()))
    return 0


# ---------------------------------------------------------------------------------------------
# bench

def cmd_bench(a: argparse.Namespace) -> int:
    from .bench import format_bench, run_bench
    from .output import dumps

    if a.steps < 10:
        raise ParameterError(f"--steps = {a.steps} must be >= 10")
    if a.repeats < 1:
        raise ParameterError(f"--repeats = {a.repeats} must be >= 1")
    result = run_bench(steps=a.steps, repeats=a.repeats, integrator=a.integrator,
                       progress=None if a.json else (lambda msg: print(msg, file=sys.stderr)))
    print(dumps(result) if a.json else format_bench(result))
    return 0


# ---------------------------------------------------------------------------------------------

def _apply_config(parser: argparse.ArgumentParser, argv: Sequence[str]) -> argparse.Namespace:
    args = parser.parse_args(argv)
    if args.config is None:
        return args
    try:
        table = tomllib.loads(Path(args.config).read_text())
    except FileNotFoundError:
        raise UsageError(f"hps: error: config file {str(args.config)!r} does not exist") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise UsageError(f"hps: error: config file {str(args.config)!r} is not valid TOML: {e}") from None
    section = table.get(args.command, {})
    if not isinstance(section, dict):
        raise UsageError(f"hps: error: config [{args.command}] must be a table")
    # re-parse with the file's values as defaults, so that command-line options still win
    sub = _subparser(parser, args.command)
    known = {a.dest for a in sub._actions}
    defaults: dict[str, Any] = {}
    for key, value in section.items():
        dest = key.replace("-", "_")
        if dest not in known:
            raise UsageError(f"hps: error: config [{args.command}] has unknown option {key!r}")
        action = next(x for x in sub._actions if x.dest == dest)
        if action.type is not None and not isinstance(value, bool):
            try:
                value = action.type(str(value))
            except argparse.ArgumentTypeError as e:
                raise UsageError(f"hps: error: config [{args.command}] {e}") from None
        defaults[dest] = value
    sub.set_defaults(**defaults)
    return parser.parse_args(argv)


def _subparser(parser: argparse.ArgumentParser, name: str) -> argparse.ArgumentParser:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices[name]
    raise KeyError(name)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``hps`` console script; returns the exit code."""
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = _apply_config(parser, argv)
        return int(args.func(args) or 0)
    except UsageError as e:
        print(str(e), file=sys.stderr)
        return 2
    except ParameterError as e:
        cmd = argv[0] if argv and not argv[0].startswith("-") else ""
        print(f"hps {cmd}: error: {e}".replace("  ", " "), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hps: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:          # e.g. `hps simulate --json | head`
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
