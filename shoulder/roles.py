"""The roles a shoulder scenario declares for its instances (`role:` in the scenario), by
which the application finds them in a scenario or a log."""
ARM, CONTACT, CONTROLLER, MOTION = "arm", "contact", "controller", "motion"


def require(roles: dict, needed, where) -> None:
    """ValueError naming the roles `where` (a scenario or a log) lacks."""
    missing = [role for role in needed if role not in roles]
    if missing:
        raise ValueError(f"{where}: no instance with role {', '.join(missing)} (declare "
                         f"`role: {missing[0]}` on its component in the scenario)")
