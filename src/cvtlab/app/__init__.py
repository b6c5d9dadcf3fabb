"""The tuner's web app (``cvtlab app``): setup, shift curve and force map with sliders,
launch / drag / hill in time with a playback, logs against the model, A/B comparison, the
logbook, and downloads of the setup, CSVs and the tune sheet.

Built on Dash (the ``app`` extra: ``pip install "cvtlab[app]"``), imported only here and in
the pages. The pages call the public API (:mod:`cvtlab.api`, :mod:`cvtlab.io`,
:mod:`cvtlab.logbook`, :mod:`cvtlab.report`) and hold no physics. Listens on 127.0.0.1
unless told otherwise. See docs/app.md.
"""

from __future__ import annotations


def create_app(setup=None, **options):
    """The Dash app (:func:`cvtlab.app.server.create_app`)."""
    from cvtlab.app.server import create_app as create

    return create(setup, **options)


__all__ = ["create_app"]
