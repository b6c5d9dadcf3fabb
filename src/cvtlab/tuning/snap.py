"""From continuous knob values to parts that exist.

Each knob gets a list of real values (:func:`part_grid`):

* with a parts catalogue family (``--parts gx9``): the family's springs (rate), helices
  (single angle) and secondary springs (torsion rate) from :mod:`cvtlab.parts.catalogue`,
  each value with its part id;
* otherwise the knob's grid anchored at the setup's own value (so "no change" is on it):
  0.5 g of flyweight (grams a weight can lose or gain), whole degrees of helix, preload holes
  (:data:`cvtlab.tuning.knobs.TORSION_HOLE`; on a setup that gives its hole, whole holes,
  and a twist range snaps to the twists of the setup's own holes), 0.03 in shims, 5 lbf/in
  of spring rate;
* an axis written with a step (``--vary "secondary.helix_angle=30..42 deg step 2"``): that
  grid.

:func:`snap` then takes each continuous tune to the neighbouring parts: the *coarse* knobs
(parts bought: springs, helices, holes) to the value below and above, the *fine* ones
(grams, shims) re-solved on the model with the coarse ones held, then rounded the same way.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from cvtlab.errors import SetupError
from cvtlab.tuning.knobs import KNOBS, TWIST_KEY, hole_twist, uses_hole, value_of

#: knobs a tuner adjusts in small steps at the bench (re-solved after the coarse snap)
FINE = ("primary.flyweight_mass", "primary.spring_installed_length",
        "primary.spring_free_length")
#: catalogue kind and value name of the knobs a catalogue can supply
CATALOGUE_KNOBS = {"primary.spring_rate": ("primary_spring", "spring_rate"),
                   "secondary.helix_angle": ("helix", "helix_angle"),
                   "secondary.torsion_rate": ("secondary_spring", "torsion_rate"),
                   "secondary.spring_rate": ("secondary_spring", "spring_rate")}


@dataclass(frozen=True)
class Grid:
    """The real values of one axis (SI, ascending) and what each one is."""

    key: str
    values: np.ndarray
    labels: tuple
    source: str

    def neighbours(self, value: float) -> list[int]:
        """Indices of the grid values just below and above ``value`` (one if on it)."""
        i = int(np.searchsorted(self.values, value))
        found = {min(max(i - 1, 0), len(self.values) - 1), min(i, len(self.values) - 1)}
        return sorted(found)

    def label(self, value: float) -> str:
        i = int(np.argmin(np.abs(self.values - value)))
        return self.labels[i]


def catalogue_parts(spec, parts_file=None):
    """The catalogue for ``--parts``: a bundled family name (``gx9``) or a catalogue file
    (CSV/TOML), with the file's parts as the steps. Returns (catalogue, family or None)."""
    from pathlib import Path

    from cvtlab.parts.catalogue import catalogue

    if spec is None:
        return None, None
    path = Path(str(spec))
    if path.suffix.lower() in (".csv", ".toml"):
        if not path.is_file():
            raise SetupError("catalogue file not found", file="command line", key="--parts",
                             value=str(spec))
        return catalogue(path), str(path)
    return catalogue(parts_file), str(spec)


def _catalogue_grid(axis, parts, family):
    from pathlib import Path

    kind, name = CATALOGUE_KNOBS[axis.key]
    if Path(family).suffix.lower() in (".csv", ".toml"):
        from cvtlab.parts.catalogue import load_catalogue_file

        members = [p for p in load_catalogue_file(family) if p.kind == kind]
    else:
        try:
            members = parts.steps(kind, family)
        except SetupError:
            return None  # the family has no parts of this kind
    found = sorted({(p.values[name], p.part_id) for p in members if name in p.values
                    and axis.low - 1e-12 <= p.values[name] <= axis.high + 1e-12})
    if not found:
        return None
    return Grid(axis.key, np.array([v for v, _ in found]),
                tuple(f"{pid} ({axis.text(v, 4)})" for v, pid in found),
                f"catalogue {family}")


