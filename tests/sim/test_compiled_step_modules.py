"""The per-step simulation modules run compiled, and an edited one runs from its source.

Installing compiles them (setup.py, STEP_MODULES) and records the SHA-256 of each source; the
finder of ``harvest_bt.compiled`` loads a module from its ``.py`` once that is not what was compiled.
"""

from __future__ import annotations

import ast
import importlib
import importlib.machinery
import os
import subprocess
import sys
from pathlib import Path

import pytest

from harvest_bt.compiled import PURE_PYTHON, FreshCompiledOnly, compiled_modules, recorded_sources

ROOT = Path(__file__).resolve().parents[2]
COMMON = "harvest_bt.sim.crops.common"


@pytest.mark.skipif(os.environ.get(PURE_PYTHON) == "1", reason="asked to run every step module from source")
def test_the_install_compiled_every_step_module():
    """A build that silently fell back to Python (no compiler, a Cython error) fails here."""
    tree = ast.parse((ROOT / "setup.py").read_text(encoding="utf-8"))
    listed = next(ast.literal_eval(node.value) for node in tree.body
                  if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", None) == "STEP_MODULES")
    assert set(recorded_sources()) == set(listed), "the install did not record the step modules (no Cython?)"
    running = compiled_modules()
    assert running and all(running.values()), [name for name, yes in running.items() if not yes]


@pytest.mark.skipif(os.environ.get(PURE_PYTHON) == "1", reason="asked to run every step module from source")
def test_a_module_whose_source_changed_is_found_as_python():
    module = importlib.import_module(COMMON)
    path = list(sys.modules["harvest_bt.sim.crops"].__path__)
    assert isinstance(module.__loader__, importlib.machinery.ExtensionFileLoader)
    same = FreshCompiledOnly(recorded_sources())
    assert same.find_spec(COMMON, path) is None          # the usual import: the compiled module
    for finder in (FreshCompiledOnly({COMMON: "0" * 64}),     # its source changed since the build
                   FreshCompiledOnly({}),                      # no longer one of the compiled modules
                   FreshCompiledOnly(recorded_sources(), pure=True)):
        spec = finder.find_spec(COMMON, path)
        assert spec is not None and spec.origin.endswith("common.py")
        assert isinstance(spec.loader, importlib.machinery.SourceFileLoader)



SWING_EPISODES = """
import tempfile
from pathlib import Path
from harvest_bt.bench import sim as bench
from harvest_bt.loader import load_mission
from harvest_bt.robot import Robot, load_profile
from harvest_bt.runtime import Runtime
from harvest_bt.trace import TraceWriter
for crop, path, scenario in bench.available_crops():
    profile = load_profile(path)
    robot = Robot(profile, scenario, 5)
    tree = Path(tempfile.mkdtemp()) / "swing.yaml"
    tree.write_text(bench.swing_tree(bench.choose_swing(robot)), encoding="utf-8")
    result = Runtime(load_mission(tree), robot, tick_hz=profile.tick_hz, seed=5, trace=TraceWriter(),
                     max_ticks=100).run()
    print(crop, result.status, robot.backend.scene.world.steps, robot.backend.scene.world.state_hash())
    robot.close()
"""


def test_compiled_and_source_modules_give_the_same_world_to_the_bit():
    """Each crop's world after its benchmark swing (the arm moving, every step hook active), once with
    the compiled modules and once from their source (HARVEST_BT_PURE_PYTHON=1): the same state hash."""
    def run(**env: str) -> str:
        done = subprocess.run([sys.executable, "-c", SWING_EPISODES], capture_output=True, text=True,
                              env={**os.environ, **env}, timeout=300)
        assert done.returncode == 0, done.stderr
        return done.stdout

    compiled, source = run(), run(HARVEST_BT_PURE_PYTHON="1")
    assert len(compiled.splitlines()) == 3 and "FAULT" not in compiled
    assert compiled == source
