"""Run an optimisation study on the suspension problem: progress, checkpoint, resume, outputs.

``run_study`` drives any of IMOPSO, MOPSO or pymoo's NSGA-II one generation at a time. After every
generation it pickles the whole algorithm state (its random generator included) to
``DIR/checkpoint.pkl`` atomically, and appends a row to the log, so a run that is killed resumes
from its last generation with ``resume=True`` and ends with the same front, bit for bit.

Fidelity: the search may run at a coarser integrator / time step (``search`` settings) than the
accuracy default; the final front and the selected designs are re-evaluated at ``final`` fidelity,
and every output says which fidelity produced which number.

Outputs in DIR: ``front.csv`` (d0_mm,dv1_mm,h0_mm,rms_sma,rms_dtl,peak_abs_srs; final fidelity),
``front.json`` (the same plus search-fidelity values, constraints and settings), ``selected.json``
(the 0.7/0.3 weighted and knee designs, and the initial design, with metrics), ``log.csv``
(generation, evaluations, hypervolume, archive_size, feasible_fraction), ``archive.csv`` (the
feasible front after every generation at search fidelity: generation, design, rms_sma, rms_dtl).
"""

from __future__ import annotations

import pickle
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import ExitStack
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from hps_mujoco.output import atomic_write, write_columns, write_json
from hps_mujoco.params import ParameterError

from .algorithms import ALGORITHMS
from .algorithms import make_algorithm as _make_algorithm
from .problem import EVAL_KEYS, StudySettings, SuspensionProblem, evaluate_parallel, objectives_and_constraints
from .selection import knee_point, weighted_choice

CHECKPOINT = "checkpoint.pkl"
CHECKPOINT_VERSION = 1
HV_REFERENCE = 1.5   # hypervolume reference point: 1.5 x the initial design's objectives


def make_algorithm(name: str, pop_size: int):
    """:func:`optimise.algorithms.make_algorithm` with the CLI's errors (ParameterError)."""
    if pop_size < 2:
        raise ParameterError(f"pop = {pop_size} must be >= 2")
    if name not in ALGORITHMS:
        raise ParameterError(f"algorithm {name!r} is not one of {', '.join(ALGORITHMS)}")
    return _make_algorithm(name, pop_size)


def normalised_hypervolume(F: np.ndarray, F_ref: np.ndarray) -> float:
    """Hypervolume of feasible objectives F (k, 2) divided by ``F_ref`` (the initial design's
    objectives), with reference point (1.5, 1.5) in those units; 0 for an empty front."""
    from pymoo.indicators.hv import HV
    F = np.asarray(F, dtype=float)
    if F.size == 0:
        return 0.0
    hv = HV(ref_point=np.full(F.shape[1], HV_REFERENCE))
    return float(hv(F / F_ref))


@dataclass(frozen=True)
class StudyConfig:
    """A study: algorithm, sizes, seed, search and final fidelity settings."""

    algorithm: str = "imopso"
    pop: int = 100
    gens: int = 300
    seed: int = 1
    search: StudySettings = StudySettings(integrator="euler")
    final: StudySettings = StudySettings()

    def __post_init__(self) -> None:
        if self.algorithm not in ALGORITHMS:
            raise ParameterError(f"algorithm {self.algorithm!r} is not one of {', '.join(ALGORITHMS)}")
        if int(self.pop) < 2:
            raise ParameterError(f"pop = {self.pop} must be >= 2")
        if int(self.gens) < 1:
            raise ParameterError(f"gens = {self.gens} must be >= 1")

    def as_dict(self) -> dict:
        return asdict(self)


def _feasible_front(algorithm) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(X, F, G) of the feasible non-dominated members of the algorithm's result."""
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
    opt = algorithm.opt if algorithm.opt is not None else algorithm.pop
    X, F, G = opt.get("X"), opt.get("F"), opt.get("G")
    feas = np.all(G <= 0, axis=1) & np.all(np.isfinite(F), axis=1)
    X, F, G = X[feas], F[feas], G[feas]
    if len(F) == 0:
        return X, F, G
    nd = NonDominatedSorting().do(F, only_non_dominated_front=True)
    order = np.asarray(nd)[np.argsort(F[nd, 0])]
    # drop duplicates (the same design twice)
    _, first = np.unique(np.round(X[order], 12), axis=0, return_index=True)
    order = order[np.sort(first)]
    order = order[np.argsort(F[order, 0])]
    return X[order], F[order], G[order]


