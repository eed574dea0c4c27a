"""Argument checks shared by every public entry, written once.

Each check converts a value and returns it, or raises the error class its
caller names (:mod:`uvms_pin.errors`) with the source, the field and the
value in the message. Nothing here guesses: a string, ``None``, a dict, a
boolean where a number is due, a wrong shape or a NaN is refused.

:func:`warn` issues a warning that points at the user's own line: its
``stacklevel`` is computed by walking out of this package, not fixed.
"""

from __future__ import annotations

import errno
import math
import os
import sys
import warnings
from numbers import Real
from pathlib import Path

import numpy as np

from .errors import StateError, UsageError

__all__ = [
    "TableReader",
    "boolean",
    "checked_finite",
    "choice",
    "figure_file",
    "integer",
    "keywords",
    "matrix",
    "number",
    "output_directory",
    "output_file",
    "replace_atomically",
    "samples",
    "string",
    "suggestion",
    "user_stacklevel",
    "vector",
    "warn",
    "write_error",
]

_PACKAGE = str(Path(__file__).resolve().parent)

_FLOAT, _UNIT_STRIDE = np.dtype(np.float64), (8,)


def _array(value, shape, *, field, source, error, what: str, finite: bool = True) -> np.ndarray:
    if value is None:
        raise error(f"is missing: expected {what}", source=source, field=field, value=value)
    if isinstance(value, (str, bytes, dict, set)):
        raise error(f"must be {what}, not {type(value).__name__}", source=source, field=field, value=value)
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise error(f"must be {what} ({exc})", source=source, field=field, value=value) from None
    if raw.dtype.kind not in "iuf":
        got = "booleans" if raw.dtype.kind == "b" else f"entries of type {raw.dtype}"
        raise error(f"must be {what}, not {got}", source=source, field=field, value=value)
    if raw.shape != tuple(shape):
        if raw.ndim == 1 and len(shape) == 1:
            raise error(f"has {raw.shape[0]} values, expected {shape[0]}", source=source, field=field, value=value)
        raise error(f"has shape {raw.shape}, expected {tuple(shape)}", source=source, field=field, value=value)
    array = np.array(raw, dtype=float)
    if finite and not np.all(np.isfinite(array)):
        raise error("has a NaN or infinite entry", source=source, field=field, value=value)
    return array


def vector(value, length: int, *, field: str, source: str, error=StateError) -> np.ndarray:
    """A finite float vector of ``length`` entries (a new array).

    Raises:
        error: None, a string, a dict, booleans, a wrong shape, or a NaN or
            infinite entry.
    """
    return _array(value, (length,), field=field, source=source, error=error, what=f"a vector of {length} numbers")


def plain_vector(value, length: int, *, field: str, source: str) -> np.ndarray:
    """``value`` itself if it is a C-contiguous float64 array of shape (length,), else :func:`vector`'s checked copy.

    The fast path of the hot calls: it reads no entry, so the compiled
    kernel the caller hands the array to must refuse a NaN itself.
    """
    if (
        type(value) is np.ndarray
        and value.dtype == _FLOAT
        and value.strides == _UNIT_STRIDE
        and value.shape == (length,)
    ):
        return value
    return vector(value, length, field=field, source=source)


def matrix(value, shape: tuple[int, int], *, field: str, source: str, error=StateError) -> np.ndarray:
    """A finite float matrix of ``shape`` (a new array)."""
    return _array(
        value, shape, field=field, source=source, error=error, what=f"a {shape[0]}x{shape[1]} matrix of numbers"
    )


def number(
    value, *, field: str, source: str, error=StateError, minimum=None, positive: bool = False, finite: bool = True
) -> float:
    """A real number (not a boolean, a string or None), checked against its bounds.

    Args:
        minimum: smallest allowed value (inclusive), if any.
        positive: require ``value > 0``.
        finite: refuse NaN and infinities (NaN is always refused).
    """
    if type(value) is float:  # the common case, without the slower ABC check below
        result = value
    elif isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise error(f"must be a number, not {type(value).__name__}", source=source, field=field, value=value)
    else:
        result = float(value)
    if math.isnan(result) or (finite and math.isinf(result)):
        raise error(
            "must be a finite number" if finite else "must be a number or +-inf, not NaN",
            source=source,
            field=field,
            value=value,
        )
    if positive and not result > 0:
        raise error("must be > 0", source=source, field=field, value=value)
    if minimum is not None and result < minimum:
        raise error(f"must be >= {minimum:g}", source=source, field=field, value=value)
    return result


