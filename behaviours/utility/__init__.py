"""Utility leaves, always registered: succeed, fail, running, wait, set, check, log."""
