"""Perception predictors: RBF networks, one per motor action (paper, sections 3.2 and 4.2).

* :mod:`~subsymbolic.prediction.network` -- one :class:`RBFNetwork` (centres, widths, the
  delta rule with early stopping);
* :mod:`~subsymbolic.prediction.predictor` -- :class:`PerceptionPredictor`, the four networks
  with their 90/10 splits, trained in threads;
* :mod:`~subsymbolic.prediction.sweep` -- :func:`sweep_hidden_units`, the paper's Fig. 6 (its
  sizes: :data:`subsymbolic.presets.SWEEP_SIZES`).
"""

from subsymbolic.prediction.network import RBFNetwork
from subsymbolic.prediction.predictor import PerceptionPredictor
from subsymbolic.prediction.rbf_math import gaussian_activations, rbf_widths
from subsymbolic.prediction.sweep import sweep_hidden_units

__all__ = [
    "PerceptionPredictor",
    "RBFNetwork",
    "gaussian_activations",
    "rbf_widths",
    "sweep_hidden_units",
]
