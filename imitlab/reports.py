"""The reports of the experiments, one type each, read by the command line, the panels and the notebooks.

A report is a read-only mapping with a declared set of fields (``report["total_cost"]`` or
``report.total_cost``); :meth:`Report.to_json` is what ``--json`` prints (the fields that hold Python
objects, such as the ImitationResults, left out; numpy numbers made plain).  The fields of each are
listed in its docstring and, for the command line's JSON, in docs/developer.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import ClassVar

import numpy as np

__all__ = ["Report", "Table2Report", "ExperimentReport", "OrderEvaluation", "OrdersReport", "Table3Report",
           "RecomputeReport", "CrossPersonReport"]


def plain(v):
    """``v`` with numpy numbers, arrays and tuples made JSON's numbers and lists (dict keys kept)."""
    if isinstance(v, Report):
        return v.to_json()
    if isinstance(v, Mapping):
        return {k: plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return plain(v.tolist())
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating):
        return float(v)
    return v


class Report(Mapping):
    """A report: its fields (``FIELDS`` always, ``OPTIONAL`` in some runs), read-only.

    ``OBJECTS`` are fields that hold Python objects (results, decisions, precomputed pieces) and are
    left out of :meth:`to_json`."""

    FIELDS: ClassVar[tuple] = ()
    OPTIONAL: ClassVar[tuple] = ()
    OBJECTS: ClassVar[tuple] = ()

    def __init__(self, values: Mapping | None = None, **more):
        values = {**(values or {}), **more}
        missing = [k for k in self.FIELDS if k not in values]
        unknown = [k for k in values if k not in self.FIELDS and k not in self.OPTIONAL]
        if missing or unknown:
            raise TypeError(f"{type(self).__name__}: missing fields {missing}, unknown fields {unknown}")
        object.__setattr__(self, "_values", values)

    def __getitem__(self, key):
        return self._values[key]

    def __iter__(self):
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __getattr__(self, name):
        values = object.__getattribute__(self, "_values")
        if name in values:
            return values[name]
        if name in type(self).OPTIONAL:
            return None
        raise AttributeError(f"{type(self).__name__} has no field {name!r}")

    def __setattr__(self, name, value):
        raise AttributeError(f"a {type(self).__name__} is read-only: use .replace({name}=...)")

    def replace(self, **changes) -> Report:
        """A copy with some fields changed or added."""
        return type(self)({**self._values, **changes})

    def to_json(self) -> dict:
        """The report as JSON: every field but the :data:`OBJECTS`, with plain numbers."""
        return {k: plain(v) for k, v in self._values.items() if k not in self.OBJECTS}

    def __repr__(self) -> str:
        shown = ", ".join(f"{k}={_short(v)}" for k, v in self._values.items() if k not in self.OBJECTS)
        return f"{type(self).__name__}({shown})"


def _short(v) -> str:
    if isinstance(v, (int, str, bool)) or v is None:
        return repr(v)
    if isinstance(v, float):
        return f"{v:.4g}" if math.isfinite(v) else repr(v)
    return f"<{type(v).__name__}>"


class Table2Report(Report):
    """Table II and Fig. 7 for one learning order (:func:`imitlab.experiments.table2`).

    ``order``, ``params`` (the configuration), ``joints``, ``table`` (motion → 17 notations),
    ``decisions`` (motion → 17 Decisions; an object), ``learning_cost`` (motion → int), ``total_cost``,
    ``errors_deg`` (motion → joint → eq. 16), ``learned_errors_deg`` (the same, had every joint been
    learned), ``driving`` (motion → joints), ``fig7`` (rows of {motion, joint, joint_number, modified,
    decision, error_deg, learned_error_deg}), ``summed_error``, ``paper_table``, ``paper_agreement``,
    ``seconds``, ``results`` (the ImitationResults; an object) and, with the physics step of verified
    reuse, ``verification`` (motion → {stands, rounds, relearned, tilt_deg})."""

    FIELDS = ("order", "params", "joints", "decisions", "table", "learning_cost", "total_cost", "errors_deg",
              "learned_errors_deg", "driving", "fig7", "summed_error", "paper_table", "paper_agreement", "seconds",
              "results")
    OPTIONAL = ("verification",)
    OBJECTS = ("decisions", "results")


