"""iropro-drake: interactive robot programming (iRoPro) on a simulated robot in Drake."""

__version__ = "0.1.0"
