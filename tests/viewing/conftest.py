"""Helpers of the viewing tests: the CLI in a subprocess, and a short tree that moves the arm."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

HOME = "[0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]"
AWAY = "[0.4, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]"

SWING = f"""tree: swing
robot: sim_strawberry
scenario: strawberry_standard
root:
  sequence:
    - detect: {{crop: strawberry, targets: "{{targets}}"}}
    - set: {{key: there, value: [{AWAY}]}}
    - move_to: {{trajectory: "{{there}}"}}
    - set: {{key: back, value: [{HOME}]}}
    - move_to: {{trajectory: "{{back}}"}}
      name: move_back
"""
"""Sees the fruit with the far camera, swings the base joint 0.4 rad out and back: about 20 ticks."""


def harvest_bt(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "harvest_bt.cli", *args], capture_output=True, text=True,
                          env=env if env is not None else dict(os.environ))


@pytest.fixture
def swing_tree(write_tree):
    return write_tree(SWING, "swing.yaml")
