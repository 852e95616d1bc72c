"""Crop worlds: plants whose fruits hang on detachable constraints, with their ground truth."""
