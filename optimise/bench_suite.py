"""Benchmark suite: IMOPSO against MOPSO, pymoo's EAs and PSOs and jMetalPy's SMPSO (issue 11).

Problems (``SUITE``): pymoo's ZDT1-4, ZDT6 (2 objectives, standard sizes: 30, 30, 30, 10, 10
variables), DTLZ1-4 and DTLZ7 with 3 objectives (k = 5, 10, 10, 10, 20: 7, 12, 12, 12, 22
variables) and WFG1-9 with 2 objectives (k = 4 position and l = 20 distance variables, 24 in all,
Huband et al. 2006).  ``EXTRA`` holds problems outside the suite (Kursawe, DTLZ5/6, ZDT1 and
ZDT2 at 100 variables, WFG4 and DTLZ2 with 3 and 5 objectives, ...) used to check that an
algorithm is not tuned to the suite.

Budget: 25,000 evaluations (``--evals``), population 100 (``--pop``), seeds 0-9 (``--seeds``).

Metrics, per run, on the final non-dominated feasible front F:
    * HV: objectives normalised by the true front's ideal z* and nadir z^nad,
      ``(F - z*) / (z^nad - z*)``, reference point 1.1 in every objective (points beyond it
      contribute nothing).  A perfect 2-objective linear front scores 1.1^2 - 0.5 = 0.71, a
      convex one 1.21 - 1/3 = 0.877, etc.; higher is better.
    * IGD+ (Ishibuchi et al. 2015) in the same normalised space against a dense sample of the true
      front (1,000-5,000 points); lower is better.
The true fronts are analytic (``reference_front``): ZDT and DTLZ from their definitions, WFG from
the shape functions with the distance parameter at its optimum (f_m = 2m h_m(x_1)), DTLZ7 and the
disconnected ones filtered to their non-dominated part.  A problem without a known front (Kursawe)
is normalised by the non-dominated union of every stored run of that problem.

Algorithms (``ALGORITHMS``): ``imopso`` (the default ``IMOPSO()``), ``imopso_paper``
(``IMOPSO.paper()``, the faithful configuration), ``mopso`` (Coello's MOPSO), pymoo's ``nsga2``,
``nsga3`` and ``moead`` (Das-Dennis directions: 99 partitions for 2 objectives, 13 for 3, i.e. 100
and 105 directions; NSGA-III's population is 100), pymoo's other particle swarms ``mopso_cd``
(archive 100) and ``cmopso``, and jMetalPy's ``smpso`` (if ``jmetal`` imports; polynomial mutation
1/n, crowding archive 100).  Every algorithm's front is capped at no more than 105 points by its
own archive or population, so HV values are comparable.  A variant of our algorithms can be given
inline, e.g. ``"imopso(constriction=True;archive='crowding')"``; its keyword values are Python
literals.

Running and resuming: every finished (problem, algorithm, seed) is appended as one JSON line to
the results file (``--results``, default ``<json>.runs.jsonl``), with the settings that define it
(budget, population and the algorithm's configuration signature).  A rerun skips every task already
there with the same settings, so an interrupted run continues where it stopped and a larger run
(more seeds, more problems) reuses the smaller one.  Tasks run on a process pool (``--workers``,
default: all cores); ``--nice`` lowers the workers' priority.

Usage::

    python -m optimise.bench_suite --json out.json                        # whole suite
    python -m optimise.bench_suite --json out.json --seeds 3 --workers 1  # smaller
    python -m optimise.bench_suite --json x.json --problems extra --algorithms imopso,nsga2
    python -m optimise.bench_suite --json out.json --table-only           # re-summarise
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import json
import os
import re
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from functools import lru_cache
from typing import Any

import numpy as np

__all__ = [
    "SUITE",
    "EXTRA",
    "ALGORITHMS",
    "make_problem",
    "make_algorithm",
    "reference_front",
    "normalised_hv",
    "igd_plus",
    "run_task",
    "run_suite",
    "summarise",
    "format_table",
    "bootstrap_median_band",
    "main",
]

REF = 1.1
ZDT = ("zdt1", "zdt2", "zdt3", "zdt4", "zdt6")
DTLZ = ("dtlz1", "dtlz2", "dtlz3", "dtlz4", "dtlz7")
WFG = tuple(f"wfg{i}" for i in range(1, 10))
SUITE: tuple[str, ...] = ZDT + DTLZ + WFG
EXTRA: tuple[str, ...] = (
    "kursawe", "dtlz5", "dtlz6", "zdt1_100", "zdt2_100", "wfg4_3", "wfg1_3", "dtlz2_5", "dtlz1_5",
)
ALGORITHMS: tuple[str, ...] = (
    "imopso", "imopso_paper", "mopso", "nsga2", "nsga3", "moead", "mopso_cd", "cmopso", "smpso",
)
OURS = ("imopso", "imopso_paper", "mopso")
DTLZ_K = {"dtlz1": 5, "dtlz2": 10, "dtlz3": 10, "dtlz4": 10, "dtlz5": 10, "dtlz6": 10, "dtlz7": 20}


# ================================================================================ problems
def _parse_problem(name: str) -> tuple[str, int | None, int | None]:
    """'dtlz2_5' -> ('dtlz2', n_obj 5, None); 'zdt1_100' -> ('zdt1', None, n_var 100)."""
    m = re.fullmatch(r"([a-z]+\d*)(?:_(\d+))?", name)
    if not m:
        raise ValueError(f"unknown problem {name!r}")
    base, suffix = m.group(1), m.group(2)
    if suffix is None:
        return base, None, None
    if base.startswith("zdt"):
        return base, None, int(suffix)
    return base, int(suffix), None


def make_problem(name: str) -> Any:
    """The pymoo problem called ``name`` (see the module docstring for the sizes)."""
    from pymoo.problems import get_problem

    base, n_obj, n_var = _parse_problem(name)
    if base.startswith("zdt"):
        return get_problem(base, n_var=n_var) if n_var else get_problem(base)
    if base.startswith("dtlz"):
        M = n_obj or 3
        return get_problem(base, n_var=M - 1 + DTLZ_K[base], n_obj=M)
    if base.startswith("wfg"):
        M = n_obj or 2
        k = 2 * (M - 1) if M > 2 else 4
        return get_problem(base, n_var=k + 20, n_obj=M, k=k)
    if base == "kursawe":
        return get_problem("kursawe")
    raise ValueError(f"unknown problem {name!r}")


def _nondominated(F: np.ndarray) -> np.ndarray:
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

    if len(F) == 0:
        return F
    return F[NonDominatedSorting().do(F, only_non_dominated_front=True)]


def _simplex(M: int, n_partitions: int) -> np.ndarray:
    from pymoo.util.ref_dirs import get_reference_directions

    return get_reference_directions("das-dennis", M, n_partitions=n_partitions)


def _grid(M: int, n: int) -> np.ndarray:
    """Grid of the (M-1)-dimensional unit cube with n points per axis, shape (n^(M-1), M-1)."""
    axes = np.meshgrid(*[np.linspace(0.0, 1.0, n)] * (M - 1), indexing="ij")
    return np.column_stack([a.reshape(-1) for a in axes])


def _sphere_from_params(X: np.ndarray) -> np.ndarray:
    """DTLZ2 front from position parameters X in [0,1]^(M-1), shape (m, M)."""
    m, k = X.shape
    M = k + 1
    F = np.ones((m, M))
    for i in range(M):
        for j in range(M - 1 - i):
            F[:, i] *= np.cos(0.5 * np.pi * X[:, j])
        if i > 0:
            F[:, i] *= np.sin(0.5 * np.pi * X[:, M - 1 - i])
    return F


@lru_cache(maxsize=None)
def reference_front(name: str) -> np.ndarray | None:
    """Dense sample of the true Pareto front of ``name``, or None if it is not known analytically."""
    base, n_obj, _ = _parse_problem(name)
    t = np.linspace(0.0, 1.0, 2001)
    if base in ("zdt1", "zdt4"):
        return np.column_stack([t, 1.0 - np.sqrt(t)])
    if base == "zdt2":
        return np.column_stack([t, 1.0 - t**2])
    if base == "zdt3":
        t = np.linspace(0.0, 0.8518328654, 20001)
        return _nondominated(np.column_stack([t, 1.0 - np.sqrt(t) - t * np.sin(10.0 * np.pi * t)]))
    if base == "zdt6":
        f1 = np.linspace(0.2807753191, 1.0, 2001)
        return np.column_stack([f1, 1.0 - f1**2])
    if base.startswith("dtlz"):
        M = n_obj or 3
        parts = {2: 2000, 3: 60, 4: 20, 5: 12}.get(M, 8)
        if base == "dtlz1":
            return 0.5 * _simplex(M, parts)
        if base in ("dtlz2", "dtlz3", "dtlz4"):
            W = _simplex(M, parts)
            return W / np.linalg.norm(W, axis=1, keepdims=True)
        if base in ("dtlz5", "dtlz6"):
            # degenerate curve: theta_1 = x1 pi/2, theta_i = pi/4 for i >= 2 (g = 0)
            X = np.full((2001, M - 1), 0.5)
            X[:, 0] = t
            return _sphere_from_params(X)
        if base == "dtlz7":
            P = _grid(M, {2: 4001, 3: 301}.get(M, 21))
            h = M - np.sum(P / 2.0 * (1.0 + np.sin(3.0 * np.pi * P)), axis=1)
            return _nondominated(np.column_stack([P, 2.0 * h]))
    if base.startswith("wfg"):
        M = n_obj or 2
        if base == "wfg2" and M == 2:
            return _wfg2_front2().copy()      # the sampled front less the points the continuous one dominates
        S = 2.0 * np.arange(1, M + 1)
        X = _grid(M, {2: 5001, 3: 101}.get(M, 15))
        if base == "wfg3":
            if M != 2:
                return None  # degenerate front for M >= 3, not needed here
            H = np.column_stack([X[:, 0], 1.0 - X[:, 0]])
        elif base in ("wfg1", "wfg2"):
            H = np.ones((len(X), M))
            for i in range(M):  # convex
                for j in range(M - 1 - i):
                    H[:, i] *= 1.0 - np.cos(0.5 * np.pi * X[:, j])
                if i > 0:
                    H[:, i] *= 1.0 - np.sin(0.5 * np.pi * X[:, M - 1 - i])
            x1 = X[:, 0]
            if base == "wfg1":  # mixed, A = 5, alpha = 1
                H[:, M - 1] = 1.0 - x1 - np.cos(10.0 * np.pi * x1 + 0.5 * np.pi) / (10.0 * np.pi)
            else:  # disconnected, A = 5, alpha = beta = 1
                H[:, M - 1] = 1.0 - x1 * np.cos(5.0 * np.pi * x1) ** 2
        else:  # wfg4-9: concave
            H = _sphere_from_params(X)
        return _nondominated(H * S)
    return None


@lru_cache(maxsize=1)
def _wfg2_front2() -> np.ndarray:
    """The two-objective WFG2 front (computed once: the dense check below takes about a second)."""
    X = _grid(2, 5001)
    H = np.column_stack([1.0 - np.cos(0.5 * np.pi * X[:, 0]), 1.0 - X[:, 0] * np.cos(5.0 * np.pi * X[:, 0]) ** 2])
    S = np.array([2.0, 4.0])
    front = _wfg2_on_front(_nondominated(H * S), S)
    front.flags.writeable = False
    return front


def _wfg2_on_front(front: np.ndarray, S: np.ndarray, n_dense: int = 10_000_001) -> np.ndarray:
    """Drop the points of a sampled two-objective WFG2 front that the continuous front dominates.

    Along x1 the first objective rises, so a point is on the front only if its second objective is
    below every value before it. A grid of 5,001 points keeps a few points just past the front's
    disconnections that a point between two grid nodes dominates (seen: 1 in 2 of 60 random samples
    of the true Pareto set); the running minimum over 10^7 nodes (a step of 1e-7, under 1e-6 in the
    objectives) removes them."""
    x = np.linspace(0.0, 1.0, n_dense)
    f1 = S[0] * (1.0 - np.cos(0.5 * np.pi * x))
    f2 = S[1] * (1.0 - x * np.cos(5.0 * np.pi * x) ** 2)
    before = np.concatenate([[np.inf], np.minimum.accumulate(f2)[:-1]])   # min of f2 at smaller x1
    i = np.searchsorted(f1, front[:, 0], side="left")                      # dense nodes with smaller f1
    best = before[np.minimum(i, n_dense - 1)]
    return front[front[:, 1] <= best + 1e-12]


def _bounds(front: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    ideal = front.min(axis=0)
    nadir = front.max(axis=0)
    return ideal, np.where(nadir - ideal > 0, nadir, ideal + 1.0)


def normalised_hv(F: np.ndarray, ideal: np.ndarray, nadir: np.ndarray) -> float:
    """Hypervolume of F normalised by (ideal, nadir) with reference point 1.1 (0 for empty F)."""
    from pymoo.indicators.hv import HV

    F = np.atleast_2d(np.asarray(F, dtype=float))
    if F.size == 0:
        return 0.0
    Z = (F - ideal) / (nadir - ideal)
    Z = Z[np.all(Z < REF, axis=1)]
    if len(Z) == 0:
        return 0.0
    return float(HV(ref_point=np.full(F.shape[1], REF))(Z))


def igd_plus(F: np.ndarray, front: np.ndarray, ideal: np.ndarray, nadir: np.ndarray) -> float:
    """IGD+ of F against the reference ``front``, both normalised by (ideal, nadir)."""
    F = np.atleast_2d(np.asarray(F, dtype=float))
    if F.size == 0:
        return float("inf")
    Z = (F - ideal) / (nadir - ideal)
    R = (front - ideal) / (nadir - ideal)
    d = np.full(len(R), np.inf)
    for s in range(0, len(R), 2000):  # chunks keep memory small for dense fronts
        diff = np.maximum(Z[None, :, :] - R[s : s + 2000, None, :], 0.0)
        d[s : s + 2000] = np.sqrt((diff**2).sum(axis=2)).min(axis=1)
    return float(d.mean())


# ================================================================================ algorithms
def _parse_variant(spec: str) -> tuple[str, dict]:
    """'imopso(a=1;b="x")' -> ('imopso', {'a': 1, 'b': 'x'}); plain names have no keywords."""
    m = re.fullmatch(r"\s*([a-z_0-9]+)\s*(?:\((.*)\))?\s*", spec)
    if not m:
        raise ValueError(f"bad algorithm spec {spec!r}")
    kw: dict = {}
    if m.group(2):
        for part in m.group(2).split(";"):
            if not part.strip():
                continue
            k, v = part.split("=", 1)
            try:
                kw[k.strip()] = ast.literal_eval(v.strip())
            except (ValueError, SyntaxError):
                kw[k.strip()] = v.strip()
    return m.group(1), kw


def _ref_dirs(n_obj: int) -> np.ndarray:
    return _simplex(n_obj, {2: 99, 3: 13, 4: 7, 5: 5}.get(n_obj, 4))


def make_algorithm(spec: str, pop_size: int, n_obj: int) -> Any:
    """A fresh pymoo algorithm for ``spec`` (a name of ``ALGORITHMS`` or an inline variant)."""
    name, kw = _parse_variant(spec)
    if name in OURS:
        from optimise.imopso import IMOPSO, MOPSO

        if name == "imopso":
            return IMOPSO(pop_size=pop_size, **kw)
        if name == "imopso_paper":
            return IMOPSO.paper(pop_size=pop_size, **kw)
        return MOPSO(pop_size=pop_size, **kw)
    if name == "nsga2":
        from pymoo.algorithms.moo.nsga2 import NSGA2

        return NSGA2(pop_size=pop_size, **kw)
    if name == "nsga3":
        from pymoo.algorithms.moo.nsga3 import NSGA3

        return NSGA3(ref_dirs=_ref_dirs(n_obj), pop_size=pop_size, **kw)
    if name == "moead":
        from pymoo.algorithms.moo.moead import MOEAD

        return MOEAD(ref_dirs=_ref_dirs(n_obj), **kw)
    if name == "mopso_cd":
        from pymoo.algorithms.moo.mopso_cd import MOPSO_CD

        return MOPSO_CD(pop_size=pop_size, archive_size=pop_size, **kw)
    if name == "cmopso":
        from pymoo.algorithms.moo.cmopso import CMOPSO

        return CMOPSO(pop_size=pop_size, **kw)
    raise ValueError(f"unknown algorithm {spec!r}")


def available(spec: str) -> bool:
    """True if the algorithm can run here (SMPSO needs ``jmetal``)."""
    if _parse_variant(spec)[0] != "smpso":
        return True
    try:
        import jmetal  # noqa: F401
    except ImportError:
        return False
    return True


def signature(spec: str, pop_size: int) -> str:
    """Short hash of the algorithm's configuration, so stored runs of an older default are not reused."""
    name, kw = _parse_variant(spec)
    if name in OURS:
        alg = make_algorithm(spec, pop_size, 2)
        text = json.dumps(alg.config(), sort_keys=True, default=str)
    elif name == "smpso":
        import importlib.metadata as md

        text = f"smpso pm 1/n di 20 crowding {pop_size} jmetalpy {md.version('jmetalpy')} {kw}"
    else:
        import pymoo

        text = f"{name} pymoo {pymoo.__version__} {sorted(kw.items())}"
    return hashlib.sha1(text.encode()).hexdigest()[:10]


