"""Grasping leaves of the strawberry paper (seeds/000_55cf54c4477cfe0b.txt, sections 3.2-3.4).

``fuzzy_regulate`` (the low-level fuzzy P force loop), ``evaluate_criteria`` (eqs. 1-2 and the
Section 3.3 reposition rules), ``release``, ``reposition``, ``preshape``, ``centre`` and ``twist_detach``
(technique B or A of Table I). ``tactile`` holds the PPS helpers they share. docs/strawberry.md
shows how Algorithm 1 is composed from them in YAML.
"""
