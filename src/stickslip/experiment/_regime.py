"""What every experiment result with a steady-state regime derives from it."""

from __future__ import annotations

import warnings

from ..vocabulary import AT_REST, VIBRATING, Regime


class RegimeMixin:
    """For dataclasses with a field ``regime`` (a :class:`~stickslip.vocabulary.Regime`):
    ``vibrating``, ``at_rest`` and the deprecated ``klass``."""

    __slots__ = ()
    regime: Regime

    @property
    def vibrating(self) -> bool:
        """A settled vibration: stick-slip or a cycle without stick."""
        return self.regime in VIBRATING

    @property
    def at_rest(self) -> bool:
        """A settled state without vibration: sticking or an equilibrium."""
        return self.regime in AT_REST

    @property
    def klass(self) -> Regime:
        """Deprecated name of :attr:`regime` (kept for one release)."""
        warnings.warn("klass is deprecated; use regime", DeprecationWarning, stacklevel=2)
        return self.regime
