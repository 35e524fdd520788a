"""matplotlib is optional (the ``plot`` extra): import it only when a chart is drawn."""

from typing import Any

MISSING = "spinax.plot needs matplotlib, the optional 'plot' extra: pip install 'spinax[plot]'"


def pyplot() -> Any:
    """``matplotlib.pyplot``, or an ``ImportError`` that says how to install it."""
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        raise ImportError(MISSING) from None
    return plt


def axes(ax: Any = None, *, projection: str | None = None, figsize=(6.0, 4.0)) -> Any:
    """``ax`` itself, or the axes of a new figure (3D with ``projection="3d"``)."""
    if ax is not None:
        return ax
    figure = pyplot().figure(figsize=figsize)
    return figure.add_subplot(projection=projection)
