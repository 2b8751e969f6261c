"""Patch sets, measurement sequencing, display models, gamut and reports.

Importing ``calib`` has no side effects; the command line (:func:`calib.cli.main`) sets
the BLAS thread count before numpy loads.
"""

__version__ = "0.1.0"
__all__ = ["__version__"]
