r"""Output safety for the ``hhamr`` commands: outputs checked first, files written atomically.

Three promises, shared by ``hhamr run``, ``eval``, ``claims``, ``train`` and the benchmarks:

* **Outputs first.** :func:`check_output_file` and :func:`check_output_dir` are called for every
  output path before any episode or training step runs. They do what the real write will do
  (create the missing parent folders, create a temporary file with the writer's naming scheme
  in the target folder, write a byte to it and ``fsync`` it) and undo it, so a path under a
  regular file, an existing folder where a file is expected, a read-only or full file system or
  a name that is too long fails in well under a second with :class:`OutputError`, whose message
  names the option: ``--json out/m.json: cannot write in out: Permission denied; choose a
  writable path``. Our choice: probing by writing is the only check that sees what the kernel
  will say (``os.access`` ignores read-only mounts, quotas and, for root, permissions).
* **Atomic files.** :func:`atomic_path` yields a temporary file in the same folder as the final
  file (same suffix, so writers that choose a format by extension work), and when the block
  succeeds ``fsync``\ s it and renames it onto the final name with :func:`os.replace`; on any
  exception, ``KeyboardInterrupt`` included, the temporary file is removed and the final name is
  left as it was. So a file at its final name is always complete. :func:`write_text_atomic`,
  :func:`write_json_atomic`, :func:`write_csv_atomic`, :func:`write_yaml_atomic` and
  :func:`savefig_atomic` (matplotlib) are built on it. :func:`atomic_path` itself lives in
  :mod:`hhamr_arch.util.files`, shared with traces, diagrams and videos.
* **Ctrl-C keeps what finished.** :func:`watch_interrupts` notes a SIGINT even when it surfaces
  as another error (e.g. a broken pipe from an ``ffmpeg`` child that got the same Ctrl-C), so
  the commands can write the metrics of the finished episodes, marked as interrupted, and exit
  with :data:`EXIT_INTERRUPTED` (130, the shell's code for SIGINT).

Console messages go through :func:`print_error` / :func:`print_text`, which print text
verbatim: no rich markup (``[x, y]`` or ``[bold]`` in an error stays as it is), no emoji codes
(``:x:``), no highlighting.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import signal
import sys
import tempfile
import threading
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from hhamr_arch.util.files import atomic_path, is_special, move_into_place

__all__ = [
    "EXIT_INTERRUPTED",
    "InterruptWatch",
    "OutputError",
    "atomic_path",
    "check_output_dir",
    "check_output_file",
    "move_into_place",
    "print_error",
    "print_text",
    "savefig_atomic",
    "watch_interrupts",
    "write_csv_atomic",
    "write_json_atomic",
    "write_text_atomic",
    "write_yaml_atomic",
]

#: Exit status of a command stopped by Ctrl-C (128 + SIGINT, what shells report).
EXIT_INTERRUPTED = 130


class OutputError(ValueError):
    """An output path cannot be written; raised before any work is done.

    The message names the option and the path, says why and what to do.
    """


# ----------------------------------------------------------------------------------------------
# checks


def _fail(option: str, path: Path, why: str, fix: str = "choose a writable path") -> OutputError:
    return OutputError(f"{option} {path}: {why}; {fix}")


def _os_reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def _existing_ancestor(folder: Path) -> Path:
    """Return the nearest folder at or above ``folder`` that exists (a file: the caller checks)."""
    p = folder
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _probe(option: str, path: Path, folder: Path, name: str, suffix: str) -> None:
    """Create the missing folders down to ``folder``, write a probe file there, undo both."""
    anc = _existing_ancestor(folder)
    if not anc.is_dir():
        raise _fail(option, path, f"cannot write in {folder}: {anc} is a file, not a folder")
    created: list[Path] = []
    try:
        missing = []
        p = folder
        while p != anc:
            missing.append(p)
            p = p.parent
        for d in reversed(missing):
            d.mkdir()
            created.append(d)
        fd, probe = tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=suffix)
        try:
            os.write(fd, b"\0")
            os.fsync(fd)
        finally:
            os.close(fd)
            os.unlink(probe)
    except OSError as exc:
        raise _fail(option, path, f"cannot write in {folder}: {_os_reason(exc)}") from None
    finally:
        for d in reversed(created):
            with contextlib.suppress(OSError):
                d.rmdir()


def check_output_file(
    path: str | os.PathLike[str], option: str, *, suffixes: Sequence[str] | None = None
) -> Path:
    """Check that a file can be written at ``path``, before any work is done.

    Missing parent folders count as creatable if they can be created (they are created for
    the check and removed again). Nothing at ``path`` is touched.

    Args:
        path: The output file.
        option: How the user gave it (``"--json"``), named in the message.
        suffixes: Allowed suffixes (lower case, with the dot), if the format depends on it.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.

    Raises:
        OutputError: If ``path`` is a folder, a read-only file, has a wrong suffix, its parent
            is a file, or no file can be created in its folder (the OS's reason is given).

    """
    p = Path(path)
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise OutputError(
            f"{option} {p}: the file name must end in {' or '.join(suffixes)}, got "
            f"{p.suffix or 'no suffix'!r}"
        )
    if p.is_dir():
        example = p / (f"output{suffixes[0]}" if suffixes else "output.json")
        raise _fail(option, p, "is a folder, not a file", f"give a file name, e.g. {example}")
    if p.exists() and not os.access(p, os.W_OK):
        raise _fail(
            option, p, "the file exists and is read-only", "make it writable or choose another path"
        )
    if is_special(p):  # /dev/null, a named pipe: written in place (see atomic_path)
        return p
    _probe(option, p, p.parent, p.name, p.suffix)
    return p


def check_output_dir(path: str | os.PathLike[str], option: str) -> Path:
    """Check that files can be written into the folder ``path`` (created if missing).

    A missing folder is created for the check and removed again.

    Args:
        path: The output folder.
        option: How the user gave it (``"--trace"``), named in the message.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.

    Raises:
        OutputError: If ``path`` is a file or no file can be created in it.

    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise _fail(
            option, p, "is a file, not a folder", "give a folder (it is created if missing)"
        )
    _probe(option, p, p, "hhamr-output-check", ".tmp")
    return p


# ----------------------------------------------------------------------------------------------
# atomic writers


def write_text_atomic(path: str | os.PathLike[str], text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_path`); returns the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding=encoding)
    return Path(path)


def write_json_atomic(
    path: str | os.PathLike[str],
    obj: Any,
    *,
    indent: int | None = 2,
    allow_nan: bool = False,
    default: Callable[[Any], Any] | None = None,
) -> Path:
    """Write ``obj`` as JSON (with a final newline) atomically; returns the path.

    The text is rendered before the file is touched, so an unserialisable value leaves the old
    file intact. ``allow_nan=False`` (the default) writes strict JSON.
    """
    text = json.dumps(obj, indent=indent, allow_nan=allow_nan, default=default)
    return write_text_atomic(path, text + "\n")


def write_csv_atomic(
    path: str | os.PathLike[str],
    rows: Iterable[Mapping[str, Any]],
    fieldnames: Sequence[str],
) -> Path:
    r"""Write dict rows as CSV (``\n`` line ends, missing keys empty) atomically."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(fieldnames), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(dict(r))
    return write_text_atomic(path, buf.getvalue())


def write_yaml_atomic(path: str | os.PathLike[str], obj: Any, *, sort_keys: bool = False) -> Path:
    """Write ``obj`` as YAML (``yaml.safe_dump``) atomically; returns the path."""
    import yaml

    return write_text_atomic(path, yaml.safe_dump(obj, sort_keys=sort_keys))


def savefig_atomic(fig: Any, path: str | os.PathLike[str], **kwargs: Any) -> Path:
    """``fig.savefig(path, **kwargs)`` through a temporary file (format from the suffix)."""
    final = Path(path)
    kwargs.setdefault("format", final.suffix.lstrip(".").lower() or None)
    with atomic_path(final) as tmp:
        fig.savefig(tmp, **kwargs)
    return final


# ----------------------------------------------------------------------------------------------
# Ctrl-C


class InterruptWatch:
    """Whether a SIGINT arrived while :func:`watch_interrupts` was active.

    Attributes:
        hit: True once a SIGINT was received.

    """

    def __init__(self) -> None:
        self.hit = False

    def interrupted(self, exc: BaseException) -> bool:
        """Whether ``exc`` is (or was caused by) a Ctrl-C."""
        return self.hit or isinstance(exc, KeyboardInterrupt)


@contextlib.contextmanager
def watch_interrupts() -> Iterator[InterruptWatch]:
    """Note SIGINTs while the block runs; each still raises ``KeyboardInterrupt`` as usual.

    Use it around a rollout loop and decide with :meth:`InterruptWatch.interrupted` whether
    an exception means "the user pressed Ctrl-C" (then write what finished) or a real error.
    Outside the main thread (where Python cannot install handlers), or where SIGINT is ignored
    or handled outside Python, it only watches for ``KeyboardInterrupt``. The previous handler
    is restored at the end.
    """
    watch = InterruptWatch()
    if threading.current_thread() is not threading.main_thread():
        yield watch
        return
    previous = signal.getsignal(signal.SIGINT)
    if previous == signal.SIG_IGN or previous is None:  # Ctrl-C ignored (nohup, a C handler)
        yield watch
        return

    def handler(signum: int, frame: Any) -> None:
        watch.hit = True
        if callable(previous):
            previous(signum, frame)
        else:
            raise KeyboardInterrupt

    signal.signal(signal.SIGINT, handler)
    try:
        yield watch
    finally:
        signal.signal(signal.SIGINT, previous)


# ----------------------------------------------------------------------------------------------
# console messages, verbatim


#: Width of a table written to a file or a pipe (rich's default there is 80 columns, which wraps
#: the claims and metrics tables mid-cell in ``hhamr claims > claims.txt``).
FILE_WIDTH = 200


def stdout_console() -> Any:
    """Return the :class:`rich.console.Console` for results on stdout.

    At a terminal it takes the terminal's width; written to a file or a pipe it is
    :data:`FILE_WIDTH` wide (``COLUMNS`` in the environment still wins), so that a redirected
    table keeps one row per line.
    """
    from rich.console import Console

    if sys.stdout.isatty() or os.environ.get("COLUMNS"):
        return Console()
    return Console(width=FILE_WIDTH)


def print_text(console: Any, message: str, style: str | None = None) -> None:
    """Print ``message`` on a rich console exactly as it is (no markup, emoji or highlighting).

    Args:
        console: A :class:`rich.console.Console`.
        message: The text.
        style: Optional style of the whole line.

    """
    from rich.text import Text

    console.print(Text(str(message), style=style or ""), soft_wrap=True)


def print_error(console: Any, message: str, label: str = "error") -> None:
    """Print ``label: message`` with the label in bold red and the message verbatim.

    Args:
        console: A :class:`rich.console.Console` (usually ``Console(stderr=True)``).
        message: The error text, printed as it is (``[x, y]`` stays ``[x, y]``).
        label: The prefix (``"error"``, ``"warning"``, ``"interrupted"``).

    """
    from rich.text import Text

    console.print(Text.assemble((f"{label}:", "bold red"), " ", str(message)), soft_wrap=True)


#: The notice of :func:`first_run_notice`.
COMPILE_NOTICE = "compiling kernels (first run only, ~30 s)"


def kernels_cached() -> bool | None:
    """Return whether numba's on-disk cache holds the warehouse step kernel for this source.

    Reads the kernel's cache index only (a few kB; nothing is compiled): True when the index
    exists and matches the current source, False when numba will compile, None when it cannot
    tell (numba missing or its JIT off, where nothing compiles, or a numba whose cache layout
    differs).
    """
    from hhamr_arch.util.jit import compiled

    if not compiled():
        return None
    try:
        from hhamr_env.warehouse import _kernels as kernels

        cache_file = kernels.step_kernel._cache._cache_file  # type: ignore[attr-defined]
        return bool(cache_file._load_index())
    except Exception:  # a numba without this (private) layout: say nothing
        return None


def first_run_notice(stream: Any = None) -> bool:
    """Print :data:`COMPILE_NOTICE` on stderr when the kernels are not compiled yet.

    Our choice: a one-line notice, so that a first run's ~30-45 s of numba compilation before
    the first step (measured on a 2-core machine) does not look like a hang.

    Returns:
        Whether the notice was printed.

    """
    import sys

    if kernels_cached() is not False:
        return False
    print(COMPILE_NOTICE, file=stream or sys.stderr, flush=True)
    return True
