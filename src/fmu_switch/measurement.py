"""Measurement models beyond the paper: encoder quantisation, force noise, delay.

The paper assumes x, dx/dt and F_e are measured exactly and argues (Section
V-A) that a high damping gain b_f fails in practice because velocity comes
from quantised positions over a finite sample interval. These models make
that measurable; all are off by default.
"""

from __future__ import annotations

from dataclasses import dataclass

from .params import check_number
from .errors import ParameterError

__all__ = ["MeasurementModel"]


@dataclass(frozen=True, slots=True)
class MeasurementModel:
    """What the controller sees of the plant.

    Parameters
    ----------
    encoder_resolution : float
        Position quantum [m], >= 0. When > 0 the controller sees
        ``x_m = q round(x / q)`` and the velocity as the backward difference
        ``(x_m[k] - x_m[k-1]) / h`` (at k = 0: the plant's velocity).
    force_noise : float
        Standard deviation of white Gaussian noise on F_e [N], >= 0.
    delay : int
        Samples of measurement delay, 0 or 1: with 1, F_c at t_k uses the
        measurements of t_(k-1) (at k = 0 those of t_0).
    seed : int
        Seed of the force noise, so a run is repeatable.
    """

    #: position quantum [m]; > 0 also derives velocity by backward difference
    encoder_resolution: float = 0.0
    #: standard deviation of force-sensor noise [N]
    force_noise: float = 0.0
    #: measurement delay [samples], 0 or 1
    delay: int = 0
    #: seed of the force noise
    seed: int = 0

    def __post_init__(self):
        object.__setattr__(self, "encoder_resolution",
                           check_number("encoder_resolution", self.encoder_resolution, lo=0.0, lo_open=False))
        object.__setattr__(self, "force_noise", check_number("force_noise", self.force_noise, lo=0.0, lo_open=False))
        if self.delay not in (0, 1) or isinstance(self.delay, bool):
            raise ParameterError("delay", self.delay, "0 or 1 samples")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("seed", self.seed, "an integer >= 0")

    @property
    def ideal(self) -> bool:
        """True when the controller sees the plant's outputs exactly (the paper)."""
        return self.encoder_resolution == 0.0 and self.force_noise == 0.0 and self.delay == 0
