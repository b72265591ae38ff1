"""What a model does, measured: `field_sweep` (the field alone from many starts) and its
report (`sweep_report`), `metrics` (RMSE, the separation floor) and `evaluate` (a model against
its demonstrations). numpy only; never imports torch."""
