"""The explorer: sliders that retrain and redraw.

:mod:`~rlcourse.explorer.widgets` (``widgets.explorer(...)``, the ipywidgets
layer, with its status line), :mod:`~rlcourse.explorer.controls` (each control
as data, tested without widgets) and :mod:`~rlcourse.explorer.result_cache`
(results already computed, shown again).

What it may import: everything beneath it, the instructor's announced settings
(:mod:`rlcourse.teaching.announced`) included. Nothing in the package imports
it (``lint-imports``).
"""
