"""ArmDynamics: the 6-DOF glenohumeral plant (paper §2.1, eqs. 1-4 and 6), no FMI inside."""
