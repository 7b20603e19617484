"""Experiments behind the ``train/`` scripts and the ``mjlumen`` command: tabular training, the paper protocol."""
