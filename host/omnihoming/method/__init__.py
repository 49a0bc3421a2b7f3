"""The homing method: geometry (eq. 2.1), matching, fuzzification, exact fuzzy α-cut arithmetic,
fusion and the solver that chains them, the baselines, and the method's constants (``config``).
Pure computation on feature arrays: no link, no board, no files."""
