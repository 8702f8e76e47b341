"""The puppetry phase (pipeline stage 3): the live runtime that turns performer frames into
creature poses, tick by tick.

What lives here
    :mod:`.puppeteer` (:class:`Puppeteer`, :class:`PuppetState`, :func:`run_performance`),
    :mod:`.summary` (a performance as one line of text).

What it may import
    numpy, threadpoolctl and the stages below it: :mod:`creature_puppet.core`, ``features``,
    ``mapping``, ``classify``, ``graph`` (and ``config``). It takes a loaded model; not io,
    outputs, evaluation, cli or any plotting package.
"""

from .puppeteer import NON_CYCLIC, Performance, Puppeteer, PuppetState, apply_root_motion, run_performance

__all__ = ["NON_CYCLIC", "Performance", "PuppetState", "Puppeteer", "apply_root_motion", "run_performance"]
