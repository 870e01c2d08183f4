"""Matplotlib figures of stickslip results. Leaves of the package: nothing imports them
except the results' ``plot()`` methods and the CLI, and matplotlib loads only when called."""
