"""Handlers for the ``homing`` commands: one module per command (or family of commands)."""