def _connect(workers: int, scheduler: str | None, stack: ExitStack,
             timeout_s: float = 10.0) -> tuple[Executor | None, int]:
    if scheduler:
        try:
            from distributed import Client
            client = stack.enter_context(Client(scheduler, timeout=f"{timeout_s}s"))
        except Exception as e:  # noqa: BLE001 - any failure to connect is a usage error here
            raise ParameterError(f"cannot reach the dask scheduler at {scheduler!r}: {type(e).__name__}: {e}") from None
        n = max(1, sum(client.nthreads().values()))
        return client.get_executor(), n
    if workers < 1:
        raise ParameterError(f"workers = {workers} must be >= 1")
    if workers == 1:
        return None, 1
    return stack.enter_context(ProcessPoolExecutor(max_workers=workers)), workers


def load_checkpoint(path: Path) -> dict:
    """Read and check a checkpoint; raises ParameterError (leaving the file in place) if corrupt."""
    try:
        with path.open("rb") as fh:
            ck = pickle.load(fh)
    except Exception as e:  # noqa: BLE001 - a truncated or foreign file raises many kinds
        raise ParameterError(f"checkpoint {str(path)!r} is corrupt or unreadable ({type(e).__name__}); "
                             f"it was left untouched") from None
    if not isinstance(ck, dict) or ck.get("version") != CHECKPOINT_VERSION or "algorithm" not in ck:
        raise ParameterError(f"checkpoint {str(path)!r} is not an hps optimise checkpoint (version "
                             f"{CHECKPOINT_VERSION}); it was left untouched")
    return ck


def run_study(config: StudyConfig, out_dir: str | Path, *, workers: int = 1, scheduler: str | None = None,
              resume: bool = False, progress: Callable[[int, int, dict], None] | None = None,
              executor: Executor | None = None, connect_timeout_s: float = 10.0) -> dict:
    """Run (or resume) a study, writing the outputs listed in the module docstring to ``out_dir``.

    workers: process-pool size (1 = in-process); scheduler: a dask scheduler address instead;
    executor: use this Executor instead of either; progress(gen, gens, log_row) after every
    generation; connect_timeout_s: how long to try reaching the scheduler. Returns a summary dict (paths, front size, final hypervolume, timings).
    """
    import time

    out = Path(out_dir)
    ck_path = out / CHECKPOINT
    if out.exists() and not out.is_dir():
        raise ParameterError(f"--out {str(out)!r} exists and is not a folder")
    if resume:
        if not ck_path.exists():
            raise ParameterError(f"--resume: no checkpoint in {str(out)!r}")
        ck = load_checkpoint(ck_path)
        if ck["config"] != config.as_dict():
            raise ParameterError(f"--resume: the checkpoint in {str(out)!r} was written with other settings "
                                 f"(algorithm, pop, gens, seed or study); resume with the same options")
    elif ck_path.exists():
        raise ParameterError(f"{str(out)!r} already holds a checkpoint; pass --resume to continue it, "
                             f"or choose another --out (nothing was overwritten)")
    t_start = time.perf_counter()
    with ExitStack() as stack:
        if executor is not None:
            ex, n_shards = executor, max(1, workers)
        else:
            ex, n_shards = _connect(workers, scheduler, stack, connect_timeout_s)
        out.mkdir(parents=True, exist_ok=True)
        if resume:
            algorithm, log, F_init = ck["algorithm"], ck["log"], ck["initial_objectives"]
            history = ck["history"]
            algorithm.problem.attach_executor(ex, n_shards)
        else:
            problem = SuspensionProblem(config.search, executor=ex, n_shards=n_shards)
            init = evaluate_parallel(np.array([config.search.initial_design_mm]), config.search)
            F_init, _, _ = objectives_and_constraints(init, config.search.x_max)
            F_init = F_init[0]
            algorithm = make_algorithm(config.algorithm, config.pop)
            algorithm.setup(problem, termination=("n_gen", config.gens), seed=config.seed, verbose=False)
            log, history = [], []
        while algorithm.has_next():
            algorithm.next()
            X, F, G = _feasible_front(algorithm)
            pop_G = algorithm.pop.get("G")
            row = {"generation": len(log) + 1,
                   "evaluations": int(algorithm.evaluator.n_eval),
                   "hypervolume": normalised_hypervolume(F, F_init),
                   "archive_size": int(len(F)),
                   "feasible_fraction": float(np.mean(np.all(pop_G <= 0, axis=1)))}
            log.append(row)
            history.append(np.column_stack([np.full(len(F), len(log)), X, F]))
            blob = pickle.dumps({"version": CHECKPOINT_VERSION, "config": config.as_dict(), "algorithm": algorithm,
                                 "log": log, "history": history, "initial_objectives": F_init}, protocol=pickle.HIGHEST_PROTOCOL)
            atomic_write(ck_path, lambda fh: fh.write(blob), binary=True)
            if progress is not None:
                progress(len(log), config.gens, row)
        t_search = time.perf_counter() - t_start
        X, F, G = _feasible_front(algorithm)
        summary = _write_outputs(out, config, X, F, G, log, F_init, ex, n_shards)
        hist = np.vstack(history) if history else np.empty((0, 6))
        write_columns(out / "archive.csv", {"generation": hist[:, 0].astype(int), "d0_mm": hist[:, 1],
                                            "dv1_mm": hist[:, 2], "h0_mm": hist[:, 3],
                                            "rms_sma": hist[:, 4], "rms_dtl": hist[:, 5]})
    summary.update(search_seconds=t_search, total_seconds=time.perf_counter() - t_start)
    return summary


