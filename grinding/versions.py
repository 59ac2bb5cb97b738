"""The installed versions of the package and of Drake (``grinding --version``, metrics.json)."""

import importlib.metadata


def versions() -> dict:
    """{"grinding": version, "drake": version} of the installed distributions."""
    def of(name):
        try:
            return importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            return "unknown"
    return {"grinding": of("grinding"), "drake": of("drake")}