def integer(value, *, field: str, source: str, error=StateError, minimum: int | None = None) -> int:
    """An integer (a bool or a float with a fraction is refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise error(f"must be an integer, not {type(value).__name__}", source=source, field=field, value=value)
    if minimum is not None and value < minimum:
        raise error(f"must be >= {minimum}", source=source, field=field, value=value)
    return int(value)


def boolean(value, *, field: str, source: str, error=StateError) -> bool:
    """True or False, nothing else (not 0, 1 or a string)."""
    if not isinstance(value, (bool, np.bool_)):
        raise error(f"must be true or false, not {type(value).__name__}", source=source, field=field, value=value)
    return bool(value)


def string(value, *, field: str, source: str, error=StateError, empty: bool = False) -> str:
    """A string (not None, a number or a list); a blank one only with ``empty``."""
    if not isinstance(value, str):
        raise error(f"must be a string, not {type(value).__name__}", source=source, field=field, value=value)
    if not empty and not value.strip():
        raise error("must not be empty", source=source, field=field, value=value)
    return value


def choice(value, options, *, field: str, source: str, error=StateError):
    """One of ``options``; a mistyped one is told the closest match."""
    if isinstance(value, str) and value in options:
        return value
    raise error(
        f"must be one of {', '.join(map(str, options))}{suggestion(value, options)}",
        source=source,
        field=field,
        value=value,
    )


def suggestion(value, options) -> str:
    """``"; did you mean 'x'?"`` with the option closest to ``value`` (difflib), or ``""``."""
    from difflib import get_close_matches

    close = get_close_matches(str(value), [str(o) for o in options], n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def output_file(path, *, field: str, source: str) -> Path:
    """A file that can be written: in a directory that exists and takes files, and not itself a directory.

    Raises:
        UsageError: not a path, a directory, or in a directory that is missing or read-only.
    """
    if not isinstance(path, (str, os.PathLike)) or not str(path).strip():
        raise UsageError("must be a file path", source=source, field=field, value=path)
    path = Path(path)
    if path.is_dir():
        raise UsageError("is a directory, not a file", source=source, field=field, value=str(path))
    folder = path.parent
    if not folder.is_dir():
        raise UsageError(
            f"is in {str(folder)!r}, which is not a directory", source=source, field=field, value=str(path)
        )
    if not os.access(folder, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise UsageError("cannot be written (no permission)", source=source, field=field, value=str(path))
    return path


def replace_atomically(path: Path, write):
    """``write(temporary)``, then the temporary file renamed to ``path`` (``os.replace``): a reader, or a
    crash, sees the old file or the new one, never half of one.

    The temporary file, ``.<name>.<pid>.tmp`` beside ``path``, is removed if the write fails.

    Raises:
        OSError: as ``write`` or the rename raised it (a full or read-only disk); ``path`` is unchanged.
    """
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write(temporary)
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)


def write_error(exc: OSError) -> str:
    """Why a write failed, in words: ``"the disk is full"``, ``"it is read-only"``, or the system's reason."""
    if exc.errno in (errno.ENOSPC, errno.EDQUOT):
        return "the disk is full"
    return "it is read-only" if exc.errno == errno.EROFS else str(exc.strerror or exc)


def output_directory(path, *, field: str, source: str, make: bool = True) -> Path:
    """A directory to write into, made (with its parents) if it does not exist.

    Args:
        make: False to check only that it could be made (a folder that exists, or an existing
            ancestor that takes new folders), so that a command that fails later leaves nothing.

    Raises:
        UsageError: not a path, an existing file, or a directory that cannot be made or written.
    """
    if not isinstance(path, (str, os.PathLike)) or not str(path).strip():
        raise UsageError("must be a directory path", source=source, field=field, value=path)
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UsageError("is a file, not a directory", source=source, field=field, value=str(path))
    if not make:
        ancestor = next(folder for folder in (path.absolute(), *path.absolute().parents) if folder.exists())
        if not ancestor.is_dir() or not os.access(ancestor, os.W_OK | os.X_OK):
            raise UsageError(
                f"cannot be made in {str(ancestor)!r} (not a writable directory)",
                source=source,
                field=field,
                value=str(path),
            )
        return path
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"cannot be made ({exc.strerror})", source=source, field=field, value=str(path)) from None
    if not os.access(path, os.W_OK):
        raise UsageError("cannot be written (no permission)", source=source, field=field, value=str(path))
    return path


#: The figure formats matplotlib's Agg backend writes, by suffix.
FIGURE_FORMATS = ("png", "pdf", "svg", "svgz", "eps", "ps", "jpg", "jpeg", "tif", "tiff", "webp", "pgf", "raw", "rgba")


def figure_file(path, *, field: str, source: str) -> Path:
    """A file a figure can be written to (:func:`output_file`) whose suffix names a format matplotlib writes.

    Raises:
        UsageError: as :func:`output_file`, or a suffix that is no figure format.
    """
    path = output_file(path, field=field, source=source)
    if path.suffix.lower().lstrip(".") not in FIGURE_FORMATS:
        raise UsageError(
            f"must end in a figure format: .{', .'.join(FIGURE_FORMATS[:4])}, ...",
            source=source,
            field=field,
            value=str(path),
        )
    return path


