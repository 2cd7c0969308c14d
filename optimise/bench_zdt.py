"""Benchmark IMOPSO against MOPSO, NSGA-II and other swarm optimisers (not a test).

Problems: ZDT1, ZDT2, ZDT3 (the quality goal), ZDT4 (multimodal: 21^9 local fronts, checks that the
adaptive mutation helps to escape local optima), ZDT6 (non-uniform density) and DTLZ2 with two
objectives (interior optimum x_i = 0.5), all from pymoo.  Budget: pop 100 x 250 generations =
25,000 evaluations; 10 seeds; median hypervolume with reference point (1.1, 1.1) (pymoo HV).

Algorithms: IMOPSO, MOPSO (this package), pymoo NSGA2, pymoo MOPSO_CD (archive 100, like every
other front here), pymoo CMOPSO, jMetalPy SMPSO (if ``jmetal`` is importable; skipped otherwise).
SMPSO runs on the pymoo problem through a small adapter, so every algorithm sees the same function.

Usage::

    python -m optimise.bench_zdt                       # full table (about 10 min on 2 cores)
    python -m optimise.bench_zdt --problems zdt1 --seeds 3 --algorithms imopso,nsga2
    python -m optimise.bench_zdt --json bench.json --jobs 2
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from optimise.algorithms import ALGORITHMS as OUR_ALGORITHMS
from optimise.algorithms import make_algorithm

REF_POINT = (1.1, 1.1)
PROBLEMS: tuple[str, ...] = ("zdt1", "zdt2", "zdt3", "zdt4", "zdt6", "dtlz2")
ALGORITHMS: tuple[str, ...] = ("imopso", "mopso", "nsga2", "mopso_cd", "cmopso", "smpso")


def make_problem(name: str) -> Any:
    """pymoo problem by name ("dtlz2" gets n_obj=2, 11 variables)."""
    from pymoo.problems import get_problem

    if name.startswith("dtlz"):
        return get_problem(name, n_obj=2)
    return get_problem(name)


def available_algorithms() -> list[str]:
    """Names in ``ALGORITHMS`` that can run in this environment."""
    out = ["imopso", "mopso", "nsga2", "mopso_cd"]
    try:
        from pymoo.algorithms.moo.cmopso import CMOPSO  # noqa: F401

        out.append("cmopso")
    except ImportError:
        pass
    try:
        import jmetal  # noqa: F401

        out.append("smpso")
    except ImportError:
        pass
    return out


def _pymoo_algorithm(name: str, pop_size: int) -> Any:
    if name in OUR_ALGORITHMS:
        return make_algorithm(name, pop_size)
    if name == "mopso_cd":
        from pymoo.algorithms.moo.mopso_cd import MOPSO_CD

        return MOPSO_CD(pop_size=pop_size, archive_size=pop_size)
    if name == "cmopso":
        from pymoo.algorithms.moo.cmopso import CMOPSO

        return CMOPSO(pop_size=pop_size)
    raise ValueError(f"unknown pymoo algorithm {name!r}")


def _run_smpso(problem: Any, pop_size: int, n_gen: int, seed: int) -> np.ndarray:
    """jMetalPy SMPSO on a pymoo problem; returns the final leader archive F, shape (m, 2)."""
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
            self.lower_bound = [float(v) for v in problem.xl]
            self.upper_bound = [float(v) for v in problem.xu]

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
    adapted = _Adapter()
    alg = SMPSO(
        problem=adapted,
        swarm_size=pop_size,
        mutation=PolynomialMutation(probability=1.0 / problem.n_var, distribution_index=20.0),
        leaders=CrowdingDistanceArchive(pop_size),
        termination_criterion=StoppingByEvaluations(max_evaluations=pop_size * n_gen),
        rng=np.random.default_rng(seed),
    )
    alg.run()
    return np.array([s.objectives for s in alg.result()], dtype=float)


def run_one(algorithm: str, problem_name: str, seed: int, pop_size: int = 100, n_gen: int = 250) -> dict:
    """One run; returns {"hv", "seconds", "n_front"}."""
    from pymoo.indicators.hv import HV
    from pymoo.optimize import minimize

    problem = make_problem(problem_name)
    t0 = time.perf_counter()
    if algorithm == "smpso":
        F = _run_smpso(problem, pop_size, n_gen, seed)
    else:
        res = minimize(problem, _pymoo_algorithm(algorithm, pop_size), ("n_gen", n_gen), seed=seed)
        F = np.zeros((0, problem.n_obj)) if res.F is None else np.atleast_2d(res.F)
    seconds = time.perf_counter() - t0
    F = F[np.all(np.isfinite(F), axis=1)]
    hv = float(HV(ref_point=np.array(REF_POINT))(F)) if len(F) else 0.0
    return {"hv": hv, "seconds": seconds, "n_front": int(len(F))}


def _run_one_tuple(args: tuple) -> tuple:
    alg, prob, seed, pop, ngen = args
    return alg, prob, seed, run_one(alg, prob, seed, pop, ngen)


def benchmark(
    problems: Sequence[str] = PROBLEMS,
    algorithms: Sequence[str] | None = None,
    seeds: int = 10,
    pop_size: int = 100,
    n_gen: int = 250,
    jobs: int = 2,
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Run every (algorithm, problem, seed) and summarise.

    Returns:
        {"settings": {...}, "results": {problem: {algorithm: {"median", "q1", "q3", "hv": [..],
        "seconds_median"}}}}.
    """
    algs = [a for a in (algorithms or ALGORITHMS) if a in available_algorithms()]
    tasks = [(a, p, s, pop_size, n_gen) for p in problems for a in algs for s in range(seeds)]
    raw: dict = {p: {a: [None] * seeds for a in algs} for p in problems}
    if jobs > 1:
        with ProcessPoolExecutor(max_workers=jobs) as ex:
            for a, p, s, r in ex.map(_run_one_tuple, tasks):
                raw[p][a][s] = r
                if progress:
                    progress(f"{p} {a} seed {s}: hv {r['hv']:.4f} ({r['seconds']:.1f} s)")
    else:
        for t in tasks:
            a, p, s, r = _run_one_tuple(t)
            raw[p][a][s] = r
            if progress:
                progress(f"{p} {a} seed {s}: hv {r['hv']:.4f} ({r['seconds']:.1f} s)")
    results: dict = {}
    for p in problems:
        results[p] = {}
        for a in algs:
            hv = np.array([r["hv"] for r in raw[p][a]])
            sec = np.array([r["seconds"] for r in raw[p][a]])
            results[p][a] = {
                "median": float(np.median(hv)),
                "q1": float(np.percentile(hv, 25)),
                "q3": float(np.percentile(hv, 75)),
                "hv": hv.tolist(),
                "seconds_median": float(np.median(sec)),
            }
    settings = dict(
        problems=list(problems), algorithms=algs, seeds=seeds, pop_size=pop_size, n_gen=n_gen,
        evaluations=pop_size * n_gen, ref_point=list(REF_POINT),
    )
    return {"settings": settings, "results": results}