def _write_outputs(out: Path, config: StudyConfig, X: np.ndarray, F: np.ndarray, G: np.ndarray, log: list[dict],
                   F_init: np.ndarray, ex: Executor | None, n_shards: int) -> dict:
    final = config.final
    designs = np.vstack([np.asarray(config.search.initial_design_mm)[None, :], X]) if len(X) else \
        np.asarray([config.search.initial_design_mm])
    ev = evaluate_parallel(designs, final, ex, n_shards)
    Ff, Gf, reason = objectives_and_constraints(ev, final.x_max)

    def metrics(i: int) -> dict:
        return {k: (float(ev[k][i]) if np.isfinite(ev[k][i]) else None) for k in EVAL_KEYS} | {
            "stable": bool(ev["stable"][i]), "end_stop_hits": int(ev["end_stop_hits"][i]),
            "gas_limit_hits": int(ev["gas_limit_hits"][i]), "feasible": bool(np.all(Gf[i] <= 0)),
            "infeasible_reason": reason[i] or None}

    rows = []
    for j in range(len(X)):
        i = j + 1
        rows.append({"d0_mm": float(X[j, 0]), "dv1_mm": float(X[j, 1]), "h0_mm": float(X[j, 2]),
                     "final": metrics(i),
                     "search": {"rms_sma": float(F[j, 0]), "rms_dtl": float(F[j, 1]),
                                "g_rattle": float(G[j, 0]), "g_events": float(G[j, 1])},
                     "constraints_final": {"g_rattle": float(Gf[i, 0]), "g_events": float(Gf[i, 1])}})
    fidelity = {"search": {"integrator": config.search.integrator, "dt": config.search.dt},
                "final": {"integrator": final.integrator, "dt": final.dt}}
    write_columns(out / "front.csv", {
        "d0_mm": X[:, 0], "dv1_mm": X[:, 1], "h0_mm": X[:, 2],
        "rms_sma": np.asarray(ev["rms_sma"][1:]), "rms_dtl": np.asarray(ev["rms_dtl"][1:]),
        "peak_abs_srs": np.asarray(ev["peak_abs_srs"][1:])})
    write_json(out / "front.json", {"fidelity": fidelity, "note": "front.csv holds the final-fidelity metrics; "
                                    "the front was found at search fidelity", "config": config.as_dict(),
                                    "front": rows})
    selected: dict = {"fidelity": fidelity, "initial": {"d0_mm": designs[0, 0], "dv1_mm": designs[0, 1],
                                                        "h0_mm": designs[0, 2], "final": metrics(0)}}
    if len(X):
        for name, idx in (("weighted", weighted_choice(F, (0.7, 0.3))), ("knee", knee_point(F) if len(F) else 0)):
            selected[name] = dict(rows[idx])
            if name == "weighted":
                selected[name]["weights"] = {"rms_sma": 0.7, "rms_dtl": 0.3}
    else:
        selected["weighted"] = selected["knee"] = None
        selected["note"] = "no feasible design was found"
    write_json(out / "selected.json", selected)
    write_columns(out / "log.csv", {k: np.array([r[k] for r in log]) for k in
                                    ("generation", "evaluations", "hypervolume", "archive_size", "feasible_fraction")})
    return {"out": str(out), "front_size": int(len(X)),
            "final_hypervolume_search": log[-1]["hypervolume"] if log else 0.0,
            "evaluations": log[-1]["evaluations"] if log else 0}
