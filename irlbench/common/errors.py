import difflib

"""The one exception type for bad user input: the CLI prints it as one line, exit code 2."""


class UserError(Exception):
    """Bad input from the user (unknown name, bad config, corrupt file). Message is one line."""


def did_you_mean(name: str, accepted: list[str]) -> str:
    """' (did you mean X?)' for the closest accepted name, or '' when none is close."""
    close = difflib.get_close_matches(name, accepted, n=1, cutoff=0.5)
    if not close:
        lowered = {a.lower(): a for a in accepted}
        close = difflib.get_close_matches(name.lower(), list(lowered), n=1, cutoff=0.5)
        close = [lowered[c] for c in close]
    return f" (did you mean {close[0]!r}?)" if close else ""


def one_line(exc: BaseException) -> str:
    """An exception as one line (type and message, inner newlines folded), for messages and status files."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if isinstance(exc, UserError) else f"{type(exc).__name__}: {text}"
