"""What changed between two entries: the setup field by field, the conditions, the results.

Pure functions on :class:`~cvtlab.logbook.records.Entry` records; no database here.

* **Setup**: both stored TOML texts parsed with :mod:`tomllib` and flattened to dotted keys
  (``secondary.helix_angle``, ``engine.torque_curve[3].torque``); values are shown as the
  setup file writes them, with their units, shortened to 6 significant digits, and the
  change in the same unit where both sides are quantities in one unit.
* **Conditions**: each noted field as shown to the tuner.
* **Results**: runs are paired by name (the same logger file or scenario), the rest of the
  same kind in the order they were added; each pair gets the deltas of its launch metrics.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib

#: The metrics a table shows (all numeric metrics are in the JSON).
KEY_METRICS = ("launch_speed_rpm", "held_shift_speed_rpm", "move_time_s",
               "time_to_100_wheel_rpm_s", "time_to_200_wheel_rpm_s", "time_to_300_wheel_rpm_s",
               "time_to_400_wheel_rpm_s", "lowest_ratio", "max_engine_speed_rpm")
#: Keys of ``run_metrics`` that echo its settings, not a result of the run.
SETTING_KEYS = ("reduction", "move_threshold_rpm", "ratio_floor_rpm", "smooth_s")
_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


@dataclasses.dataclass(frozen=True)
class Change:
    """One changed value: ``old -> new`` as text, and the change where it is a number."""

    key: str
    old: str | None
    new: str | None
    delta: str | None = None

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class MetricDelta:
    """A launch metric of two paired runs (None: not reached or not measured)."""

    metric: str
    old: float | None
    new: float | None

    @property
    def delta(self) -> float | None:
        if self.old is None or self.new is None:
            return None
        return self.new - self.old

    def to_dict(self) -> dict:
        return {"metric": self.metric, "old": self.old, "new": self.new, "delta": self.delta}


@dataclasses.dataclass(frozen=True)
class RunComparison:
    """Two runs paired for comparison, and how they were paired."""

    kind: str
    old_name: str
    new_name: str
    paired_by: str
    metrics: tuple[MetricDelta, ...]

    def to_dict(self) -> dict:
        return {"kind": self.kind, "old": self.old_name, "new": self.new_name,
                "paired_by": self.paired_by, "metrics": [m.to_dict() for m in self.metrics]}


@dataclasses.dataclass(frozen=True)
class EntryDiff:
    """Everything that differs from entry ``old_id`` to entry ``new_id``."""

    old_id: int
    new_id: int
    same_setup: bool
    setup_changes: tuple[Change, ...]
    condition_changes: tuple[Change, ...]
    runs: tuple[RunComparison, ...]
    unpaired_runs: tuple[str, ...]

    def to_dict(self) -> dict:
        return {"old": self.old_id, "new": self.new_id, "same_setup": self.same_setup,
                "setup_changes": [c.to_dict() for c in self.setup_changes],
                "condition_changes": [c.to_dict() for c in self.condition_changes],
                "runs": [r.to_dict() for r in self.runs],
                "unpaired_runs": list(self.unpaired_runs)}


def flatten(value, prefix: str = "") -> dict[str, object]:
    """A parsed TOML document as ``{dotted.key: scalar}``.

    Examples
    --------
    >>> flatten({"a": {"b": 1, "c": [{"d": "2 mm"}], "e": {"value": "3 s", "source": "x"}}})
    {'a.b': 1, 'a.c[0].d': '2 mm', 'a.e': '3 s'}
    """
    if isinstance(value, dict) and "value" in value and \
            set(value) <= {"value", "source", "estimated", "note"}:
        return {prefix: value["value"]}  # a field with its provenance: the value is what counts
    if isinstance(value, dict):
        out = {}
        for key, item in value.items():
            out.update(flatten(item, f"{prefix}.{key}" if prefix else str(key)))
        return out
    if isinstance(value, list) and any(isinstance(item, dict | list) for item in value):
        out = {}
        for index, item in enumerate(value):
            out.update(flatten(item, f"{prefix}[{index}]"))
        return out
    return {prefix: value}


def _split_quantity(value) -> tuple[float, str] | None:
    if isinstance(value, bool):
        return None
    if isinstance(value, int | float):
        return float(value), ""
    match = _QUANTITY.match(value) if isinstance(value, str) else None
    return (float(match.group(1)), match.group(2)) if match else None


def _number(value: float) -> str:
    return f"{value:.6g}"


def show_value(value) -> str | None:
    """A setup value as text: quantities to 6 significant digits with their unit.

    Examples
    --------
    >>> show_value("25.0826320441309 N*m"), show_value(True), show_value(None)
    ('25.0826 N*m', 'true', None)
    """
    if value is None:
        return None
    if isinstance(value, bool):
        return "true" if value else "false"
    parts = _split_quantity(value)
    if parts is not None:
        number, unit = parts
        return f"{_number(number)} {unit}".strip()
    return str(value)


def _delta(old, new) -> str | None:
    a, b = _split_quantity(old), _split_quantity(new)
    if a is None or b is None or a[1] != b[1]:
        return None
    change = b[0] - a[0]
    return f"{'+' if change >= 0 else ''}{_number(change)} {a[1]}".strip()


def setup_changes(old_toml: str, new_toml: str) -> list[Change]:
    """The changed fields between two setup TOML texts, in file order.

    Examples
    --------
    >>> setup_changes('[secondary]\\nhelix_angle = "38 deg"',
    ...               '[secondary]\\nhelix_angle = "34 deg"')
    [Change(key='secondary.helix_angle', old='38 deg', new='34 deg', delta='-4 deg')]
    """
    old, new = flatten(tomllib.loads(old_toml)), flatten(tomllib.loads(new_toml))
    keys = list(old) + [key for key in new if key not in old]
    return [Change(key, show_value(old.get(key)), show_value(new.get(key)),
                   _delta(old.get(key), new.get(key)))
            for key in keys if old.get(key) != new.get(key)]


def condition_changes(old, new) -> list[Change]:
    """The noted conditions that differ, as shown to the tuner (SI deltas in the unit)."""
    shown_old, shown_new = old.display(), new.display()
    changes = []
    stored = {"altitude": (old.altitude_m, new.altitude_m, "m"),
              "air_temperature": (old.air_temperature_k, new.air_temperature_k, "K")}
    for key in ("place", "altitude", "air_temperature", "surface", "snow", "driver", "notes"):
        a, b = shown_old.get(key), shown_new.get(key)
        if a == b:
            continue
        before, after, unit = stored.get(key, (None, None, ""))
        delta = (f"{'+' if after >= before else ''}{after - before:.1f} {unit}"
                 if before is not None and after is not None else None)
        changes.append(Change(key, a, b, delta))
    return changes


def _numeric(value) -> float | None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    return float(value) if math.isfinite(value) else None


def metric_deltas(old: dict, new: dict, keys=None) -> list[MetricDelta]:
    """Numeric metrics present in either run (``keys``: only those, in that order).

    Examples
    --------
    >>> [m.to_dict() for m in metric_deltas({"held_shift_speed_rpm": 2970.0, "smooth_s": 0.1},
    ...                                     {"held_shift_speed_rpm": 3150.0, "smooth_s": 0.1})]
    [{'metric': 'held_shift_speed_rpm', 'old': 2970.0, 'new': 3150.0, 'delta': 180.0}]
    """
    names = list(keys) if keys is not None else [
        key for key in dict.fromkeys([*old, *new]) if key not in SETTING_KEYS and (
            _numeric(old.get(key)) is not None or _numeric(new.get(key)) is not None)]
    return [MetricDelta(key, _numeric(old.get(key)), _numeric(new.get(key))) for key in names
            if key in old or key in new]


def pair_runs(old_runs, new_runs) -> tuple[list[tuple[object, object, str]], list, list]:
    """``([(old_run, new_run, paired_by)], unpaired_old, unpaired_new)`` (module docstring)."""
    pairs, rest_old, rest_new = [], list(old_runs), list(new_runs)
    for run in list(rest_old):
        match = next((other for other in rest_new
                      if other.name == run.name and other.kind == run.kind), None)
        if match is not None:
            pairs.append((run, match, "name"))
            rest_old.remove(run)
            rest_new.remove(match)
    for kind in ("log", "simulation"):
        olds = [run for run in rest_old if run.kind == kind]
        news = [run for run in rest_new if run.kind == kind]
        for a, b in zip(olds, news, strict=False):
            pairs.append((a, b, "order"))
            rest_old.remove(a)
            rest_new.remove(b)
    return pairs, rest_old, rest_new


def diff_entries(old, new) -> EntryDiff:
    """The :class:`EntryDiff` of two :class:`~cvtlab.logbook.records.Entry` records."""
    pairs, only_old, only_new = pair_runs(old.runs, new.runs)
    comparisons = tuple(
        RunComparison(a.kind, a.name, b.name, paired_by, tuple(metric_deltas(a.metrics,
                                                                             b.metrics)))
        for a, b, paired_by in pairs)
    unpaired = [f"{run.name} (entry {old.id} only)" for run in only_old]
    unpaired += [f"{run.name} (entry {new.id} only)" for run in only_new]
    return EntryDiff(old_id=old.id, new_id=new.id, same_setup=old.setup.hash == new.setup.hash,
                     setup_changes=tuple(setup_changes(old.setup.toml, new.setup.toml)),
                     condition_changes=tuple(condition_changes(old.conditions, new.conditions)),
                     runs=comparisons, unpaired_runs=tuple(unpaired))


__all__ = ["Change", "EntryDiff", "KEY_METRICS", "MetricDelta", "RunComparison",
           "condition_changes", "diff_entries", "flatten", "metric_deltas", "pair_runs",
           "setup_changes", "show_value"]