class TableReader:
    """Typed access to one table of a file (a TOML table), with errors that name the key.

    Every key of the table must be one of ``allowed``: an unknown key is an
    error that lists the allowed ones and suggests the closest.

    Args:
        source: the file (for messages).
        table: the table's contents.
        where: the table's dotted name (``"simulation"``), ``""`` for the top level.
        allowed: the keys it may hold.
        error: the error class to raise (:mod:`uvms_pin.errors`).
    """

    def __init__(self, source, table, where: str, allowed, error):
        self.source, self.table, self.where, self.error_class = source, table, where, error
        if not isinstance(table, dict):
            raise error("must be a table", source=source, field=where, value=table)
        for key in table:
            if key not in allowed:
                raise error(
                    f"is not a key here (keys: {', '.join(sorted(allowed))}){suggestion(key, sorted(allowed))}",
                    source=source,
                    field=self.key(key),
                    value=table[key],
                )

    def key(self, name: str) -> str:
        """The dotted name of ``name`` in this table."""
        return f"{self.where}.{name}" if self.where else name

    def error(self, name: str, reason: str):
        """The error for key ``name``, with its value."""
        return self.error_class(reason, source=self.source, field=self.key(name), value=self.table.get(name))

    def get(self, name, default=None, required=False):
        """The raw value of ``name``, or ``default`` (an error if it is ``required``)."""
        if name not in self.table:
            if required:
                raise self.error(name, "is required")
            return default
        return self.table[name]

    def number(self, name, default=None, required=False, positive=False) -> float:
        """A finite number (:func:`number`)."""
        return number(
            self.get(name, default, required),
            field=self.key(name),
            source=self.source,
            error=self.error_class,
            positive=positive,
        )

    def integer(self, name, default=None, required=False, minimum=None) -> int:
        """An integer (:func:`integer`)."""
        return integer(
            self.get(name, default, required),
            field=self.key(name),
            source=self.source,
            error=self.error_class,
            minimum=minimum,
        )

    def vector(self, name, length, default=None, required=False) -> np.ndarray:
        """A finite vector of ``length`` numbers (:func:`vector`)."""
        return vector(
            self.get(name, default, required), length, field=self.key(name), source=self.source, error=self.error_class
        )

    def boolean(self, name, default) -> bool:
        """True or False (:func:`boolean`)."""
        return boolean(self.get(name, default), field=self.key(name), source=self.source, error=self.error_class)

    def string(self, name, default=None, required=False, empty=False) -> str | None:
        """A string (:func:`string`); ``default`` (which may be None) if the key is absent."""
        if name not in self.table and not required:
            return default
        return string(
            self.get(name, default, required),
            field=self.key(name),
            source=self.source,
            error=self.error_class,
            empty=empty,
        )

    def choice(self, name, options, default) -> str:
        """One of ``options`` (:func:`choice`), ``default`` if absent."""
        return choice(
            self.get(name, default), options, field=self.key(name), source=self.source, error=self.error_class
        )


def user_stacklevel(skip: tuple[str, ...] = ()) -> int:
    """The ``stacklevel`` that makes a warning issued by the caller point at the
    first frame outside uvms-pin (and outside the directories ``skip``): the user's own call.

    ``skip`` lets a warning raised from a callback (a right-hand side that
    scipy calls) pass over the library that called it back.
    """
    prefixes = (_PACKAGE, *skip)
    frame, level = sys._getframe(1), 1
    while frame is not None and frame.f_code.co_filename.startswith(prefixes):
        frame, level = frame.f_back, level + 1
    return level


def warn(message: str, category=UserWarning, *, skip: tuple[str, ...] = ()):
    """``warnings.warn`` at the user's call (see :func:`user_stacklevel`)."""
    warnings.warn(message, category, stacklevel=user_stacklevel(skip))


def samples(value, shape: tuple[int, ...], *, field: str, source: str, error=StateError) -> np.ndarray:
    """A float array of ``shape`` (a new array) that may hold NaN or infinities: a run's
    recorded samples, which the caller reports on before it refuses a diverged run itself."""
    return _array(
        value,
        shape,
        field=field,
        source=source,
        error=error,
        what=f"an array of shape {tuple(shape)} of numbers",
        finite=False,
    )


def keywords(options, allowed, *, source: str, error=StateError) -> dict:
    """``options`` (a ``**options`` dict) if every key is in ``allowed``; an unknown one is an error
    that lists the allowed keywords and suggests the closest (not Python's raw ``TypeError``)."""
    allowed = list(allowed)
    for key, value in options.items():
        if key not in allowed:
            raise error(
                f"is not a keyword here (keywords: {', '.join(allowed) or 'none'}){suggestion(key, allowed)}",
                source=source,
                field=key,
                value=value,
            )
    return options


def checked_finite(result, where: str, what: str, **inputs):
    """``result`` (an array or a number) if every entry is finite; else a StateError naming the
    largest of ``inputs``, the state or force that made it overflow."""
    if math.isfinite(result) if isinstance(result, float) else np.isfinite(result).all():
        return result
    name, value = max(inputs.items(), key=lambda item: float(np.max(np.abs(item[1]))))
    raise StateError(
        f"is too large: {what} would not be finite (double precision ends near 1.8e308)",
        source=where,
        field=name,
        value=value,
    )
