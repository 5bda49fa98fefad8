"""Reading an input file whole, with an error that names it and what it was meant to be."""

from .errors import InputError


def read_text(file: str, what: str, encoding: str) -> str:
    try:
        with open(file, "rb") as stream:
            raw = stream.read()
    except OSError as error:
        raise InputError(f"{file}: cannot open the {what} ({error.strerror})") from None
    try:
        return raw.decode(encoding)
    except UnicodeDecodeError:
        raise InputError(f"{file}: the {what} is not {encoding.upper()} text") from None