def _run_smpso(problem: Any, pop_size: int, n_evals: int, seed: int) -> np.ndarray:
    """jMetalPy SMPSO on a pymoo problem; returns the final leader archive F, shape (m, n_obj)."""
    import logging
    import random

    from jmetal.algorithm.multiobjective.smpso import SMPSO
    from jmetal.core.problem import FloatProblem
    from jmetal.operator.mutation import PolynomialMutation
    from jmetal.util.archive import CrowdingDistanceArchive
    from jmetal.util.termination_criterion import StoppingByEvaluations

    class _Adapter(FloatProblem):
        def __init__(self) -> None:
            super().__init__()
            self.lower_bound = [float(v) for v in np.broadcast_to(problem.xl, problem.n_var)]
            self.upper_bound = [float(v) for v in np.broadcast_to(problem.xu, problem.n_var)]

        def number_of_objectives(self) -> int:
            return int(problem.n_obj)

        def number_of_constraints(self) -> int:
            return 0

        def evaluate(self, solution: Any) -> Any:
            f = problem.evaluate(np.asarray(solution.variables, dtype=float)[None, :])[0]
            solution.objectives = [float(v) for v in f]
            return solution

        def name(self) -> str:
            return "pymoo-adapter"

    logging.getLogger("jmetal").setLevel(logging.WARNING)
    random.seed(seed)
    np.random.seed(seed)
    alg = SMPSO(
        problem=_Adapter(),
        swarm_size=pop_size,
        mutation=PolynomialMutation(probability=1.0 / problem.n_var, distribution_index=20.0),
        leaders=CrowdingDistanceArchive(pop_size),
        termination_criterion=StoppingByEvaluations(max_evaluations=n_evals),
        rng=np.random.default_rng(seed),
    )
    alg.run()
    return np.array([s.objectives for s in alg.result()], dtype=float)


