"""FMUs the tests build for themselves (generic-master tests), with `hht build`'s machinery."""
