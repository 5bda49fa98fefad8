"""The failures the partner knows, each with the exit code of the project's contract
(0 success, 1 internal, 2 bad input, 3 partner or protocol failure, 4 numerical failure)."""


class CosimError(Exception):
    exit_code = 1


class InputError(CosimError):
    """Bad scene, mesh or command line: the message names the file, key or entity."""

    exit_code = 2


class PartnerError(CosimError):
    """The partner or the channel failed: timeout, lost connection, protocol error, abort."""

    exit_code = 3


class ProtocolError(PartnerError):
    """A received message broke a rule: names the field, what was expected and what came."""

    def __init__(self, field: str, expected: str, received: str, context: str = ""):
        text = f"protocol error in {field}: expected {expected}, received {received}"  # as the C++
        super().__init__(text + (f" ({context})" if context else ""))  # sides word it
        self.field = field


class PartnerAborted(PartnerError):
    pass


class NumericalError(CosimError):
    """Our own numbers went wrong (a non-finite temperature)."""

    exit_code = 4


class InternalError(CosimError):
    exit_code = 1
