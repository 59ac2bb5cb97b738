"""How the blocks compile their per-period arithmetic: numba, cached on disk.

``kernel`` is ``numba.njit(cache=True)``: a kernel is compiled the first time it is called
with new argument types and kept in numba's on-disk cache, so later processes load it in
milliseconds (the first compilation of every kernel takes tens of seconds; ``grinding
check`` runs each, and ``setup.sh`` runs it once after installing). numba keeps the cache
in ``__pycache__`` beside the source; where that folder cannot be written (a package
installed read-only) and ``NUMBA_CACHE_DIR`` is unset, the cache goes to
``$XDG_CACHE_HOME/grinding/numba`` (default ``~/.cache``), else to the temporary folder.
"""

import os
import sys
import tempfile
from pathlib import Path


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def cache_dir() -> Path | None:
    """Where the kernels are cached when not beside their source (None: beside it, or as
    ``NUMBA_CACHE_DIR`` says)."""
    if os.environ.get("NUMBA_CACHE_DIR") or _writable(Path(__file__).parent / "__pycache__"):
        return None
    home = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    for folder in (home / "grinding" / "numba",
                   Path(tempfile.gettempdir()) / f"grinding-numba-{os.getuid()}"):
        if _writable(folder):
            return folder
    return None


_folder = cache_dir()
if _folder is not None:
    os.environ["NUMBA_CACHE_DIR"] = str(_folder)
    if "numba" in sys.modules:  # imported already: its configuration read the environment
        sys.modules["numba"].config.CACHE_DIR = str(_folder)

from numba import njit  # noqa: E402 (after the cache folder is chosen)

kernel = njit(cache=True)
"""The decorator of every kernel: compiled to machine code, cached on disk."""
