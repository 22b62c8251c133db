"""Plain input and output helpers the library and the command line share.

JSON values (:func:`to_jsonable`), text files read as UTF-8 with one-line errors
(:func:`read_text`), single files written atomically (:func:`write_atomic`), and the
:class:`OutputPlan` of a command: every file it will write, checked before the work and
written all or none after it.
"""

from __future__ import annotations

import contextlib
import math
import os
import stat
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from pendolo.errors import InputError

__all__ = ["MAX_TEXT_BYTES", "OutputPlan", "check_input_file", "check_output_directory",
           "check_output_file", "decode_utf8", "read_text", "to_jsonable", "write_atomic"]

MAX_TEXT_BYTES = 50_000_000
"""Largest text file read (parameter and gain files, CSV logs): 50 MB."""

Writer = Callable[[Path], object]
"""Writes one output file at the path it is given (e.g. an animation encoder)."""


def to_jsonable(obj: Any) -> Any:
    """Convert numpy values and complex numbers (as ``[re, im]``) to plain JSON types."""
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, complex | np.complexfloating):
        return [to_jsonable(float(obj.real)), to_jsonable(float(obj.imag))]
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        value = float(obj)
        return value if math.isfinite(value) else None
    return obj


# ---------------------------------------------------------------- reading


def decode_utf8(raw: bytes, source: str | Path, *,
                error: type[InputError] = InputError) -> str:
    """``raw`` as UTF-8 text (a leading byte-order mark dropped), else one-line ``error``.

    Examples
    --------
    >>> decode_utf8(b"# caf\\xe9", "p.toml")
    Traceback (most recent call last):
    ...
    pendolo.errors.InputError: p.toml: not UTF-8 text (byte 0xe9 at offset 5)
    """
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{source}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset "
                    f"{exc.start})") from None
    return text.removeprefix("\ufeff")


def read_text(path: str | Path, *, what: str, error: type[InputError] = InputError,
              limit: int = MAX_TEXT_BYTES) -> str:
    """The UTF-8 text of a file; every failure is one line ``error("PATH: ...")``.

    Parameters
    ----------
    path : str or Path
        The file.
    what : str
        What the file is, for the messages (``"parameter file"``).
    error : type
        The :class:`~pendolo.errors.InputError` subclass raised.
    limit : int
        Largest size read [bytes]; a longer file (or a device such as ``/dev/zero``)
        is refused instead of filling the memory.
    """
    path = Path(path)
    check_input_file(path, what=what, error=error, limit=limit)
    try:
        with path.open("rb") as fh:
            raw = fh.read(limit + 1)
    except OSError as exc:
        raise error(f"{path}: cannot read {what} ({exc.strerror or exc})") from None
    if len(raw) > limit:
        raise error(f"{path}: larger than {limit / 1e6:g} MB, not a {what}")
    return decode_utf8(raw, path, error=error)


def check_input_file(path: str | Path, *, what: str, error: type[InputError] = InputError,
                     limit: int = MAX_TEXT_BYTES, option: str | None = None) -> None:
    """Reject, before reading it, an input that is missing, not a regular file (a
    directory, a device, a pipe that would block) or larger than ``limit`` bytes."""
    if not str(path):
        raise error(f"{option or what} must name a file, got ''")
    path = Path(path)
    try:
        st = os.stat(path)
    except OSError as exc:
        raise error(f"{path}: cannot read {what} ({exc.strerror or exc})") from None
    if stat.S_ISDIR(st.st_mode):
        raise error(f"{path}: cannot read {what} (Is a directory)")
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{path}: cannot read {what} (not a regular file)")
    if st.st_size > limit:
        raise error(f"{path}: larger than {limit / 1e6:g} MB, not a {what}")


# ---------------------------------------------------------------- checking outputs


def _stat(path: Path) -> os.stat_result | None:
    """``os.stat(path)``, or None when the path (or a directory on it) does not exist."""
    try:
        return os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        return None


def _fail(option: str, what: str, exc: OSError) -> InputError:
    return InputError(f"{option}: {what} ({exc.strerror or exc})")


def _existing_ancestor(option: str, directory: Path) -> tuple[Path, list[Path]]:
    """The nearest existing ancestor of ``directory`` and the missing ones below it."""
    missing: list[Path] = []
    d = directory
    while True:
        try:
            st = _stat(d)
        except OSError as exc:
            raise _fail(option, f"cannot use the directory {str(d)!r}", exc) from None
        if st is not None:
            if not stat.S_ISDIR(st.st_mode):
                raise InputError(f"{option}: {str(d)!r} is not a directory")
            return d, missing
        missing.insert(0, d)
        if d.parent == d:
            return d, missing
        d = d.parent


