"""The paper's Figures 2-7 (Al-Bedoor & Khulief 1996): their cases, statements and checks.

:mod:`~flexarm.paper.figures` holds :data:`FIGURES` (every curve a scenario file in
``flexarm/data/paper``) and the check of each figure's statement;
:mod:`~flexarm.paper.measure` the measures of an oscillating signal (period, amplitude, offset)
the checks use; :mod:`~flexarm.paper.reproduce` runs the figures and writes PNG, CSV and
``report.md`` (``flexarm reproduce``). The figures themselves are drawn by
:func:`flexarm.plots.plot_paper_figure`.
"""

from .figures import FIGURES, Curve, Finding, PaperFigure, load_paper_scenario, scenario_path

# (the functions of measure and reproduce stay in their modules: a re-exported reproduce()
# would hide the module flexarm.paper.reproduce)
__all__ = ["FIGURES", "Curve", "Finding", "PaperFigure", "load_paper_scenario", "scenario_path"]
