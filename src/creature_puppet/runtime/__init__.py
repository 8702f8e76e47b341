"""The puppetry phase: the live runtime that turns performer frames into creature poses."""

from .puppeteer import NON_CYCLIC, Performance, Puppeteer, PuppetState, apply_root_motion, run_performance

__all__ = ["NON_CYCLIC", "Performance", "PuppetState", "Puppeteer", "apply_root_motion", "run_performance"]
