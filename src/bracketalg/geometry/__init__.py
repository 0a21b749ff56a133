"""Geometric configurations and the prover.

The model (:mod:`~bracketalg.geometry.model`) and its readers
(:mod:`~bracketalg.geometry.formats`); constructive orders (:mod:`~bracketalg.geometry.planner`,
:mod:`~bracketalg.geometry.placement`, :mod:`~bracketalg.geometry.realize`); the reductor set
(:mod:`~bracketalg.geometry.reductor`); goals (:mod:`~bracketalg.geometry.goals`), one goal
checked on one order (:mod:`~bracketalg.geometry.checker`), components
(:mod:`~bracketalg.geometry.components`), signs (:mod:`~bracketalg.geometry.signs`); the
decision strategy over all of them (:mod:`~bracketalg.geometry.strategy`, verdicts in
:mod:`~bracketalg.geometry.verdicts`) and its front door (:mod:`~bracketalg.geometry.prove`).
"""

__all__: list[str] = []
