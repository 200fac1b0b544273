"""RBF perception predictors, by their former module name.

The code lives in :mod:`subsymbolic.prediction.network` (one :class:`RBFNetwork`),
:mod:`subsymbolic.prediction.predictor` (the four-network :class:`PerceptionPredictor`) and
:mod:`subsymbolic.prediction.sweep` (Fig. 6); this module keeps ``subsymbolic.prediction.rbf``
imports working. New code imports from :mod:`subsymbolic.prediction`.
"""

from __future__ import annotations

from subsymbolic.prediction.network import (
    PHI_FLOOR,
    RandomState,
    RBFNetwork,
    gaussian_activations,
    rbf_widths,
)
from subsymbolic.prediction.predictor import PerceptionPredictor
from subsymbolic.prediction.sweep import DEFAULT_SWEEP_SIZES, sweep_hidden_units

__all__ = [
    "DEFAULT_SWEEP_SIZES",
    "PHI_FLOOR",
    "PerceptionPredictor",
    "RBFNetwork",
    "RandomState",
    "gaussian_activations",
    "rbf_widths",
    "sweep_hidden_units",
]
