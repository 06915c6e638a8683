"""The explorer: sliders that retrain and redraw.

:mod:`~rlcourse.explorer.widgets` (``widgets.explorer(...)``, the ipywidgets
layer, with its status line and its cache of results already shown) and
:mod:`~rlcourse.explorer.controls` (each control as data, tested without widgets).

What it may import: everything beneath it, the instructor's announced settings
(:mod:`rlcourse.teaching.announced`) included. Nothing in the package imports
it (``lint-imports``).
"""
