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
        where = f"{file}: {_one_line(field)}" if field else file
        super().__init__(f"{where}: {_one_line(message)}")


def _one_line(text: str, limit: int = 300) -> str:
    """`text` as one line of at most `limit` characters: a field name or value taken from a hostile file
    (a YAML key may hold newlines) must not break an error into lines, nor make it a page long."""
    flat = "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))
    return flat if len(flat) <= limit else flat[:limit - 3] + "..."


class UnknownNameError(UserError):
    """A name (strategy, planner, scene, preset) that is not in its registry."""

    def __init__(self, what: str, name: str, known: list[str]) -> None:
        self.what = what
        self.name = name
        self.known = known
        super().__init__(f"unknown {what} {name!r}; expected one of: {', '.join(sorted(known))}")
