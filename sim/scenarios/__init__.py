"""Packaged scenario files (``*.yaml``), loaded with ``harvest_bt.sim.scenario.load_scenario``."""