def final_front(spec: str, problem: Any, pop_size: int, n_evals: int, seed: int) -> np.ndarray:
    """Run ``spec`` on ``problem`` for ``n_evals`` evaluations; its non-dominated feasible front."""
    from pymoo.optimize import minimize

    if _parse_variant(spec)[0] == "smpso":
        F = _run_smpso(problem, pop_size, n_evals, seed)
    else:
        alg = make_algorithm(spec, pop_size, problem.n_obj)
        res = minimize(problem, alg, ("n_eval", n_evals), seed=seed)
        opt = res.opt if res.opt is not None else []
        if len(opt) == 0:
            return np.zeros((0, problem.n_obj))
        F = np.atleast_2d(opt.get("F")).astype(float)
        CV = np.asarray(opt.get("CV"), dtype=float).reshape(len(F), -1)[:, 0]
        F = F[CV <= 0.0]
    F = F[np.all(np.isfinite(F), axis=1)]
    return _nondominated(F)


def run_task(task: dict) -> dict:
    """One (problem, algorithm, seed) run: the record stored in the results file."""
    import warnings

    warnings.filterwarnings("ignore")
    problem = make_problem(task["problem"])
    t0 = time.process_time()
    F = final_front(task["algorithm"], problem, task["pop"], task["evals"], task["seed"])
    seconds = time.process_time() - t0
    rec = dict(task)
    rec.update(seconds=round(seconds, 3), n_front=int(len(F)), F=np.round(F, 8).tolist())
    front = reference_front(task["problem"])
    if front is not None:
        ideal, nadir = _bounds(front)
        rec["hv"] = normalised_hv(F, ideal, nadir)
        rec["igd_plus"] = igd_plus(F, front, ideal, nadir)
    return rec


