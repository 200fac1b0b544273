"""The perceptual space layer: a toroidal self-organising feature map (paper, section 4.2)."""

from subsymbolic.perception.som import NotFittedError, SelfOrganisingMap

__all__ = ["NotFittedError", "SelfOrganisingMap"]
