"""tipcli: tip growth of walled cells with the anisotropic-viscoplastic thin-shell model."""

__version__ = "0.1.0"
