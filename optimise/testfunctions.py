"""Single-objective test functions of the paper's Table 2 as pymoo Problems.

ft1, Zakharov:  f(x) = sum x_i^2 + (sum 0.5 i x_i)^2 + (sum 0.5 i x_i)^4,      x in [-5, 5]^m
ft2, Griewank:  f(x) = sum x_i^2 / 4000 - prod cos(x_i / sqrt(i)) + 1,         x in [-3, 1]^m
(i = 1..m, m = 30 in the paper).  Both have their global minimum f = 0 at x = 0.

The paper prints the Griewank domain as [-3, 1] (the usual one is [-600, 600]); the domain is a
parameter here and ``GRIEWANK_PAPER_DOMAIN`` records the one used by default.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pymoo.core.problem import Problem

__all__ = ["Zakharov", "Griewank", "ft1", "ft2", "GRIEWANK_PAPER_DOMAIN", "ZAKHAROV_DOMAIN"]

ZAKHAROV_DOMAIN: tuple[float, float] = (-5.0, 5.0)
GRIEWANK_PAPER_DOMAIN: tuple[float, float] = (-3.0, 1.0)


def zakharov(X: np.ndarray) -> np.ndarray:
    """Zakharov function, X shape (n, m) -> f shape (n,)."""
    X = np.atleast_2d(X)
    i = np.arange(1, X.shape[1] + 1)
    s = (0.5 * i * X).sum(axis=1)
    return (X**2).sum(axis=1) + s**2 + s**4


def griewank(X: np.ndarray) -> np.ndarray:
    """Griewank function, X shape (n, m) -> f shape (n,)."""
    X = np.atleast_2d(X)
    i = np.arange(1, X.shape[1] + 1)
    return (X**2).sum(axis=1) / 4000.0 - np.prod(np.cos(X / np.sqrt(i)), axis=1) + 1.0


class Zakharov(Problem):
    """ft1 (Zakharov), single objective, ``n_var`` variables in ``domain`` (default [-5, 5])."""

    def __init__(self, n_var: int = 30, domain: tuple[float, float] = ZAKHAROV_DOMAIN) -> None:
        self.domain = (float(domain[0]), float(domain[1]))
        super().__init__(
            n_var=n_var, n_obj=1, n_ieq_constr=0, xl=self.domain[0], xu=self.domain[1], vtype=float
        )

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        out["F"] = zakharov(x)[:, None]

    def _calc_pareto_front(self, *args: Any, **kwargs: Any) -> np.ndarray:
        return np.array([[0.0]])


class Griewank(Problem):
    """ft2 (Griewank), single objective, ``n_var`` variables in ``domain`` (default [-3, 1])."""

    def __init__(self, n_var: int = 30, domain: tuple[float, float] = GRIEWANK_PAPER_DOMAIN) -> None:
        self.domain = (float(domain[0]), float(domain[1]))
        super().__init__(
            n_var=n_var, n_obj=1, n_ieq_constr=0, xl=self.domain[0], xu=self.domain[1], vtype=float
        )

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        out["F"] = griewank(x)[:, None]

    def _calc_pareto_front(self, *args: Any, **kwargs: Any) -> np.ndarray:
        return np.array([[0.0]])


def ft1(n_var: int = 30) -> Zakharov:
    """Table 2 ft1: Zakharov on [-5, 5]^n_var."""
    return Zakharov(n_var=n_var)


def ft2(n_var: int = 30, domain: tuple[float, float] = GRIEWANK_PAPER_DOMAIN) -> Griewank:
    """Table 2 ft2: Griewank on ``domain``^n_var (paper: [-3, 1])."""
    return Griewank(n_var=n_var, domain=domain)
