"""Entry scripts: benchmarks and training runs (``python -m train.<name>``)."""
