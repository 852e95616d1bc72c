"""Helpers shared by several leaves (poses, target bookkeeping)."""
