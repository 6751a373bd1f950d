"""Presenting results: output folders (:mod:`.folders`), figures (:mod:`.plotting`), plausibility warnings
(:mod:`.checks`) and markdown tables (:mod:`.tables`)."""
