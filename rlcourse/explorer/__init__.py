"""The explorer: sliders that retrain and redraw.

- :mod:`~rlcourse.explorer.widgets`: ``widgets.explorer(...)``, the ipywidgets layer;
- :mod:`~rlcourse.explorer.controls`: each control as data (what it sets, its
  range), tested without widgets;
- :mod:`~rlcourse.explorer.status`: the status line's words, for the student
  and (in its tooltip) for the instructor;
- :mod:`~rlcourse.explorer.result_cache`: results already computed, shown again at once.

What it may import: everything beneath it, the instructor's announced
settings (:mod:`rlcourse.teaching.announced`) included, which it shows
without training. Nothing in the package imports it (``lint-imports``).
"""
