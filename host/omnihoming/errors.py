"""The one error type the CLI catches: a message for the user and the exit status it implies."""

EXIT_OK = 0
EXIT_DEVICE = 1  # the board or the link failed: vanished, silent, mismatched, bad line
EXIT_BAD_INPUT = 2  # the user's input is wrong: a malformed file, an unknown place, a bad option
EXIT_NOT_ARRIVED = 3  # go / route stopped without arriving


class HomingError(Exception):
    """An error to report as ``homing: <message>`` with exit status ``status``; never a traceback."""

    status = EXIT_BAD_INPUT

    def __init__(self, message, status=None):
        super().__init__(message)
        if status is not None:
            self.status = status


class BadInput(HomingError):
    """The input (a file, a name, an option) cannot be used; exit status 2."""

    status = EXIT_BAD_INPUT


class DeviceError(HomingError):
    """The board or the link failed; exit status 1."""

    status = EXIT_DEVICE
