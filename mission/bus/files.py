"""Writing key material safely: owner-only, never through a symlink, never half-written.

A key file is created with ``O_CREAT | O_EXCL | O_NOFOLLOW`` and mode 0600, so an existing file
or a symlink planted where the key goes (another user's trap in a shared log directory) is never
followed or truncated. Replacing a file (``replace=True``) writes a fresh temporary file beside
it the same way and renames it over the old one: a reader sees the old key or the new one,
never a mix, and the new file's mode is 0600 whatever the old one's was.
"""

from __future__ import annotations

import errno
import os
import secrets
from pathlib import Path

from mission.errors import BusError

PRIVATE_MODE = 0o600


def _create(path: Path, data: bytes) -> None:
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
    fd = os.open(path, flags, PRIVATE_MODE)
    try:
        os.fchmod(fd, PRIVATE_MODE)  # the umask may have narrowed it further; never wider
        view = memoryview(data)
        while view:  # a short write is not the end of the file
            view = view[os.write(fd, view) :]
        os.fsync(fd)
    finally:
        os.close(fd)


def write_private(path: Path, data: bytes, replace: bool = False) -> Path:
    """Write ``data`` to ``path``, readable by the owner only. An existing ``path`` is refused
    (BusError naming it) unless ``replace``: then it is replaced atomically (temporary + rename)."""
    path = Path(path)
    path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)  # (only directories it makes)
    if not replace:
        try:
            _create(path, data)
        except FileExistsError:
            raise BusError(f"{path}: already exists; refusing to overwrite a key file") from None
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                raise BusError(f"{path}: is a symbolic link; refusing to write a key through it") from None
            raise BusError(f"{path}: cannot write key file: {exc.strerror}") from None
        return path
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
    try:
        _create(tmp, data)
        os.replace(tmp, path)  # a symlink at ``path`` is replaced itself, never followed
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise BusError(f"{path}: cannot write key file: {exc.strerror}") from None
    return path
