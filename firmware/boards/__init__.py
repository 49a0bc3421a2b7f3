"""Board wiring modules: one sub-package per board kind; only its hw module constructs hardware."""
