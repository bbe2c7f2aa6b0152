"""The single place the smc version is written down."""

__version__ = "0.1.0"
