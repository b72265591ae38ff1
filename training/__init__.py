"""Torch training of sNMODE models: the three-stage strategy, direct training, multiple
shooting, the Lyapunov stage, training configs and hyperparameter search.

Import rule: ``training`` may import ``snmode_drake`` and torch; nothing in ``snmode_drake``'s
runtime path, ``systems`` or ``diagrams`` imports ``training``. Its output is a model file that
the numpy runtime loads without torch.
"""
