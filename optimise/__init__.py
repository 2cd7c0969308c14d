"""Optimisers for the HPS design study: IMOPSO (paper section 4.2), classic MOPSO, test functions.

Import-light: only NumPy and pymoo.  The suspension problem (``optimise.problem``) imports
``hps_mujoco`` and is deliberately not imported here.
"""

from optimise.imopso import IMOPSO, MOPSO
from optimise.testfunctions import Griewank, Zakharov, ft1, ft2

__all__ = ["IMOPSO", "MOPSO", "Zakharov", "Griewank", "ft1", "ft2"]