def _probe(option: str, directory: Path) -> None:
    """Create and remove a file in ``directory``: the only writability test root obeys."""
    try:
        fd, tmp = tempfile.mkstemp(dir=directory, prefix=".pendolo-probe-")
    except OSError as exc:
        raise _fail(option, f"cannot create files in directory {str(directory)!r}",
                    exc) from None
    os.close(fd)
    os.unlink(tmp)


def check_output_directory(option: str, directory: str | Path, *,
                           create: bool = False) -> list[Path]:
    """Check that files can be written in ``directory``; return the ones to create.

    With ``create``, missing directories are allowed when their nearest existing
    ancestor is a writable directory; they are returned (outermost first), not made.
    """
    directory = Path(directory)
    base, missing = _existing_ancestor(option, directory)
    if missing and not create:
        raise InputError(f"{option}: output directory {str(directory)!r} does not exist")
    _probe(option, base)
    return missing


def check_output_file(option: str, path: str | Path, *, suffixes: Sequence[str] = (),
                      create_dirs: bool = False) -> list[Path]:
    """Check an output path before the work; return the directories to create.

    The rules, each a one-line :class:`~pendolo.errors.InputError` naming ``option``:
    the path names a file (not empty, not ending in ``/``), ends in one of ``suffixes``
    (any case), is not an existing directory or special file, and its directory exists
    (or, with ``create_dirs``, can be created) and lets a file be created in it.
    """
    text = str(path)
    if not text or text.endswith(("/", os.sep)) or Path(text).name in ("", ".", ".."):
        raise InputError(f"{option} must name a file, got {text!r}")
    path = Path(text)
    if suffixes and path.suffix.lower() not in suffixes:
        kinds = " or ".join(suffixes)
        raise InputError(f"{option} must name a {kinds} file, got {text!r}")
    try:
        st = _stat(path)
    except OSError as exc:
        raise _fail(option, f"cannot use {text!r}", exc) from None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise InputError(f"{option}: {text!r} is a directory; name a file")
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise InputError(f"{option}: {text!r} exists and is not a regular file")
    return check_output_directory(option, path.parent, create=create_dirs)


