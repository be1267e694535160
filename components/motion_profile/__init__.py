"""MotionProfile component: the one source of the desired motion (q_rd of eq. 12 and the
scapula's rhythm), from the paper's profile or from a table of measured angles."""
