"""Closures stage: filling-model fits per DNS case and closures across sweeps (docs/physics.md §5-§6;
thesis 4.4, 5.4).

Two steps, each a pure function of its input plus a thin file layer:

1. **Per case** (:func:`fit_case`, :func:`fit_joint`): the two-particle filling model
   (4.6-4.7, A.1-A.3) with its analytical solution (A.11-A.20) is fitted by least squares to
   the DNS series ``V_b+, L_p1+, L_p2+`` for ``t+ >= t_start`` (1: the end of stage I, sec.
   4.2.4), the initial condition being the data at ``t_start``. Free: ``phi_m1, phi_m2`` and, if
   asked, the filling rate ``a`` (per case, or shared by a sweep). The stage-I volume is
   ``V_b0+ = V_b+(t+ = 1)``.
2. **Across a sweep** (:func:`fit_collapse`, :func:`fit_closures`): the closures of sec.
   4.4.1-4.4.2 (4.14-4.22) and 5.4.1-5.4.2 (5.10-5.23), all ``y = R_r^m (h0+)^n P(S+/h0+)``, with
   the exponents searched for the best collapse; what the sweep cannot identify is fixed at the
   published value and flagged.

Units (docs/physics.md §1): lengths over R2, volumes over R_eff^3, times over
``t_ref = R_eff mu_l / sigma``, as the DNS writes them.

Modules, by concern: :mod:`.inputs` (the input contract: bridge.csv, case.json, the fitted
window), :mod:`.case_fit` (per-case fit), :mod:`.collapse` (closures across a sweep),
:mod:`.settings` (defaults from the schema, published a, the closures per kind, config checks),
:mod:`.tables` (case_fits.csv, the closure set, comparison.csv), :mod:`.plots` (figures),
:mod:`.runner` (the two steps of the rules and their output files).
"""
from .case_fit import CaseFit, fit_case, fit_joint, model_series
from .collapse import COEFFS, CollapseFit, LinearFit, collapse_score, fit_collapse, fit_delta_phi, n_distinct
from .inputs import (REQUIRED_COLUMNS, REQUIRED_META, SERIES, CaseData, CaseSkipped, FitError, FitInputError, Series,
                     check_case, fit_window, read_case)
from .plots import plot_case, plot_collapse, plot_delta_phi, plot_overlay, plot_phi_h0, plot_poly_stage1
from .runner import CLOSURE_FIGURES, OVERLAY_FIGURE, case_outputs, closure_outputs, run_case_fits, run_closures
from .settings import CLOSURES, DEFAULTS, EQUATIONS, PUBLISHED_A, check_config, settings_with_defaults
from .tables import case_row, collapse_table, comparison_table, fit_cases, fit_closures

__all__ = [
    "CLOSURES", "CLOSURE_FIGURES", "COEFFS", "DEFAULTS", "EQUATIONS", "OVERLAY_FIGURE", "PUBLISHED_A", "REQUIRED_COLUMNS",
    "REQUIRED_META", "SERIES", "CaseData", "CaseFit", "CaseSkipped", "CollapseFit", "FitError", "FitInputError",
    "LinearFit", "Series", "case_outputs", "case_row", "check_case", "check_config", "closure_outputs", "collapse_score",
    "collapse_table", "comparison_table", "fit_case", "fit_cases", "fit_closures", "fit_collapse", "fit_delta_phi",
    "fit_joint", "fit_window", "model_series", "n_distinct", "plot_case", "plot_collapse", "plot_delta_phi",
    "plot_overlay", "plot_phi_h0", "plot_poly_stage1", "read_case", "run_case_fits", "run_closures",
    "settings_with_defaults",
]
