"""Atomic file writes: a reader never sees half a file, and no temporary outlives its writer.

Every file is written under a temporary name beside its destination,
``.{name}.{pid}-{random}.spinax-tmp``, created like any new file (mode ``0o666`` less the
umask), and renamed over the destination when complete (``os.replace``, atomic within one file
system). An exception removes the temporary and leaves the destination untouched. A process
killed mid-write (``SIGKILL``, power loss) cannot clean up, so the next write to the same
destination removes the temporaries of processes that no longer run. Inside
:func:`all_or_none` the renames wait until the block ends: a group of files is replaced
together, or not at all; a Ctrl-C (``SIGINT``) during their renames takes effect after the
last one.
"""

import contextlib
import contextvars
import glob
import os
import secrets
import signal
import threading
from collections.abc import Iterator
from pathlib import Path

_SUFFIX = ".spinax-tmp"
_pending: contextvars.ContextVar[list[tuple[Path, Path]] | None] = contextvars.ContextVar(
    "spinax_io_pending", default=None
)


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)  # signal 0: a check only (POSIX)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def _remove_stale(path: Path) -> None:
    """Remove ``path``'s temporaries left by processes that were killed mid-write."""
    if os.name != "posix":  # os.kill(pid, 0) terminates the process on Windows
        return
    prefix = f".{path.name}."
    for stale in path.parent.glob(f"{glob.escape(prefix)}*{_SUFFIX}"):
        pid = stale.name[len(prefix) :].split("-", 1)[0]
        if pid.isdigit() and not _running(int(pid)):
            with contextlib.suppress(FileNotFoundError):
                stale.unlink()


def _discard(temporary: Path) -> None:
    with contextlib.suppress(FileNotFoundError):
        temporary.unlink()


@contextlib.contextmanager
def _interrupt_after() -> Iterator[None]:
    """A Ctrl-C (``SIGINT``) during the block is raised when it ends, so that the block is not
    split by it. Only the main thread runs Python signal handlers; elsewhere, no change."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught:
        signal.raise_signal(signal.SIGINT)  # now handled as it would have been


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "w") -> Iterator:
    """Open a temporary file beside ``path`` (creating its directory); on success rename it
    over ``path``, or, inside :func:`all_or_none`, when that block ends.

    On any exception the temporary file is removed and ``path`` is untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _remove_stale(path)
    temporary = path.with_name(f".{path.name}.{os.getpid()}-{secrets.token_hex(4)}{_SUFFIX}")
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    fd = os.open(temporary, flags, 0o666)  # the kernel applies the umask, as for open()
    try:
        with os.fdopen(
            fd, mode, **({} if "b" in mode else {"newline": "", "encoding": "utf-8"})
        ) as f:
            yield f
        pending = _pending.get()
        if pending is None:
            os.replace(temporary, path)
        else:
            pending.append((temporary, path))
    except BaseException:
        _discard(temporary)
        raise


@contextlib.contextmanager
def all_or_none() -> Iterator[None]:
    """Files written by ``spinax.io`` inside this block replace their destinations only when
    the block ends without an exception; otherwise none does and no temporary is left.

    A nested block joins the outer one.
    """
    if _pending.get() is not None:
        yield
        return
    pending: list[tuple[Path, Path]] = []
    token = _pending.set(pending)
    try:
        yield
    except BaseException:
        for temporary, _ in pending:
            _discard(temporary)
        raise
    finally:
        _pending.reset(token)
    with _interrupt_after():
        for k, (temporary, path) in enumerate(pending):
            try:
                os.replace(temporary, path)
            except BaseException:
                for rest, _ in pending[k:]:
                    _discard(rest)
                raise
