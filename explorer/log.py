"""The one package logger: every module logs through `explorer.log.logger` (or a child of it)."""

import logging

logger = logging.getLogger("explorer")


def get_logger(name: str) -> logging.Logger:
    """A child of the package logger, named after the module that asks."""
    return logger.getChild(name.removeprefix("explorer."))
