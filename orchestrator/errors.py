"""The base of every error that is the user's mistake: `hht` prints it in one line and
exits with status 2, without a traceback."""


class UserError(Exception):
    """A mistake in what the user asked for (scenario, log, component, FMU path)."""


class ScenarioError(UserError):
    """An invalid scenario, sweep or override: one line naming file, line and field."""
