"""imitlab's error types: one base, and a sibling for each kind of failure.

Every error imitlab raises on bad input is an :class:`ImitlabError`, and names what failed: the
file (and, where there is one, the line and the column), the option or the parameter.  The
command line prints any of them as one line and exits with code 2.  They are ``ValueError``\\ s,
so code that catches ``ValueError`` keeps working.

=====================  ==========================================================================
:class:`ConfigError`   a parameter of the imitation system is out of its range (imitlab.config)
:class:`FormatError`   a file or text is malformed: motion CSV, RCB, ASF/AMC/BVH, knowledge, model
:class:`DataError`     data is missing or does not hold what was asked (a folder, a labelled segment)
:class:`RetargetError` a human motion cannot be put on the robot as asked (too short, no period)
=====================  ==========================================================================

The format errors of each reader (``MotionFormatError``, ``RCBFormatError``, ``MocapFormatError``,
``KnowledgeError``, ``ModelError``) are :class:`FormatError`\\ s; none of the kinds is inside another.
"""

from __future__ import annotations

__all__ = ["ImitlabError", "ConfigError", "FormatError", "DataError", "RetargetError"]


class ImitlabError(ValueError):
    """Base of imitlab's errors.

    Parameters
    ----------
    message : str
        What is wrong, in one line.
    source, line, column : optional
        Where: the file (or ``<text>``), its line and its column; prefixed to the message.
    """

    def __init__(self, message, *, source=None, line=None, column=None):
        where = []
        if source is not None:
            where.append(str(source))
        if line is not None:
            where.append(f"line {line}")
        if column is not None:
            where.append(f"column {column}")
        super().__init__((": ".join([", ".join(where), str(message)])) if where else str(message))
        self.source, self.line, self.column = source, line, column


class ConfigError(ImitlabError):
    """A parameter of the imitation system (:class:`imitlab.config.ImitatorConfig`) is out of range."""


class FormatError(ImitlabError):
    """A file or text is malformed; the message names the file and, where known, the line and column."""


class DataError(ImitlabError):
    """Data is missing or does not hold what was asked: a folder, a file, a labelled segment."""


class RetargetError(ImitlabError):
    """A human motion cannot be retargeted or cut as asked (too short, no period, missing bones)."""
