"""One rule for text that comes from outside the code — a file's name or metadata, a value of ``params.yaml``, a
field of a model folder — on its way into the book (MyST Markdown, then HTML) or onto a terminal: it is shown as
the characters it holds, never read as markup or as a control sequence.

- :func:`forceest.base.errors.visible` (beside the errors, whose messages it shows on a terminal): every control or
  invisible formatting character (C0, DEL, C1, the bidirectional overrides, zero-width characters) written as its
  Python escape (``\\x1b``, ``\\u202e``), so a terminal prints it instead of obeying it and a reader sees it.
- :func:`md_text`: :func:`visible`, then every ASCII punctuation character backslash-escaped (CommonMark's own
  escape: ``\\<`` is a literal ``<``), so no tag, code span, role, link, emphasis or math can start inside it.
- :func:`md_code`: :func:`visible`, shown as inline code: a code span whose backtick fence is longer than any run
  of backticks inside, so nothing inside can close it (inside a code span every character is literal, and the
  HTML writer escapes ``<`` and ``&``).
"""

from __future__ import annotations

import re
import string

from forceest.base.errors import visible

_PUNCTUATION = frozenset(string.punctuation)


def md_text(text: object) -> str:
    """``text`` as inert Markdown: it renders as exactly these characters, whatever they are."""
    return "".join("\\" + ch if ch in _PUNCTUATION else ch for ch in visible(text))


def md_code(text: object) -> str:
    """``text`` as an inline code span that nothing inside it can close."""
    s = visible(text)
    fence = "`" * (max((len(run) for run in re.findall(r"`+", s)), default=0) + 1)
    pad = " " if s.startswith(("`", " ")) or s.endswith(("`", " ")) else ""
    return f"{fence}{pad}{s}{pad}{fence}"