# ---------------------------------------------------------------- writing


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _temp_beside(path: Path) -> Path:
    """An empty temporary file in ``path``'s directory, with ``path``'s suffix."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    return Path(tmp)


def _fill(tmp: Path, data: bytes | str | Writer) -> None:
    if callable(data):
        data(tmp)
    else:
        tmp.write_bytes(data.encode("utf-8") if isinstance(data, str) else data)
    os.chmod(tmp, 0o666 & ~_umask())        # mkstemp makes 0600; a file is for reading


def write_atomic(path: str | Path, data: bytes | str, *, option: str | None = None) -> Path:
    """Write a file all at once: a temporary file beside it, then a rename.

    A failure leaves any earlier file untouched and no partial file behind; it is an
    :class:`~pendolo.errors.InputError` naming ``option`` (or "output") and the path.
    """
    path = Path(path)
    name = option or "output"
    tmp: Path | None = None
    try:
        if _stat(path.parent) is None:
            raise InputError(f"{name}: output directory {str(path.parent)!r} does not exist")
        tmp = _temp_beside(path)
        _fill(tmp, data)
        os.replace(tmp, path)
    except OSError as exc:
        if tmp is not None:
            tmp.unlink(missing_ok=True)
        raise _fail(name, f"cannot write {str(path)!r}", exc) from None
    except BaseException:
        if tmp is not None:
            tmp.unlink(missing_ok=True)
        raise
    return path


class OutputPlan:
    """The files one command writes: declared and checked up front, written all or none.

    A command declares every output (:meth:`file`, :meth:`directory`) before its work,
    so a bad path fails at once; after the work it hands over what to write
    (:meth:`add`: text, bytes, or a function that writes the file at a path it is given)
    and calls :meth:`commit`. The commit first writes everything to temporary files
    beside the targets, then renames them into place: a failure in the first stage
    leaves nothing behind; one in the second (a race with another program) removes what
    this commit already renamed and the directories it made.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as where:
    ...     plan = OutputPlan()
    ...     csv = plan.file("--csv", pathlib.Path(where) / "run.csv", suffixes=(".csv",))
    ...     plan.add(csv, "t,x\\n0,0\\n")
    ...     print([p.name for p in plan.commit()])
    ['run.csv']
    """

    def __init__(self) -> None:
        self._owner: dict[str, str] = {}           # normalised path -> what it is
        self._options: dict[Path, str] = {}        # declared path -> option
        self._dirs: dict[Path, str] = {}           # to create at commit (outermost first)
        self._staged: list[tuple[str, Path, bytes | str | Writer]] = []

    def _claim(self, option: str, path: Path, what: str | None = None) -> None:
        key = os.path.normcase(os.path.realpath(path))
        other = self._owner.get(key)
        if other is not None:
            raise InputError(f"{option}: {str(path)!r} is also {other}")
        self._owner[key] = what or f"the output of {option}"

    def reads(self, option: str, value: str | Path | None) -> None:
        """Declare an input file, so that no output of this plan replaces it."""
        if value is not None and str(value) and Path(value).is_file():
            self._claim(option, Path(value), f"the input of {option}")

    def _want_dirs(self, option: str, dirs: list[Path]) -> None:
        for d in dirs:
            self._dirs.setdefault(d, option)

    def file(self, option: str, value: str | Path | None, *, suffixes: Sequence[str] = (),
             default: str | Path | None = None) -> Path | None:
        """Declare and check one output file; return its path (None if not asked for).

        ``default`` is used when ``value`` is None; a default's missing directories are
        created at commit, an explicit path's directory must exist.
        """
        given = value if value is not None else default
        if given is None:
            return None
        dirs = check_output_file(option, given, suffixes=suffixes, create_dirs=value is None)
        path = Path(given)
        self._claim(option, path)
        self._want_dirs(option, dirs)
        self._options[path] = option
        return path

    def directory(self, option: str, value: str | Path | None) -> Path | None:
        """Declare an output directory, created at commit if missing; return its path."""
        if value is None:
            return None
        path = Path(value)
        if not str(value):
            raise InputError(f"{option} must name a directory, got ''")
        try:
            st = _stat(path)
        except OSError as exc:
            raise _fail(option, f"cannot use {str(path)!r}", exc) from None
        if st is not None and not stat.S_ISDIR(st.st_mode):
            raise InputError(f"{option} must be a directory, got the file {str(path)!r}")
        self._want_dirs(option, check_output_directory(option, path, create=True))
        self._options[path] = option
        return path

    def add(self, path: Path, data: bytes | str | Writer, *, option: str | None = None) -> None:
        """Stage one file: a declared path, or a file in a declared directory."""
        owner = option or self._options.get(path) or self._options.get(path.parent)
        if owner is None:
            raise ValueError(f"{str(path)!r} was not declared in this output plan")
        if path not in self._options:
            self._claim(owner, path)
        self._staged.append((owner, path, data))

    def commit(self) -> list[Path]:
        """Write every staged file, all or none; return their paths in staging order."""
        made: list[Path] = []
        temps: list[tuple[str, Path, Path]] = []
        where = ("output", Path())                     # what is being written, for errors

        def undo(renamed: Sequence[Path] = ()) -> None:
            for _, _, tmp in temps:
                tmp.unlink(missing_ok=True)
            for done in renamed:
                done.unlink(missing_ok=True)
            for d in reversed(made):
                with contextlib.suppress(OSError):     # not empty: not ours alone
                    d.rmdir()

        try:
            for d, owner in self._dirs.items():
                where = (owner, d)
                if _stat(d) is None:
                    d.mkdir()
                    made.append(d)
            for owner, target, _ in self._staged:
                where = (owner, target)
                check_output_file(owner, target)      # still a file to replace, or none
            for owner, target, data in self._staged:
                where = (owner, target)
                temps.append((owner, target, _temp_beside(target)))
                _fill(temps[-1][2], data)
        except OSError as exc:
            undo()
            raise _fail(where[0], f"cannot write {str(where[1])!r}", exc) from None
        except BaseException:
            undo()
            raise
        renamed: list[Path] = []
        for option, target, tmp in temps:
            try:
                os.replace(tmp, target)
            except OSError as exc:
                undo(renamed)
                raise _fail(option, f"cannot write {str(target)!r}", exc) from None
            renamed.append(target)
        self._staged = []
        return renamed
