"""How the blocks compile their per-period arithmetic: numba, cached on disk.

``kernel`` is ``numba.njit(cache=True)``: a kernel is compiled the first time it is called
with new argument types and kept in numba's on-disk cache, so later processes load it in
milliseconds (the first compilation of every kernel takes tens of seconds; ``grinding
check`` runs each, and ``setup.sh`` runs it once after installing).

numba recompiles a kernel when its own file changes, not when a kernel it calls in another
file does; the kernels of ``SHARED`` are called from other files, so the cache folder is
named after their text: a change to them starts a fresh cache. The folder is
``grinding/__pycache__/numba/<stamp>`` beside the package, or where that cannot be written
(a package installed read-only) ``$XDG_CACHE_HOME/grinding/numba/<stamp>`` (default
``~/.cache``), else the temporary folder; under ``NUMBA_CACHE_DIR`` if that is set.
"""

import hashlib
import os
import shutil
import sys
import tempfile
from pathlib import Path

_PACKAGE = Path(__file__).parent
SHARED = ("model/arm_terms.py",)
"""The files (in the package) whose kernels other files' kernels call."""


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def stamp() -> str:
    """The cache's name: a digest of the SHARED files' text."""
    digest = hashlib.sha1()
    for name in SHARED:
        digest.update((_PACKAGE / name).read_bytes())
    return digest.hexdigest()[:12]


def cache_dir() -> Path | None:
    """Where the kernels are cached (None: nowhere writable; numba then compiles in memory
    and warns)."""
    name = stamp()
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:  # the user's folder, or ours as a parent process chose it
        folder = Path(user) if Path(user).name == name else Path(user) / name
        return folder if _writable(folder) else None
    home = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    for base in (_PACKAGE / "__pycache__" / "numba", home / "grinding" / "numba",
                 Path(tempfile.gettempdir()) / f"grinding-numba-{os.getuid()}"):
        if _writable(base / name):
            for old in base.iterdir():  # the caches of earlier SHARED texts
                if old.is_dir() and old.name != name:
                    shutil.rmtree(old, ignore_errors=True)
            return base / name
    return None


_folder = cache_dir()
if _folder is not None:
    os.environ["NUMBA_CACHE_DIR"] = str(_folder)
    if "numba" in sys.modules:  # imported already: its configuration read the environment
        sys.modules["numba"].config.CACHE_DIR = str(_folder)

from numba import njit  # noqa: E402 (after the cache folder is chosen)

kernel = njit(cache=True)
"""The decorator of every kernel: compiled to machine code, cached on disk."""
