"""Defaults of the live loop, in a module without numpy so that the command line's ``--help``
can show them (``creature-puppet live --help``) without loading the runtime."""

#: Cutoff of a still joint, Hz (chosen by tools/one_euro_tuning.py).
DEFAULT_MIN_CUTOFF_HZ: float = 1.5
#: Cutoff increase per metre per second of joint speed (chosen by tools/one_euro_tuning.py).
DEFAULT_BETA: float = 0.5
#: Cutoff of the speed estimate, Hz (Casiez et al.'s usual 1 Hz).
DEFAULT_D_CUTOFF_HZ: float = 1.0
#: No frame for this long (wall time): the loop keeps ticking with the last pose held, seconds.
DEFAULT_HOLD_AFTER_S: float = 0.2
#: A gap longer than this (source time) restarts the runtime's unit buffer, seconds.
DEFAULT_RESTART_AFTER_S: float = 1.0
