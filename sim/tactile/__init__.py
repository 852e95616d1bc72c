"""Tactile sensor models computed from pybullet contact geometry."""
