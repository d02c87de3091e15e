"""The timing benchmark's targets: what each measured case must reach, from the same run.

Each entry is ``(case, system key, row quantity, threshold, description)``; a target is met
when the row's quantity (a ratio against its baseline, or seconds) is at most the threshold.
A system key with ``*`` (``"planted-*"``) is a target over the grid: its value is the
largest quantity over the systems it matches (:func:`fnmatch.fnmatch`).
The cases are in :mod:`obscert.bench.cases`, the runner pairs and checks them
(:mod:`obscert.bench.runner`).
"""

from __future__ import annotations

from .cases import OBSERVER_DECAY_RATE

__all__ = ["TARGETS"]

TARGETS = (
    ("certify_auto", "sins16", "ratio_care", 50.0,
     "16-state model, robust certificate (default certify_detectability, rigorous-float) "
     "in <= 50x a bare CARE solve"),
    ("certify_auto", "sins16-printed", "ratio_care", 50.0,
     "16-state model, the paper's printed data, robust certificate (rigorous-float) in "
     "<= 50x a bare CARE solve"),
    ("certify_fast", "sins16", "ratio_care", 3.0,
     "16-state model, robust=False (rigorous-float) in <= 3x a bare CARE solve"),
    ("certify_fast", "sins16-printed", "ratio_care", 3.0,
     "16-state model, the paper's printed data, robust=False (rigorous-float) in <= 3x a "
     "bare CARE solve"),
    ("certify_auto", "planted-n100", "ratio_sdp", 0.02,
     "n = 100 robust certificate in <= 2% of the plain SDP's time"),
    ("certify_auto", "planted-*", "ratio_sdp", 1.0,
     "the default certificate no slower than the plain SDP at every planted size "
     "(largest ratio over n = 8 .. 100)"),
    ("certify_auto", "integer-n100-p2", "ratio_care", 5.0,
     "100-state 2-output integer model (numerically close to unobservable) ends with a "
     "bracket in <= 5 bare CARE solves (\"a few\")"),
    ("design_radius_h2", "sins16", "ratio_care", 5.0,
     "16-state model: the radius certificate of an H2 design's gain adds <= 5x a bare "
     "CARE solve"),
    ("certify_fast", "fewmodes-n100-p10", "ratio_care", 5.0,
     "n = 100, 10 outputs, 4 stable unobservable modes: robust=False (the closed-form and "
     "Riccati candidates, no SDP) in <= 5x a bare CARE solve"),
    ("certify_fast", "fewmodes-n200-p20", "ratio_care", 5.0,
     "n = 200, 20 outputs, 4 stable unobservable modes: robust=False in <= 5x a bare CARE "
     "solve, with the robust route's verdict"),
    ("certify_fast", "fewmodes-n300-p30", "ratio_care", 5.0,
     "n = 300, 30 outputs, 4 stable unobservable modes: robust=False in <= 5x a bare CARE "
     "solve, with the robust route's verdict"),
    ("verify_exact", "sins16", "median_seconds", 0.05,
     "exact verification of the 16-state certificate < 50 ms"),
    ("verify_exact", "sins16", "ratio_baseline", 2.0,
     "exact verification of the 16-state certificate in <= 2x the rigorous-float one"),
    ("certify_exact", "exact-block-n100", "ratio_baseline", 10.0,
     "exact structure + certificate of a 100-state model in <= 10x the float route"),
    ("export_filter", "sins16", "median_seconds", 0.05,
     "export_filter of the 16-state H2 design (dt = 0.01, float32 C header, certified "
     "after rounding) < 50 ms"),
    ("observer_decay", "cdplayer", "ratio_care", 20.0,
     f"CD player (n = 120) decay design (rate {OBSERVER_DECAY_RATE}), verified with its radius, in "
     "<= 20x a bare CARE solve"),
    ("observer_h2", "cdplayer", "ratio_care", 20.0,
     "CD player (n = 120) H2 design, verified with its radius, in <= 20x a bare CARE solve"),
    ("observer_hinf", "cdplayer", "ratio_care", 50.0,
     "CD player (n = 120) H-infinity design, verified with its radius, in <= 50x a bare CARE "
     "solve"),
    ("cross_check", "cdplayer", "ratio_baseline", 10.0,
     "CD player (n = 120): cross_check (the LMI item skipped by its size-based estimate) in "
     "<= 10x certify_detectability"),
    ("cross_check", "fewmodes-n300-p30", "ratio_baseline", 10.0,
     "n = 300, 30 outputs: cross_check (modes, filters, designs with their radii; the LMI "
     "item skipped by its size-based estimate) in <= 10x certify_detectability"),
    ("flight", "ned15-flight600", "median_seconds", 2.0,
     "600 s flight of ned15 (interval observability and degree of observability) "
     "analysed in < 2 s"),
    ("parametric", "parametric-single-channel", "median_seconds", 0.05,
     "exact parametric locus of the single channel (3 parameters) in < 50 ms"),
    ("parametric", "parametric-sins16-rates3", "median_seconds", 30.0,
     "exact parametric locus of the 16-state model with 3 Markov rates symbolic in < 30 s"),
)
"""The benchmark's targets: ``(case, system key, row quantity, threshold, description)``;
a target is met when the row's quantity (a ratio, or seconds) is at most the threshold."""
