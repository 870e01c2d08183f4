"""Integer codes shared by the compiled kernels and Python: the kernels' ABI, defined once.

Plain module-level ints (numba freezes them as compile-time constants); no imports, so the
kernels in :mod:`stickslip._compiled` and the Python layers read the same numbers. The readable
side of these codes (enums with names and messages) is :mod:`stickslip.vocabulary`;
``tests/test_vocabulary.py`` checks that both sides and the kernels' behaviour agree.
This file is part of the kernel-source hash that invalidates stale numba caches
(:func:`stickslip._compiled._invalidate_stale_cache`).
"""

# modes of a friction element (one per disc)
STICK = 0
SLIP_POS = 1
SLIP_NEG = -1
INFER_MODE = 2  # "choose the mode from the velocity and the static rule" (an argument only)
# modes of a controlled top drive (slot 0): its motor torque clipped at the upper or lower limit
# (unclipped it is SLIP_POS); see stickslip._compiled.model
CLIP_HIGH = 3
CLIP_LOW = 4

# model variants
EVENT = 0  # exact set-valued model with located mode changes
SWITCH = 1  # Leine's switch model with a velocity band
SMOOTH = 2  # sign(v) replaced by tanh(v / eps)

# Runge-Kutta pairs of the integrator (stickslip._compiled.rk)
PAIR_DP5 = 0  # Dormand-Prince 5(4), DOPRI5
PAIR_DP8 = 1  # Dormand-Prince 8(5,3), DOP853

# integrator statuses
OK = 0
MAX_STEPS = 1
STEP_TOO_SMALL = 2
NONFINITE = 3
CHATTERING = 4

# counters of one integrator run, by index
C_STEPS = 0
C_REJECTED = 1
C_RHS = 2
C_EVENTS = 3
C_EVENT_ITER = 4
C_ZERO_DURATION = 5
N_COUNTERS = 6

#: zero-duration mode changes in a row after which a run stops with CHATTERING
MAX_ZENO = 50

# friction-law kinds (coefficient layouts in stickslip._compiled.friction)
LAW_STRIBECK = 1
LAW_TABULATED = 2
LAW_BIT_ROCK = 3
LAW_PYTHON = 99
STRIBECK_BLOCK = 11

# local extrema of a velocity recorded by the integrator
MAXIMUM = 1
MINIMUM = -1
