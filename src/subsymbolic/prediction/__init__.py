"""Perception predictors: RBF networks, one per motor action (paper, sections 3.2 and 4.2)."""

from subsymbolic.prediction.rbf import (
    DEFAULT_SWEEP_SIZES,
    PerceptionPredictor,
    RBFNetwork,
    gaussian_activations,
    rbf_widths,
    sweep_hidden_units,
)

__all__ = [
    "DEFAULT_SWEEP_SIZES",
    "PerceptionPredictor",
    "RBFNetwork",
    "gaussian_activations",
    "rbf_widths",
    "sweep_hidden_units",
]
