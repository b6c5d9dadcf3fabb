"""Runs that take a while, off the request thread: progress step by step, and a cancel.

A :class:`Job` is a list of named steps (each a call of the public API: a simulation, a
shift curve, a model run per log), run in order on a background thread of the app's own
process. The page polls :meth:`JobRunner.status` and shows the progress; Cancel sets a flag
that the job checks between steps, so it stops at the next step boundary (a solver call
already running finishes, its result is thrown away). A job started with ``progress=True``
hands each step its :meth:`Job.progress` as a second argument: the ``progress`` callable of
``cvtlab.tune``, ``cvtlab.sweep`` and ``cvtlab.sensitivity`` (:mod:`cvtlab.tuning.progress`),
so the page shows the progress inside the step, and Cancel raises :class:`Cancelled` from
it: the tuning stops at its next piece of work (a full run, a verified tune, a chunk) and
the job is cancelled. Nothing is pickled or spawned: the
app is a local tool, and a thread keeps the results (plain Python objects) where the
callbacks can read them. At most :data:`JOBS_KEPT` finished jobs are kept.

>>> runner = JobRunner()
>>> job = runner.start("sum", [("one", lambda done: 1), ("two", lambda done: done["one"] + 1)])
>>> job.wait(5.0)
True
>>> runner.status(job.id)["state"], job.results["two"]
('done', 2)
"""

from __future__ import annotations

import collections
import threading
import traceback
import uuid
from collections.abc import Callable

from cvtlab.errors import CvtError

JOBS_KEPT = 16
RUNNING, DONE, FAILED, CANCELLED = "running", "done", "failed", "cancelled"


class Cancelled(Exception):  # noqa: N818 (a request of the user's, not an error)
    """Raised by :meth:`Job.progress` once the job is cancelled: stops the step's work."""


class Job:
    """A run of named steps; ``results`` maps each finished step's name to its value."""

    def __init__(self, label: str, steps: list[tuple[str, Callable[[dict], object]]],
                 progress: bool = False):
        self.id = uuid.uuid4().hex
        self.label = label
        self.steps = list(steps)
        self.results: dict[str, object] = {}
        self.state = RUNNING
        self.step = ""
        self.message = ""
        self.inner: tuple = ()  #: (done, total, description) reported inside the step
        self._progress = progress
        self._cancel = threading.Event()
        self._finished = threading.Event()

    @property
    def total(self) -> int:
        return len(self.steps)

    @property
    def done(self) -> int:
        return len(self.results)

    def cancel(self) -> None:
        """Ask the job to stop at the next step boundary."""
        self._cancel.set()

    def progress(self, done, total, description: str = "") -> None:
        """Progress inside the running step (the tuning's ``progress`` callable); raises
        :class:`Cancelled` once the job is cancelled, which stops the step's work."""
        self.inner = (done, total, description)
        if self._cancel.is_set():
            raise Cancelled(f"cancelled during {self.step} ({done} of {total})")

    def wait(self, timeout: float | None = None) -> bool:
        """Wait until the job has finished; False on timeout."""
        return self._finished.wait(timeout)

    def run(self) -> None:
        """Run the steps in order (the thread's target)."""
        try:
            for name, function in self.steps:
                if self._cancel.is_set():
                    self.state, self.message = CANCELLED, f"cancelled before {name}"
                    return
                self.step, self.inner = name, ()
                value = (function(self.results, self.progress) if self._progress
                         else function(self.results))
                if self._cancel.is_set():
                    self.state, self.message = CANCELLED, f"cancelled during {name}"
                    return
                self.results[name] = value
            self.state, self.step, self.message = DONE, "", "done"
        except Cancelled as exc:
            self.state, self.message = CANCELLED, str(exc)
        except CvtError as exc:
            self.state, self.message = FAILED, str(exc)
        except Exception as exc:  # a bug: tell the page, keep the traceback in the server log
            traceback.print_exc()
            self.state = FAILED
            self.message = f"internal error in {self.step}: {type(exc).__name__}: {exc}"
        finally:
            self._finished.set()

    def status(self) -> dict:
        """``state``, ``done``/``total`` steps, the running ``step``, a ``message`` and
        ``inner``: the ``(done, total, description)`` the step last reported (empty when it
        reports none)."""
        return {"id": self.id, "label": self.label, "state": self.state, "done": self.done,
                "total": self.total, "step": self.step, "message": self.message,
                "inner": self.inner}


class JobRunner:
    """Starts jobs on daemon threads and keeps the last :data:`JOBS_KEPT`; thread-safe."""

    def __init__(self, kept: int = JOBS_KEPT):
        self._jobs: collections.OrderedDict[str, Job] = collections.OrderedDict()
        self._kept = kept
        self._lock = threading.Lock()

    def start(self, label: str, steps, *, progress: bool = False) -> Job:
        """Start a job of ``steps`` (``(name, function(results) -> value)`` pairs; with
        ``progress``, ``function(results, progress) -> value``: :meth:`Job.progress`)."""
        job = Job(label, steps, progress)
        with self._lock:
            self._jobs[job.id] = job
            finished = [key for key, old in self._jobs.items() if old.state != RUNNING]
            while len(self._jobs) > self._kept and finished:
                self._jobs.pop(finished.pop(0))
        threading.Thread(target=job.run, name=f"cvtlab-job-{label}", daemon=True).start()
        return job

    def get(self, job_id: str | None) -> Job | None:
        with self._lock:
            return self._jobs.get(job_id) if job_id else None

    def status(self, job_id: str | None) -> dict | None:
        job = self.get(job_id)
        return job.status() if job is not None else None

    def cancel(self, job_id: str | None) -> bool:
        """Ask a job to stop; False when there is no such job."""
        job = self.get(job_id)
        if job is None:
            return False
        job.cancel()
        return True


__all__ = ["CANCELLED", "DONE", "FAILED", "JOBS_KEPT", "Cancelled", "Job", "JobRunner",
           "RUNNING"]
