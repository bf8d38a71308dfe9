"""User-facing errors: one clear line, no traceback."""


class ChuteflowError(Exception):
    """A mistake in the user's input or files; the CLI prints it as one line and exits non-zero."""


class ConfigError(ChuteflowError):
    """A configuration value that is not allowed: names the field, the value and what is allowed."""

    def __init__(self, field: str, value: object, allowed: str):
        self.field, self.value, self.allowed = field, value, allowed
        super().__init__(f"{field} = {value!r}: {allowed}")
