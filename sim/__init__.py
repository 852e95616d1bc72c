"""pybullet worlds: crops, grippers, sensors, the simulated arm and cameras (``harvest_bt.sim``).

pybullet prints a build-time banner on the process's stderr when it is first imported; it is
imported here once with that banner silenced, so command-line errors stay one clean line each.
"""

import os
import sys


def _import_pybullet_quietly() -> None:
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 2)
            import pybullet  # noqa: F401
    finally:
        os.dup2(saved, 2)
        os.close(saved)


_import_pybullet_quietly()
