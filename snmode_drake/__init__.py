"""snmode_drake: provably stable robot motions on Riemannian manifolds (sNMODE), run in Drake."""

__version__ = "0.1.0"


def load_model(path, *, allow_unstable: bool = False):
    """Load a model file for evaluation with numpy (see `snmode_drake.runtime.load_model`)."""
    from snmode_drake.runtime import load_model as _load

    return _load(path, allow_unstable=allow_unstable)
