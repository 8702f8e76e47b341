"""Outputs (pipeline stage 4): pictures, previews, exports and streams.

What lives here
    :mod:`.export` (the puppeted animation as GLB, BVH, a per-frame report, a preview),
    :mod:`.render` (offscreen drawing), :mod:`.graph_plot` (the motion graph, figure 5.3),
    :mod:`.eval_plots` (the evaluation's plots), :mod:`.osc` (the live OSC and VMC sinks over
    UDP), :mod:`.record` (the live loop's recording sink).

What it may import
    Any stage below it (core, io, features, mapping, classify, graph, runtime) and the UI and
    plotting packages (matplotlib, PIL), the only stage that does; imported inside the drawing
    functions so that importing a module does not load them. Not evaluation or cli.
"""
