"""Drake Diagram builders: the offline Franka Panda model, controller wiring (differential IK),
the shelving scene, rollouts from perturbed starts, stability sweeps and Meshcat recording.

Import rule: ``diagrams`` may import ``systems`` and ``snmode_drake`` (and pydrake), never
``training`` and never torch.
"""
