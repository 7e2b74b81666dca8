"""The PyBullet cell: UR5e, gripper, wrist cameras, F/T sensor, board and socket. The only
package that imports pybullet."""

import os as _os
import sys as _sys


def _import_pybullet_quietly() -> None:
    """pybullet prints its build date on stderr when first imported; that line would break
    the rule that an error is exactly one line, so it goes to /dev/null instead."""
    if "pybullet" in _sys.modules:
        return
    _sys.stderr.flush()
    saved = _os.dup(2)
    try:
        with open(_os.devnull, "w") as null:
            _os.dup2(null.fileno(), 2)
            import pybullet

            del pybullet
    finally:
        _os.dup2(saved, 2)
        _os.close(saved)


_import_pybullet_quietly()
