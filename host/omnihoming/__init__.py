"""omnihoming host package: link, homing core, place library and the `homing` CLI."""

__version__ = "0.1.0"
