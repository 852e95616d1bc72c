"""Fruit detection: the ``detect`` leaf and its pluggable detector backends."""
