# SPDX-License-Identifier: GPL-2.0-only
"""Errors the user can fix (a bad argument, an unusable path, a folder that is not a run).

The CLI prints them as one line, ``tbbm <command>: <message>``, and exits with status 2;
any other exception is a bug and keeps its traceback.  ``UserError`` is a ``ValueError``, so
library callers that catch ``ValueError`` keep working.
"""

from __future__ import annotations


class UserError(ValueError):
    """A mistake in what was asked, not in tbbm: reported as one line."""
