"""pycal: calibrate bonded-particle (DEM) microparameters of concrete from a Brazilian test."""

__version__ = "0.1.0"
