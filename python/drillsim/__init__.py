"""Closed-loop co-simulation of the DrillStringController and DrillStringPlant FMUs (fmpy)."""
