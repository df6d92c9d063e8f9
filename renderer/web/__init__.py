"""The viewer in a browser, rendered on the server: for machines without a display.

:mod:`.view` is one remote view (a :class:`~renderer.viewer.session.ViewSession`
and its renderer: events in, frames out), shared by :mod:`.server` (``renderer
serve``: an aiohttp server, its page in ``static/``) and :mod:`.widget`
(:class:`renderer.Widget`, a jupyter_rfb widget for notebooks). The server needs
``pip install 'cse167-renderer[web]'``, the widget ``[notebook]``.
"""

from __future__ import annotations

import importlib

from ..errors import MissingExtraError

__all__ = ["require"]  # renderer.Widget and renderer.ViewServer load .widget and .server


def require(module: str, extra: str, what: str):
    """Import ``module``, or raise :class:`~renderer.errors.MissingExtraError`
    saying that ``what`` needs it and which extra installs it."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingExtraError(f"{what} needs {module}, which is not installed: "
                                f"pip install 'cse167-renderer[{extra}]'") from None

