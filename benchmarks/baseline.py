"""The solver code path of an earlier revision, to time against in the same process.

:func:`baseline_solvers` reads the root finder, the helix law, the CVT model and the two
quasi-static solvers as they were at ``revision`` (``git show``), points their imports at
each other, imports them from a temporary folder beside the installed cvtlab and returns
the old shift curve and batch on the *same* model tables and engine table as today's
(the engine torque by :func:`numpy.interp`, as that revision's ``EngineModel.torque``).
:func:`baseline_source` unpacks that revision's whole ``src`` (``git archive``) for a
whole-process run (``PYTHONPATH``). Both need the repository's history; they return None
without it.
"""

from __future__ import annotations

import dataclasses
import importlib
import io
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

import numpy as np

#: The revision before the solver speed work (main at 76e02d8)
BASELINE_REVISION = "76e02d8"
REPOSITORY = Path(__file__).resolve().parent.parent
MODULES = {
    "baseline_roots": "src/cvtlab/solvers/roots.py",
    "baseline_helix": "src/cvtlab/parts/helix.py",
    "baseline_cvt": "src/cvtlab/physics/cvt.py",
    "baseline_shift_batch": "src/cvtlab/solvers/shift_batch.py",
    "baseline_shift_curve": "src/cvtlab/solvers/shift_curve.py",
}
IMPORTS = {
    "cvtlab.solvers.roots": "baseline_roots",
    "cvtlab.parts.helix": "baseline_helix",
    "cvtlab.physics.cvt": "baseline_cvt",
    "cvtlab.solvers.shift_batch": "baseline_shift_batch",
}


def _git(*args) -> bytes | None:
    try:
        return subprocess.run(["git", *args], cwd=REPOSITORY, capture_output=True,
                              check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None


@dataclasses.dataclass
class Baseline:
    """The old solvers bound to one built setup: ``curve()`` and ``batch(nodes, **tunes)``
    run them on the setup's tables; ``revision`` says which code they are."""

    revision: str
    curve: object
    batch: object


def baseline_solvers(built, revision: str = BASELINE_REVISION) -> Baseline | None:
    """The old shift curve and batch for a :class:`cvtlab.model.Model` (None without git)."""
    folder = Path(tempfile.mkdtemp(prefix="cvtlab-baseline-"))
    for name, path in MODULES.items():
        source = _git("show", f"{revision}:{path}")
        if source is None:
            return None
        text = source.decode("utf-8")
        for new, old in IMPORTS.items():
            text = text.replace(f"from {new} import", f"from {old} import")
        (folder / f"{name}.py").write_text(text, encoding="utf-8")
    sys.path.insert(0, str(folder))
    try:
        modules = {name: importlib.import_module(name) for name in MODULES}
    finally:
        sys.path.remove(str(folder))
    cvt = built.cvt
    model = modules["baseline_cvt"].CvtModel(**{f.name: getattr(cvt, f.name)
                                                for f in dataclasses.fields(cvt) if f.init})
    engine = built.engine

    def torque(omega, throttle=1.0):
        return throttle * np.interp(omega, engine.speeds, engine.torques, right=0.0)

    drive = dataclasses.replace(built.drive(), engine_torque=torque)
    curve_module, batch_module = modules["baseline_shift_curve"], modules["baseline_shift_batch"]
    return Baseline(
        revision=revision,
        curve=lambda: curve_module.solve_shift_curve(model, drive),
        batch=lambda nodes, **tunes: batch_module.shift_metrics_batch(model, drive,
                                                                      nodes=nodes, **tunes))


def baseline_source(revision: str = BASELINE_REVISION) -> Path | None:
    """That revision's ``src`` folder unpacked in a temporary folder (None without git)."""
    archive = _git("archive", "--format=tar", revision, "src")
    if archive is None:
        return None
    folder = Path(tempfile.mkdtemp(prefix="cvtlab-baseline-src-"))
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(folder, filter="data")
    return folder / "src"
