"""User-facing errors: one clear line, no traceback."""


class ChuteflowError(Exception):
    """A mistake in the user's input or files; the CLI prints it as one line and exits non-zero."""


class ConfigError(ChuteflowError):
    """A configuration value that is not allowed: names the field, the value and what is allowed."""

    def __init__(self, field: str, value: object, allowed: str):
        self.field, self.value, self.allowed = field, value, allowed
        super().__init__(f"{field} = {value!r}: {allowed}")


class DiskFull(ChuteflowError):
    """A file could not be written for want of room (a full disk or quota): names the file and the free space.

    ``path`` is the file that was being written and ``free`` the free bytes left on its filesystem (None if
    unknown), for callers that react to it (a sweep that stops launching cases, a test).
    """

    def __init__(self, message: str, path: object = None, free: int | None = None):
        self.path, self.free = path, free
        super().__init__(message)
