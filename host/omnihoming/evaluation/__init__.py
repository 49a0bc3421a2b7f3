"""Checking the method against the truth: generated scenes with known places, errors and their
summary, calibration of the method's constants, and the brute-force oracle of the fuzzy cuts."""
