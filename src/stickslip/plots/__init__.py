"""Matplotlib figures of stickslip results. Leaves of the package: nothing imports them
except the results' ``plot()`` methods, the report and the CLI; matplotlib loads only when a
figure is drawn.

The rule (checked by ``tests/test_package.py``): a plots module imports other stickslip
modules only under ``TYPE_CHECKING`` (apart from the leaf vocabulary and error modules), and
draws only what the result it is given already holds: plots never compute.
"""

from ._common import new_figure, save_figure

__all__ = ["new_figure", "save_figure"]
