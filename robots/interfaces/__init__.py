"""Capability interfaces: the abstract drivers leaves talk to, implemented by sim and real drivers."""
