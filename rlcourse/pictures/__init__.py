"""The figures: learning curves, maps, histograms, tiles, animations, alt text.

:mod:`~rlcourse.pictures.plots` (the maps, histograms and curves importable from
it too), :mod:`~rlcourse.pictures.tile_plots`, :mod:`~rlcourse.pictures.animation`,
the explorer's :mod:`~rlcourse.pictures.experiment_figure` (its axis limits
steady), and every figure's :mod:`~rlcourse.pictures.figure_style` and alt
text (:mod:`~rlcourse.pictures.descriptions`).

What it may import: matplotlib, the core (:mod:`rlcourse.core`) and
:mod:`rlcourse.experiment`; never ipywidgets, the explorer, the teaching
tools or the checks (``lint-imports``).
"""