def _key(rec: dict) -> tuple:
    return (rec["problem"], rec["algorithm"], int(rec["seed"]), int(rec["evals"]), int(rec["pop"]), rec["sig"])


def load_results(path: str) -> list[dict]:
    """Records of a results file (JSON lines); a truncated last line is ignored."""
    out = []
    if not os.path.exists(path):
        return out
    with open(path) as fh:
        for line in fh:
            line = line.strip()
            if not line:
                continue
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return out


def _nice_init(level: int) -> None:
    if level:
        try:
            os.nice(level)
        except OSError:
            pass


def run_suite(
    problems: Sequence[str],
    algorithms: Sequence[str],
    seeds: Iterable[int],
    results_path: str,
    pop_size: int = 100,
    n_evals: int = 25_000,
    workers: int | None = None,
    nice: int = 0,
    progress: Callable[[str], None] | None = None,
) -> list[dict]:
    """Run every missing (problem, algorithm, seed), appending each record to ``results_path``.

    Returns:
        The records of the requested tasks (stored and new).
    """
    algs = [a for a in algorithms if available(a)]
    sigs = {a: signature(a, pop_size) for a in algs}
    tasks = [
        dict(problem=p, algorithm=a, seed=int(s), evals=int(n_evals), pop=int(pop_size), sig=sigs[a])
        for p in problems for a in algs for s in seeds
    ]
    done = {_key(r): r for r in load_results(results_path)}
    todo = [t for t in tasks if _key(t) not in done]
    if progress:
        progress(f"{len(tasks)} tasks, {len(tasks) - len(todo)} already in {results_path}, {len(todo)} to run")
    workers = workers or os.cpu_count() or 1

    def store(rec: dict) -> None:
        done[_key(rec)] = rec
        with open(results_path, "a") as fh:
            fh.write(json.dumps(rec) + "\n")
        if progress:
            hv = rec.get("hv")
            progress(f"{rec['problem']} {rec['algorithm']} seed {rec['seed']}: "
                     f"hv {hv if hv is None else round(hv, 4)} ({rec['seconds']:.1f} s)")

    if todo:
        if workers <= 1:
            _nice_init(nice)
            for t in todo:
                store(run_task(t))
        else:
            with ProcessPoolExecutor(max_workers=workers, initializer=_nice_init, initargs=(nice,)) as ex:
                pending = {ex.submit(run_task, t) for t in todo[: 2 * workers]}
                queue = list(todo[2 * workers :])
                while pending:
                    finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for f in finished:
                        store(f.result())
                        if queue:
                            pending.add(ex.submit(run_task, queue.pop(0)))
    return [done[_key(t)] for t in tasks]


