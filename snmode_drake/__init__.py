"""snmode_drake: provably stable robot motions on Riemannian manifolds (sNMODE), run in Drake."""

__version__ = "0.1.0"
