"""The project's error type: one clear line for the user, never a traceback."""

#: Unicode categories of the characters that end a line or drive a terminal (controls, line and
#: paragraph separators): written as escapes in an error line, refused in a name shown to users.
LINE_BREAKING_CATEGORIES = frozenset({"Cc", "Zl", "Zp"})


class LandmarkRLError(ValueError):
    """Bad input: a malformed map, model or file, an unknown name, or a bad parameter value.

    The message is a single line that names the file (and line, column) or the parameter and says
    what was expected. The CLI prints it as ``error: <message>`` and exits with status 2.
    """


class PomdpFileError(LandmarkRLError):
    """A ``.POMDP`` file is malformed: ``file:line:col: expected …, found …`` in one line."""
