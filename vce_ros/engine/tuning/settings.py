"""The two settings of E4's volume tuning: this project's, and the paper's.

A setting says how CLM_ImV updates its volumes, which volumes the 1 ms benchmark runs with
(and the tuning starts from), how far the swarm may move them, what it maximises and which
table it writes.

- ``PROJECT`` (the default, the table the plant and ``vce_sim run`` use): the linearly
  implicit update, the engine file's geometric volumes (a few ms of flow each), volumes
  from 1 to ``VOLUME_GROWTH_MAX`` times them, J less weights on the speed lag and on the
  RMSE against CLM_NR.
- ``PAPER`` (the paper's section 2.4 and Table 3): explicit Euler on the volumes (Eqs.
  5-6), the paper's own 1 ms volumes (Table 3, first row: II 2, III 2, V 5 m^3, some 100 ms
  of flow each), volumes free to shrink to ``PAPER_SHRINK_MIN`` or grow to
  ``PAPER_GROWTH_MAX`` times them (the paper's tuned rows span 0.14-7.8x its 1 ms row), J
  alone (Eqs. 19-20). The paper tunes five volumes; this model integrates three (II, III
  and V: the collaborative update sets the CDFS and LPT ratios that the paper's volumes I,d
  and IV would, MODEL.md section 4.3), so three are tuned.
"""
from dataclasses import dataclass

import numpy as np

from vce_ros.engine.definition import reference_volumes
from vce_ros.engine.resources import config_path
from vce_ros.engine.solvers.improved import VOLUME_LABELS

VOLUME_GROWTH_MAX = 100.0  # project: tuned volumes lie between 1x and this x the geometric
PAPER_VOLUMES_M3 = {"II": 2.0, "III": 2.0, "V": 5.0}  # the paper's Table 3, 1 ms row
PAPER_SHRINK_MIN, PAPER_GROWTH_MAX = 0.05, 20.0  # paper: bounds as factors of its 1 ms row
PROJECT_LAG_WEIGHT = 5e-3  # J per ms of |lag|
PROJECT_NR_WEIGHT = 0.5    # J per % of nL + nH RMSE against CLM_NR at 1 ms


@dataclass(frozen=True)
class Setting:
    """One setting of the volume tuning (module docstring)."""

    name: str
    explicit: bool       # CLM_ImV's volumes by explicit Euler (else linearly implicit)
    low: float           # the swarm's bounds, as factors of the reference volumes
    high: float
    lag_weight: float    # the objective's weights (``adaptive.objective``)
    nr_weight: float
    table: str           # its tuned table
    paper_volumes: bool  # reference volumes: the paper's 1 ms row (else the engine's ducts)

    def reference(self, engine):
        """The benchmark's volumes (m^3) in the order of ``VOLUME_LABELS``."""
        if self.paper_volumes:
            return np.array([PAPER_VOLUMES_M3[k] for k in VOLUME_LABELS])
        return reference_volumes(engine, VOLUME_LABELS)

    @property
    def reference_text(self) -> str:
        """Where the benchmark's volumes come from, in words."""
        return ("the paper's Table 3 volumes (its 1 ms row)" if self.paper_volumes
                else "the geometric volumes of the engine file")

    @property
    def update(self) -> str:
        """The volume update in words."""
        return "explicit Euler" if self.explicit else "linearly implicit Euler"


PROJECT = Setting("project", False, 1.0, VOLUME_GROWTH_MAX, PROJECT_LAG_WEIGHT,
                  PROJECT_NR_WEIGHT, config_path("volumes_tuned.yaml"), False)
PAPER = Setting("paper", True, PAPER_SHRINK_MIN, PAPER_GROWTH_MAX, 0.0, 0.0,
                config_path("volumes_paper.yaml"), True)
SETTINGS = {s.name: s for s in (PROJECT, PAPER)}
