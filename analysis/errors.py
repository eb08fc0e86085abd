"""Exceptions raised by the analysis package."""


class AnalysisInputError(ValueError):
    """A run directory is missing, incomplete or malformed.

    The message names the culprit (file and, where relevant, key), e.g.
    ``fields.npz: missing key 'tau' in /path/to/run``. The command line prints it as
    one line on stderr and exits with status 2.
    """