class ExperimentReport(Report):
    """``python -m imitlab experiment`` (:func:`imitlab.experiments.experiment`): Table II's JSON fields
    (``order``, ``params``, ``joints``, ``table``, ``learning_cost``, ``total_cost``, ``errors_deg``,
    ``driving``, ``paper_table``, ``paper_agreement``), the physics column (``upright``, and with physics
    ``tracking_error_deg``), with the check ``unverified_cost``, ``extra_cost`` and
    ``max_modified_error_deg`` (and ``verification`` with the physics step), ``seconds``, and
    ``table2`` (the :class:`Table2Report`; an object)."""

    FIELDS = ("order", "params", "joints", "table", "learning_cost", "total_cost", "errors_deg", "driving",
              "paper_table", "paper_agreement", "upright", "seconds", "table2")
    OPTIONAL = ("tracking_error_deg", "unverified_cost", "extra_cost", "max_modified_error_deg", "verification")
    OBJECTS = ("table2",)


class OrderEvaluation(Report):
    """One order judged from the precomputed pieces at a threshold (:func:`imitlab.experiments.decisions_at`):
    ``decisions`` (motion → 17 Decisions; an object), ``table``, ``learning_cost``, ``total_cost``,
    ``errors_deg`` (motion → 17 floats, NaN where a modification was not precomputed), ``scores``
    (motion → 17 best familiarities, NaN where a joint knew nothing) and, for the paper's order,
    ``paper_table`` and ``paper_agreement``."""

    FIELDS = ("decisions", "table", "learning_cost", "total_cost", "errors_deg", "scores")
    OPTIONAL = ("paper_table", "paper_agreement")
    OBJECTS = ("decisions",)


class OrdersReport(Report):
    """Every order of some motions (:func:`imitlab.experiments.all_orders`): ``motions``, ``orders``
    ({order, cost, error}), ``pareto``, ``best_cost``, ``top``, ``rules``, ``seconds`` (the search) and
    ``seconds_pieces``."""

    FIELDS = ("motions", "orders", "pareto", "best_cost", "top", "rules", "seconds", "seconds_pieces")


class Table3Report(OrdersReport):
    """Table III (:func:`imitlab.experiments.table3`): the orders of A, B, D, G as :class:`OrdersReport`,
    with ``rows`` (the paper's patterns with our cost and error), ``rank_correlation`` and
    ``paper_rules``."""

    FIELDS = OrdersReport.FIELDS + ("rows", "rank_correlation", "paper_rules")


class RecomputeReport(Report):
    """What the live N, N_q and Th sliders show (:func:`imitlab.experiments.recompute`): ``pieces`` (an
    object), ``table2`` (:class:`OrderEvaluation` of the paper's order), ``table3``, ``orders``,
    ``cached`` and ``seconds`` ({pieces, table2, table3, orders, total})."""

    FIELDS = ("pieces", "table2", "table3", "orders", "cached", "seconds")
    OBJECTS = ("pieces",)


class CrossPersonReport(Report):
    """Reuse across people (:func:`imitlab.human.cross_person`): ``order``, ``joints``, ``params``,
    ``balance_step``, ``table``, ``errors_deg``, ``learning_cost``, ``total_cost``, ``scratch``,
    ``summed_error``, ``familiar``, ``aligned_distance_deg``, ``seconds``, ``results`` (an object); with
    physics ``upright_retargeted``, ``max_tilt_retargeted_deg``, ``upright_arms_only``,
    ``upright_instructed``, ``max_tilt_deg``, ``upright``, ``tracking_error_deg``, and with the balance step
    ``balance`` (docs/developer.md lists what it holds)."""

    FIELDS = ("order", "joints", "params", "balance_step", "table", "errors_deg", "learning_cost", "total_cost",
              "scratch", "summed_error", "familiar", "aligned_distance_deg", "seconds", "results")
    OPTIONAL = ("upright_retargeted", "max_tilt_retargeted_deg", "upright_arms_only", "upright_instructed",
                "max_tilt_deg", "upright", "tracking_error_deg", "balance")
    OBJECTS = ("results",)
