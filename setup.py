"""Map the top-level folders onto namespaced import names (see pyproject.toml for the metadata).

Installing never adds a bare ``sim`` or ``robots`` module: ``behaviours/`` is imported as
``harvest_bt.behaviours``, ``robots/`` as ``harvest_bt.robots`` and so on.
"""

from setuptools import find_packages, setup

PACKAGE_DIRS = {
    "harvest_bt": "harvest_bt",
    "harvest_bt.behaviours": "behaviours",
    "harvest_bt.robots": "robots",
    "harvest_bt.sim": "sim",
    "harvest_bt.trees": "trees",
}

packages = []
for package, folder in PACKAGE_DIRS.items():
    packages.append(package)
    packages += [f"{package}.{sub}" for sub in find_packages(folder)]

setup(packages=packages, package_dir=PACKAGE_DIRS)
