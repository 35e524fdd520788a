"""JAX's persistent compilation cache for the ``spinax`` command.

A new process compiles every program again (most of the demo's first seconds); with the cache,
a program compiled once is read back from disk by later processes. The cache lives in the
user's cache directory, ``$XDG_CACHE_HOME/spinax/jax`` (default ``~/.cache/spinax/jax``), and is
off with the command's ``--no-cache`` option or ``SPINAX_NO_CACHE=1``. Entries are keyed by
jax's own hash of the program, the jax/jaxlib versions and the device, so a stale entry is never
used; the folder can be deleted at any time.
"""

import os
from pathlib import Path

ENV_OFF = "SPINAX_NO_CACHE"
# Keep every program, however quick its compilation: jax's default (1 s) skips most of the
# command's, and a threshold in seconds keeps a different set on a busy machine. The demo's
# cache is 43 entries, 0.6 MB, each read back in milliseconds. Programs with host callbacks
# (equinox's runtime errors, so every diffrax solve) are never kept: jax does not store them.
MIN_COMPILE_SECONDS = 0.0


def cache_dir() -> Path:
    """``$XDG_CACHE_HOME/spinax/jax``, or ``~/.cache/spinax/jax`` when it is unset or empty."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "spinax" / "jax"


def disabled_by_environment() -> bool:
    """Whether ``SPINAX_NO_CACHE`` is set to anything but ``""``, ``0``, ``false`` or ``no``."""
    return os.environ.get(ENV_OFF, "").strip().lower() not in ("", "0", "false", "no")


def enable(no_cache: bool = False) -> Path | None:
    """Point jax's persistent compilation cache at ``cache_dir()``; returns the folder, or
    ``None`` when it is off (``no_cache``, ``SPINAX_NO_CACHE``) or cannot be created (the
    command then runs as without it)."""
    if no_cache or disabled_by_environment():
        return None
    path = cache_dir()
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    import jax

    jax.config.update("jax_compilation_cache_dir", str(path))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", MIN_COMPILE_SECONDS)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return path
