# Exploratory config for the multi-manipulator models (issue 7): the defaults with eps = 0.05
# instead of 1e-3 in V = ReHU(C(F(x)) - C(F(x_e))) + eps d(x, x_e)^2.
#
#   python experiments/manytasks.py multi --ks 9 --seeds 0 \
#       --config training/configs/manytasks-eps0.05.yaml --out OUT.csv --models DIR
#   snmode sweep DIR/manytasks-multi-9-s0.npz --starts 20 --max-steps 50000
#
# Measured 2026-12-16 (2-core machine, load ~2): RMSE 0.2434 on multi:9 (eps 1e-3: 0.2424),
# 242 s. The field sweep from 20 starts: 2 converged (183-193 s of model time), 18 spent the
# 50,000-step budget with V falling at >= 0.98 alpha and no rise of V; 343 s of wall time.
# With eps 1e-3 the same sweep reached t = 1.2 of the 275 s horizon in 4 minutes (the stiff
# layer at the edge of the ReHU zone), so eps 0.05 is ~20x less stiff, not yet enough.
model: {eps: 0.05}
# The defaults before stage 4 (reproduce), pinned so that this file trains as it did
# when its model and rows were made: Euler throughout, raw inputs, learned first fragments.
method: euler
shooting_method: euler
standardize: none
pin_start: false
reproduce: {steps: 0}
lyapunov_projection: 1.0
lyapunov_keep_best: false
# the stride before it came from the demos (stride 0, training/config.py), pinned
stride: 10