# ================================================================================ summary
def _pooled_metrics(records: list[dict]) -> None:
    """Fill in hv / igd_plus for problems without an analytic front (reference = pooled union)."""
    by_problem: dict[str, list[dict]] = {}
    for r in records:
        if reference_front(r["problem"]) is None:
            by_problem.setdefault(r["problem"], []).append(r)
    for recs in by_problem.values():
        allF = [np.asarray(r["F"], dtype=float) for r in recs if r["F"]]
        front = _nondominated(np.vstack(allF))
        ideal, nadir = _bounds(front)
        for r in recs:
            F = np.asarray(r["F"], dtype=float).reshape(-1, front.shape[1])
            r["hv"] = normalised_hv(F, ideal, nadir)
            r["igd_plus"] = igd_plus(F, front, ideal, nadir)


def bootstrap_median_band(values: Sequence[float], n_boot: int = 2000, q: float = 0.95, seed: int = 0) -> float:
    """Half-width of the central ``q`` interval of the seed-bootstrap distribution of the median.

    The seeds are resampled with replacement ``n_boot`` times; the returned half-width
    ``(hi - lo) / 2`` is how far the median of that many seeds moves by chance alone.
    """
    v = np.asarray(values, dtype=float)
    if len(v) < 2:
        return 0.0
    rng = np.random.default_rng(seed)
    med = np.median(v[rng.integers(len(v), size=(n_boot, len(v)))], axis=1)
    lo, hi = np.quantile(med, [(1 - q) / 2, (1 + q) / 2])
    return float(hi - lo) / 2.0


