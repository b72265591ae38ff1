"""The learned model in torch: `snmode.SNMODE` (the base field, the Lyapunov function and the
stable field, trained by `training`) and `fused.StableField` (the field as one autograd node).
Importing this package imports torch; the deployed model needs only `snmode_drake.runtime`."""
