"""Errors a user can cause. They carry a message that names the file or field and what was expected;
the CLI prints it as one line and the server turns it into a 4xx answer."""


class UserError(Exception):
    """Bad input from a user: a malformed file, a wrong argument, an impossible request."""


class SceneError(UserError):
    """A scene that cannot be loaded: `file` and `field` say where, the message what was expected."""

    def __init__(self, file: str, field: str | None, message: str) -> None:
        self.file = file
        self.field = field
        self.detail = message
        where = f"{file}: {field}" if field else file
        super().__init__(f"{where}: {message}")


class UnknownNameError(UserError):
    """A name (strategy, planner, scene, preset) that is not in its registry."""

    def __init__(self, what: str, name: str, known: list[str]) -> None:
        self.what = what
        self.name = name
        self.known = known
        super().__init__(f"unknown {what} {name!r}; expected one of: {', '.join(sorted(known))}")
