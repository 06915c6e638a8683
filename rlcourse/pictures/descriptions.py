"""Alt text for figures, written by the code that drew them.

:func:`describe` records on an Axes what a plot function drew;
:func:`figure_description` joins a figure's records. JupyterLab 4 draws ``image/png``
without ``alt``: once this module is imported, IPython shows each as ``<img alt=...>``.

Example (the other Axes is described by its title and label):
    >>> import matplotlib.pyplot as plt
    >>> fig, (left, right) = plt.subplots(1, 2)
    >>> _ = describe(left, "return histogram of 100 episodes; mean 21.3")
    >>> _ = right.set_title("epsilon"), right.set_xlabel("episode")
    >>> print(figure_description(fig))  # doctest: +NORMALIZE_WHITESPACE
    Figure of 2 panels: (1) return histogram of 100 episodes; mean 21.3.
    (2) epsilon, x axis: episode.
"""

from __future__ import annotations

import base64
import html
import weakref

import matplotlib
from IPython import get_ipython
from IPython.core.pylabtools import print_figure
from IPython.display import publish_display_data
from matplotlib.axes import Axes
from matplotlib.figure import Figure

_descriptions: weakref.WeakKeyDictionary[Axes, list[str]] = weakref.WeakKeyDictionary()


def describe(ax: Axes, text: str) -> Axes:
    """Record ``text`` as (part of) what ``ax`` shows (calls add up); return ``ax``."""
    _descriptions.setdefault(ax, []).append(text)
    install_display_hook()
    return ax


def axes_description(ax: Axes) -> str:
    """What ``ax`` shows: its records, else its title, axis labels and legend."""
    if ax in _descriptions:
        return "; ".join(_descriptions[ax])
    parts = [ax.get_title()] if ax.get_title() else []
    xlabel, ylabel = ax.get_xlabel(), ax.get_ylabel()
    if ylabel and xlabel:
        parts.append(f"{ylabel} against {xlabel}")
    elif ylabel or xlabel:
        parts.append(f"y axis: {ylabel}" if ylabel else f"x axis: {xlabel}")
    legend = ax.get_legend()
    if legend is not None:
        parts.append("legend: " + ", ".join(t.get_text() for t in legend.get_texts()))
    return ", ".join(parts) or "an unlabelled plot"


def figure_description(fig: Figure) -> str:
    """The alt text of ``fig``: its title and what each Axes (not colorbar) shows."""
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    texts = [axes_description(ax) for ax in panels]
    title = fig.get_suptitle()
    head = f"{title}. " if title else ""
    if len(texts) == 1:
        text = f"{head}{texts[0]}".rstrip(".") + "."
    else:
        listed = " ".join(f"({i}) {text}." for i, text in enumerate(texts, 1))
        text = f"{head}Figure of {len(texts)} panels: {listed}"
    return " ".join(text.split())  # labels may hold line breaks


def img_tag(
    image: bytes, alt: str, mime: str = "image/png", **attributes: object
) -> str:
    """An ``<img>`` of ``image`` (bytes), with ``alt`` and any other attributes."""
    data = base64.b64encode(image).decode("ascii")
    extra = "".join(f' {k}="{html.escape(str(v))}"' for k, v in attributes.items())
    return f'<img src="data:{mime};base64,{data}" alt="{html.escape(alt)}"{extra}>'


def figure_bundle(fig: Figure) -> tuple[dict, dict] | None:
    """The display data of ``fig``, ``({mime: data}, {mime: metadata})``, rendered
    once as IPython's inline backend would; None for an empty figure."""
    shell = get_ipython()
    try:
        render = shell.display_formatter.formatters["image/png"].lookup(fig)
    except (AttributeError, KeyError):  # no shell, or no PNG formatter set
        render = None
    if render is None:
        out = print_figure(fig, "png", bbox_inches="tight", base64=True)
    else:
        out = render(fig)
    data, size = out if isinstance(out, tuple) else (out, {})
    if not data:
        return None
    alt = figure_description(fig)
    png = base64.b64decode(data) if isinstance(data, str) else data
    encoded = base64.b64encode(png).decode("ascii")
    return (
        {
            "image/png": encoded,
            "text/html": img_tag(png, alt, **size),
            "text/plain": f"<Figure: {alt}>",
        },
        {"image/png": {"alt": alt, **size}},
    )


def _show(fig: Figure) -> None:
    bundle = figure_bundle(fig)
    if bundle is not None:
        publish_display_data(data=bundle[0], metadata=bundle[1])


def install_display_hook() -> bool:
    """Show every Matplotlib figure with its description as alt text (in IPython,
    without ipympl); return whether the hook is in place."""
    shell = get_ipython()
    if shell is None or not hasattr(shell, "display_formatter"):
        return False
    backend = matplotlib.get_backend().lower()
    if "ipympl" in backend or backend in ("nbagg", "widget"):
        return False
    shell.display_formatter.ipython_display_formatter.for_type(Figure, _show)
    return True


install_display_hook()  # see the module's docstring
