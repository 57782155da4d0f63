"""The one error type that reaches a user as a single line and exit code 2.

Every package raises a subclass of :class:`InputError` for bad input (a
file, a field, a device) with a message that says where and what to do;
the command line prints it and exits 2.  Anything else is a bug.
"""


class InputError(Exception):
    """Bad input from the user; ``str(err)`` is the whole one-line message."""

    exit_code = 2
