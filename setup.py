"""Map the top-level folders onto namespaced import names (see pyproject.toml for the metadata), and
compile the simulation's per-step modules with Cython.

Installing never adds a bare ``sim`` or ``robots`` module: ``behaviours/`` is imported as
``harvest_bt.behaviours``, ``robots/`` as ``harvest_bt.robots`` and so on.

``STEP_MODULES`` run in every physics step (the world's step loop and its step hooks: the crops,
grippers, tactile sensors and the arm). They are compiled from their unchanged Python source, which
takes about a quarter off what they cost per step; the results are the same to the bit. Each is
optional: where it cannot be compiled, its Python runs (``HARVEST_BT_PURE_PYTHON=1`` builds none).
The build records each source's SHA-256 in ``harvest_bt/compiled_sources.json``, so that a module
edited since is run from its source (``harvest_bt/compiled.py``).
"""

import hashlib
import json
import os
from pathlib import Path

from setuptools import Extension, find_packages, setup

PACKAGE_DIRS = {
    "harvest_bt": "harvest_bt",
    "harvest_bt.behaviours": "behaviours",
    "harvest_bt.robots": "robots",
    "harvest_bt.sim": "sim",
    "harvest_bt.trees": "trees",
}

STEP_MODULES = (
    "harvest_bt.sim.world",
    "harvest_bt.sim.crops.common",
    "harvest_bt.sim.crops.strawberry",
    "harvest_bt.sim.crops.apple",
    "harvest_bt.sim.crops.sweet_pepper",
    "harvest_bt.sim.drivers.arm",
    "harvest_bt.sim.grippers.three_finger",
    "harvest_bt.sim.grippers.four_finger",
    "harvest_bt.sim.grippers.parallel_jaw",
    "harvest_bt.sim.grippers.swing_cutter",
    "harvest_bt.sim.tactile.pps",
    "harvest_bt.sim.tactile.taxels",
    "harvest_bt.sim.tactile.jaw_sensors",
)
MANIFEST = Path("harvest_bt/compiled_sources.json")
CYTHON_DIRECTIVES = {
    "language_level": 3,
    "binding": True,              # functions behave as Python's: bound as methods, with their signatures
    "annotation_typing": False,   # annotations stay hints: Python's semantics, not C types
}


def source_of(module: str) -> str:
    """The source file of a module: ``harvest_bt.sim.world`` -> ``sim/world.py``."""
    package, _, name = module.rpartition(".")
    top = max((p for p in PACKAGE_DIRS if package == p or package.startswith(p + ".")), key=len)
    folder = Path(PACKAGE_DIRS[top], *package[len(top):].split(".")[1:])
    return str(folder / f"{name}.py")


def step_extensions() -> list:
    """The compiled step modules, and the manifest of the sources they were compiled from."""
    if os.environ.get("HARVEST_BT_PURE_PYTHON") == "1":     # harvest_bt.compiled.PURE_PYTHON
        return []
    try:
        from Cython.Build import cythonize
    except ImportError:               # no Cython (a build without the build requirements): Python only
        return []
    sources = {module: source_of(module) for module in STEP_MODULES}
    MANIFEST.write_text(json.dumps(
        {module: hashlib.sha256(Path(path).read_bytes()).hexdigest() for module, path in sources.items()},
        indent=1, sort_keys=True) + "\n", encoding="utf-8")
    extensions = [Extension(module, [path], optional=True) for module, path in sources.items()]
    return cythonize(extensions, build_dir="build/cython", compiler_directives=CYTHON_DIRECTIVES, quiet=True)


packages = []
for package, folder in PACKAGE_DIRS.items():
    packages.append(package)
    packages += [f"{package}.{sub}" for sub in find_packages(folder)]

setup(packages=packages, package_dir=PACKAGE_DIRS, ext_modules=step_extensions())
