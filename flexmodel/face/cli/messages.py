"""CasADi's own warnings, once per run: a filter of ``sys.stderr`` while a command runs.

CasADi's C++ side writes its warnings (``casadi_warning``: ``CasADi - DATE TIME
WARNING("text") [file:line]``) through ``casadi::Logger::writeFun``, which its
Python binding sets to ``PySys_WriteStderr`` (``swig/casadi.i``, ``pythonlogger``):
they arrive at Python's ``sys.stderr`` in pieces (the prefix, the text, the
location), on the main thread.  (Off the main thread CasADi writes to file
descriptor 2 directly; no CLI command calls CasADi there.)  :class:`CasadiWarnings`
stands in for ``sys.stderr``: it gathers each such block, passes the CLI's
``show`` callback the warning's text (which prints each distinct text once per
run, as for Python's warnings), and writes everything else through unchanged.
"""

from __future__ import annotations

import io
import re
from collections.abc import Callable
from typing import TextIO

__all__ = ["CasadiWarnings"]

_PREFIX = "CasADi - "
#: A complete warning block: prefix (date, time), WARNING("text"), [where], newline.
_BLOCK = re.compile(r'CasADi - [^\n]*?WARNING\("(?P<text>.*?)"\) \[[^\]\n]*\]\n', re.S)
#: The first line of a warning block (its text may span lines).
_START = re.compile(r"CasADi - [^\n]*?WARNING\(")


class CasadiWarnings(io.TextIOBase):
    """A text stream that turns CasADi's warning blocks into ``show(text)`` calls.

    Parameters
    ----------
    stream : TextIO
        Where everything else goes (the ``sys.stderr`` it replaces).
    show : callable
        Called with the text of each warning block (one line: its newlines
        become spaces); it decides whether to print it.
    """

    def __init__(self, stream: TextIO, show: Callable[[str], None]) -> None:
        super().__init__()
        self._stream = stream
        self._show = show
        self._pending = ""

    def writable(self) -> bool:
        """Always True (a stream to write to).

        Returns
        -------
        bool
            True.
        """
        return True

    def isatty(self) -> bool:
        """Whether the stream it stands in for is a terminal (progress displays ask).

        Returns
        -------
        bool
            The wrapped stream's ``isatty()``.
        """
        return bool(self._stream.isatty())

    def fileno(self) -> int:
        """The wrapped stream's file descriptor.

        Returns
        -------
        int
            Its ``fileno()``.

        Raises
        ------
        OSError
            The wrapped stream has none (``io.UnsupportedOperation``).
        """
        return self._stream.fileno()

    @property
    def encoding(self) -> str:  # type: ignore[override]
        """The wrapped stream's encoding."""
        return getattr(self._stream, "encoding", None) or "utf-8"

    def write(self, s: str) -> int:
        """Pass ``s`` through, holding back (and then reporting) CasADi's warning blocks.

        Parameters
        ----------
        s : str
            The text written.

        Returns
        -------
        int
            ``len(s)``.
        """
        self._pending += s
        while self._pending:
            p = self._pending
            if p.startswith(_PREFIX):
                m = _BLOCK.match(p)
                if m:
                    self._show(" ".join(m["text"].split()))
                    self._pending = p[m.end() :]
                    continue
                first, newline, rest = p.partition("\n")
                if newline and not _START.match(first):  # another CasADi line: as it is
                    self._stream.write(first + newline)
                    self._pending = rest
                    continue
                break  # a warning block not complete yet
            if _PREFIX.startswith(p):
                break  # perhaps the start of a prefix
            j = p.find(_PREFIX, 1)
            self._stream.write(p if j < 0 else p[:j])
            self._pending = "" if j < 0 else p[j:]
        return len(s)

    def flush(self) -> None:
        """Write out whatever is held back (an incomplete block as it is) and flush.

        Returns
        -------
        None
        """
        if self._pending:
            self._stream.write(self._pending)
            self._pending = ""
        self._stream.flush()