def summarise(records: list[dict]) -> dict:
    """Per problem and algorithm: median, q1, q3 of HV and IGD+, median seconds, the seeds."""
    _pooled_metrics(records)
    out: dict = {}
    for r in records:
        out.setdefault(r["problem"], {}).setdefault(r["algorithm"], []).append(r)
    summary: dict = {}
    for p, algs in out.items():
        summary[p] = {}
        for a, recs in algs.items():
            recs = sorted(recs, key=lambda r: r["seed"])
            hv = np.array([r["hv"] for r in recs])
            ig = np.array([r["igd_plus"] for r in recs])
            summary[p][a] = {
                "hv_median": float(np.median(hv)),
                "hv_q1": float(np.percentile(hv, 25)),
                "hv_q3": float(np.percentile(hv, 75)),
                "igd_plus_median": float(np.median(ig)),
                "igd_plus_q1": float(np.percentile(ig, 25)),
                "igd_plus_q3": float(np.percentile(ig, 75)),
                "hv_band95": bootstrap_median_band(hv),
                "seconds_median": float(np.median([r["seconds"] for r in recs])),
                "seeds": [int(r["seed"]) for r in recs],
                "hv": hv.tolist(),
                "igd_plus": ig.tolist(),
            }
    return summary


def compare(summary: dict, algorithm: str = "imopso", baseline: str = "nsga2") -> dict:
    """``algorithm`` vs ``baseline`` per problem: difference of medians and the noise band.

    The band is the larger of the two algorithms' 95 % seed-bootstrap half-widths of the median
    (``bootstrap_median_band``).  "tie" when |difference| <= band, else "win" / "loss".
    """
    out = {}
    for p, row in summary.items():
        if algorithm not in row or baseline not in row:
            continue
        d = row[algorithm]["hv_median"] - row[baseline]["hv_median"]
        band = max(row[algorithm]["hv_band95"], row[baseline]["hv_band95"])
        out[p] = {"diff": d, "band": band, "verdict": "tie" if abs(d) <= band else ("win" if d > 0 else "loss")}
    return out


