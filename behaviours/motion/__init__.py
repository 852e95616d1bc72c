"""Arm motion leaves: follow a planned trajectory, straight-line approach and retract, go home."""
