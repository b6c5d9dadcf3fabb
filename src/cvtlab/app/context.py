"""What every page of one app shares: the first setup, the job runner, the uploaded logs and
the logbook database. The browser-side stores have fixed ids (:data:`SETUP_STORE`, ...)."""

from __future__ import annotations

import dataclasses

from cvtlab.app.jobs import JobRunner
from cvtlab.app.state import UploadStore

#: Browser stores present on every page: the setup (TOML), the loaded logs (tokens), the last
#: time-domain job.
SETUP_STORE, LOGS_STORE, RUN_STORE = "setup-store", "logs-store", "time-job"


@dataclasses.dataclass
class AppContext:
    """The server side of one app.

    Attributes
    ----------
    initial : dict
        The stored form (:func:`cvtlab.app.state.stored`) of the setup the app opens with.
    jobs : JobRunner
    uploads : UploadStore
    db : str or None
        The logbook (a path or URL; None: the default file).
    """

    initial: dict
    jobs: JobRunner = dataclasses.field(default_factory=JobRunner)
    uploads: UploadStore = dataclasses.field(default_factory=UploadStore)
    db: str | None = None


__all__ = ["AppContext", "LOGS_STORE", "RUN_STORE", "SETUP_STORE"]