def format_table(summary: dict, metric: str = "hv", algorithms: Sequence[str] | None = None, digits: int = 3) -> str:
    """Markdown table: median [q1, q3] of ``metric`` per problem (rows) and algorithm (columns).

    The best median of a row is in bold (highest HV, lowest IGD+).
    """
    probs = list(summary)
    algs = list(algorithms) if algorithms else []
    if not algs:
        for p in probs:
            for a in summary[p]:
                if a not in algs:
                    algs.append(a)
    lines = ["| problem | " + " | ".join(algs) + " |", "|---" * (len(algs) + 1) + "|"]
    for p in probs:
        row = summary[p]
        meds = [row[a][f"{metric}_median"] for a in algs if a in row]
        best = max(meds) if metric == "hv" else min(meds)
        cells = []
        for a in algs:
            if a not in row:
                cells.append("-")
                continue
            s = row[a]
            m = s[f"{metric}_median"]
            txt = f"{m:.{digits}f} [{s[f'{metric}_q1']:.{digits}f}, {s[f'{metric}_q3']:.{digits}f}]"
            cells.append(f"**{txt}**" if m == best else txt)
        lines.append(f"| {p} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _expand_problems(text: str) -> list[str]:
    out: list[str] = []
    for part in text.split(","):
        part = part.strip()
        if part == "suite":
            out += SUITE
        elif part == "extra":
            out += EXTRA
        elif part in ("zdt", "dtlz", "wfg"):
            out += {"zdt": ZDT, "dtlz": DTLZ, "wfg": WFG}[part]
        elif part:
            out.append(part)
    return out


def _expand_seeds(text: str) -> list[int]:
    if "-" in text or "," in text:
        seeds: list[int] = []
        for part in text.split(","):
            if "-" in part:
                a, b = part.split("-")
                seeds += range(int(a), int(b) + 1)
            else:
                seeds.append(int(part))
        return seeds
    return list(range(int(text)))


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", required=True, help="summary output (JSON)")
    ap.add_argument("--results", default=None, help="per-run results file, JSON lines (default <json>.runs.jsonl)")
    ap.add_argument("--problems", default="suite", help="comma list; 'suite', 'extra', 'zdt', 'dtlz', 'wfg' expand")
    ap.add_argument("--algorithms", default=",".join(ALGORITHMS), help="comma list (inline variants: name(k=v;k=v))")
    ap.add_argument("--seeds", default="10", help="N (seeds 0..N-1) or a list/range such as 0-4,7")
    ap.add_argument("--pop", type=int, default=100)
    ap.add_argument("--evals", type=int, default=25_000)
    ap.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    ap.add_argument("--nice", type=int, default=0, help="niceness added to the worker processes")
    ap.add_argument("--table-only", action="store_true", help="summarise the stored runs, run nothing")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    problems = _expand_problems(a.problems)
    algs = [s for s in re.split(r",(?![^()]*\))", a.algorithms) if s.strip()]
    skipped = [s for s in algs if not available(s)]
    if skipped:
        print(f"skipping unavailable algorithms: {', '.join(skipped)}", file=sys.stderr)
    algs = [s for s in algs if available(s)]
    seeds = _expand_seeds(a.seeds)
    results = a.results or (os.path.splitext(a.json)[0] + ".runs.jsonl")
    log = None if a.quiet else (lambda s: print(s, flush=True))
    if a.table_only:
        sigs = {s: signature(s, a.pop) for s in algs}
        want = {(p, s, sd, a.evals, a.pop, sigs[s]) for p in problems for s in algs for sd in seeds}
        records = [r for r in load_results(results) if _key(r) in want]
    else:
        records = run_suite(problems, algs, seeds, results, a.pop, a.evals, a.workers, a.nice, log)
    summary = summarise(records)
    cmp_ = compare(summary) if "imopso" in algs and "nsga2" in algs else {}
    doc = {
        "settings": dict(problems=problems, algorithms=algs, seeds=seeds, pop=a.pop, evals=a.evals,
                         ref_point=REF, normalisation="true front ideal/nadir", results=results),
        "summary": summary,
        "imopso_vs_nsga2": cmp_,
    }
    with open(a.json, "w") as fh:
        json.dump(doc, fh, indent=1)
    n = len(seeds)
    print(f"\nHV, median [IQR] over {n} seeds, {a.evals} evaluations, pop {a.pop}, "
          f"normalised by the true front, reference {REF}\n")
    print(format_table(summary, "hv", algs))
    print("\nIGD+ (normalised), median [IQR]\n")
    print(format_table(summary, "igd_plus", algs))
    if cmp_:
        print("\nimopso vs nsga2 (median HV difference, 95 % seed-bootstrap band):")
        for p, c in cmp_.items():
            print(f"  {p:10s} {c['diff']:+.4f} +- {c['band']:.4f} {c['verdict']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