def format_table(summary: dict) -> str:
    """Markdown table: median HV (and median seconds per run) per problem and algorithm."""
    algs = summary["settings"]["algorithms"]
    lines = ["| problem | " + " | ".join(algs) + " |", "|---" * (len(algs) + 1) + "|"]
    for p, row in summary["results"].items():
        best = max(row[a]["median"] for a in algs)
        cells = []
        for a in algs:
            m = row[a]["median"]
            cell = f"{m:.4f}"
            cells.append(f"**{cell}**" if m == best else cell)
        lines.append(f"| {p} | " + " | ".join(cells) + " |")
    lines.append("| s/run | " + " | ".join(
        f"{np.median([summary['results'][p][a]['seconds_median'] for p in summary['results']]):.1f}"
        for a in algs) + " |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--problems", default=",".join(PROBLEMS))
    ap.add_argument("--algorithms", default=",".join(ALGORITHMS))
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--pop-size", type=int, default=100)
    ap.add_argument("--n-gen", type=int, default=250)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json", default=None, help="write the full results to this file")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    algs = args.algorithms.split(",")
    missing = [a for a in algs if a not in available_algorithms()]
    if missing:
        print(f"skipping unavailable algorithms: {', '.join(missing)}")
    summary = benchmark(
        problems=args.problems.split(","), algorithms=algs, seeds=args.seeds,
        pop_size=args.pop_size, n_gen=args.n_gen, jobs=args.jobs,
        progress=None if args.quiet else (lambda s: print(s, flush=True)),
    )
    s = summary["settings"]
    print(f"\nmedian hypervolume over {s['seeds']} seeds, {s['evaluations']} evaluations "
          f"(pop {s['pop_size']} x {s['n_gen']} gen), reference point {tuple(s['ref_point'])}\n")
    print(format_table(summary))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(summary, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
