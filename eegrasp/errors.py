"""One exception type per failure class, each with its exit code and a one-line message.

The CLI catches `EegraspError`, prints `eegrasp: error: <message>` on stderr and exits with
`exit_code`; nothing below the CLI prints or exits.
"""

from __future__ import annotations


class EegraspError(Exception):
    """Base class: a failure with a one-line, user-facing message and a documented exit code."""

    exit_code: int = 1

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = " ".join(str(message).split())


class InputError(EegraspError):
    """Invalid input or usage; nothing was done (exit 2).

    Build messages with `InputError.at(file, place, problem, fix)` so every one names the file,
    the place in it and the fix.
    """

    exit_code = 2

    @classmethod
    def at(cls, file: object, place: str | None, problem: str, fix: str | None = None) -> InputError:
        where = str(file) if file is not None else "<input>"
        if place:
            where += f": {place}"
        msg = f"{where}: {problem}"
        if fix:
            msg += f" (fix: {fix})"
        return cls(msg)


class PortError(EegraspError):
    """The serial port cannot be opened: missing, busy or no permission (exit 3)."""

    exit_code = 3


class HandshakeError(EegraspError):
    """Handshake failed or the device identity does not match (exit 4)."""

    exit_code = 4


class LinkError(EegraspError):
    """The link to the device was lost or became unreliable (exit 5)."""

    exit_code = 5


class DeviceFaultError(EegraspError):
    """The device reported a hardware fault (exit 6)."""

    exit_code = 6


class DeviceResetError(EegraspError):
    """The device rebooted during the run (exit 7)."""

    exit_code = 7


class JobsFailedError(EegraspError):
    """`eegrasp dataset` finished, but some jobs failed on their input (exit 8); the rest is written."""

    exit_code = 8


class Interrupted(EegraspError):  # noqa: N818 - the name users read
    """The user interrupted the run with Ctrl-C (exit 130)."""

    exit_code = 130


class Terminated(Interrupted):
    """The run was stopped by SIGTERM (exit 143 = 128 + 15); handled like Ctrl-C: STOP, log closed."""

    exit_code = 143


EXIT_CODES: dict[int, str] = {
    0: "success",
    1: "internal error (a bug: please report it with the log)",
    2: "invalid input or usage; nothing was done",
    3: "serial port cannot be opened (missing, busy, permission)",
    4: "handshake failed or device identity mismatch",
    5: "link to the device lost or unreliable",
    6: "device fault",
    7: "device reset during the run",
    8: "dataset: some jobs failed (recorded in the manifest; the others are written)",
    130: "interrupted (Ctrl-C)",
    143: "terminated (SIGTERM); the hand was told STOP",
}