def part_grid(axis, setup, parts=None, family=None) -> Grid | None:
    """The real values of ``axis`` (None: a continuous axis with no grid)."""
    if axis.values is not None or axis.step is not None:
        values = axis.grid()
        return Grid(axis.key, values, tuple(axis.text(v, 5) for v in values),
                    "the --vary grid")
    if parts is not None and axis.key in CATALOGUE_KNOBS:
        grid = _catalogue_grid(axis, parts, family)
        if grid is not None:
            return grid
    knob = KNOBS.get(axis.key)
    if knob is None:
        return None
    step = abs(knob.grid_step)
    anchor = value_of(setup, axis.key)
    if axis.key == TWIST_KEY and uses_hole(setup):
        return _hole_grid(axis, setup)
    low = anchor - step * np.floor((anchor - axis.low) / step + 1e-9)
    values = np.arange(low, axis.high + 1e-9 * step, step)
    values = values[(values >= axis.low - 1e-12) & (values <= axis.high + 1e-12)]
    source = f"{axis.text(step, 3)} steps from the setup's {axis.text(anchor, 5)}"
    return Grid(axis.key, values, tuple(axis.text(v, 5) for v in values), source)


def _hole_grid(axis, setup) -> Grid | None:
    """A twist axis on a hole setup: the twists of the setup's own holes in the range."""
    holes = np.arange(0.0, 51.0)  # the field's range
    twists = hole_twist(setup, holes)
    inside = (twists >= axis.low - 1e-12) & (twists <= axis.high + 1e-12)
    if not inside.any():
        return None
    return Grid(axis.key, twists[inside], tuple(f"hole {h:.0f} ({axis.text(t, 4)})" for h, t
                                                in zip(holes[inside], twists[inside],
                                                       strict=True)),
                f"the setup's holes ({axis.text(setup.secondary.torsion_hole_pitch, 4)} "
                "a hole)")


def snap(solution, evaluate, targets, axes, grids, *, keep: int = 6):
    """Snapped tunes near each continuous one: SI values (rows x axes), unique, at most
    ``keep`` per continuous tune (the best by residual norm).

    Parameters
    ----------
    solution : Solution
        From :func:`cvtlab.tuning.inverse.solve`.
    evaluate, targets, axes
        As for the solve.
    grids : list of Grid or None
        One per axis (None: left continuous).
    """
    from cvtlab.tuning.inverse import refine, residual_matrix

    n = len(axes)
    fine = np.array([a.key in FINE and g is not None and g.source != "the --vary grid"
                     for a, g in zip(axes, grids, strict=True)])
    coarse = np.array([g is not None for g in grids]) & ~fine
    starts = _neighbour_combinations(solution.values, grids, coarse)
    if fine.any():
        refined = refine(evaluate, targets, axes, starts, ~fine & np.ones(n, bool))
        starts = refined.values
    rows = _neighbour_combinations(starts, grids, fine)
    R = residual_matrix(targets, evaluate(rows))
    order = np.argsort(np.linalg.norm(R, axis=1), kind="stable")
    return rows[order[:max(keep * len(solution.values), keep)]]


def _neighbour_combinations(rows, grids, snap) -> np.ndarray:
    """Every row with each axis where ``snap`` is set moved to each of its grid neighbours
    (all combinations), the others kept; the distinct rows."""
    found = []
    for row in rows:
        options = [g.neighbours(v) if (g is not None and s) else [None] for v, g, s
                   in zip(row, grids, snap, strict=True)]
        for combo in itertools.product(*options):
            snapped = np.array(row, dtype=float)
            for j, index in enumerate(combo):
                if index is not None:
                    snapped[j] = grids[j].values[index]
            found.append(snapped)
    return np.unique(np.array(found), axis=0)

