"""Sim drivers: pybullet-backed implementations of the capability interfaces in harvest_bt.robots.interfaces."""
