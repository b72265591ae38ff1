# Run specs: the variants of the default recipe that experiments were run with, one per
# experiment, each the `--set` list over the per-manifold defaults of `training/config.py`
# (today's; a spec pins what an older default was). They replace the hand-named YAML files of
# training/configs/tuned/ (each spec reproduces its file's config exactly). Use one as
# `--config spec:NAME` in `python experiments/lasa.py` and `python experiments/manytasks.py`.
#   dataset: what it was made for (the report counts the configs tried per dataset from this
#            file and the `snmode tune` records in results/tune/)
#   sets:    the --set list
#   config_sha256: of the config the sets give today (`training.run_specs.config_digest`):
#            tests/training/test_run_specs.py fails if a change of a default changes it
#   note:    where it came from (the old file's header)
multi-2-exp-std-pin-retuned:
  dataset: multi:2
  manifold: R3xS3xR3xS3
  sets:
  - model.eps=0.5
  - model.rehu_d=1.0
  - method=euler
  - lyapunov_projection=1.0
  - lyapunov_keep_best=false
  - tangent.steps=418
  - tangent.lr=0.017375922662946377
  - shoot_g.steps=988
  - shoot_g.lr=0.0030447045004177954
  - shoot_g.shot_min=1
  - shoot_g.shot_max=12
  - shoot_g.lambda_ms=0.43881716694309264
  - lyapunov.steps=996
  - lyapunov.lr=0.006141758598342896
  - shoot_f.steps=2224
  - shoot_f.lr=0.0001983273455077899
  - shoot_f.shot_min=1
  - shoot_f.shot_max=23
  - shoot_f.lambda_ms=0.4655789238436418
  - reproduce.steps=0
  - stride=10
  config_sha256: 924f948a2de7a4c680fa8267b4c85662e66906f7d79451720556ae1aae89c537
  note: 'Best of 14 trials (trial 8, RMSE 0.0780) of a multi:2 study centred on the k = 3 config spec:multi-3-exp-std-pin-retuned2
    (trial 0, that config unchanged: 0.08142): snmode tune --dataset multi:2 --root ../shared/data/robottasks9
    --solver exp --config spec:multi-3-exp-std-pin-retuned2 --trials 30 --timeout T --max-time-per-trial
    600 --sampler-seed S --out FILE 2026-12-18 at 4a047da, two processes (S = 0 and 1000) on the 2-core
    machine, stopped by SIGTERM after 20 minutes (the two running trials marked failed); record, rewritten
    with --trials 0: results/tune/multi-2-exp-retuned2.tune.json. Row: python experiments/manytasks.py
    multi --ks 2 --config spec:multi-2-exp-std-pin-retuned --out results/manytasks-retuned-4.csv'
multi-2-exp-wide:
  dataset: multi:2
  manifold: R3xS3xR3xS3
  sets:
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - model.eps=0.5
  - model.rehu_d=1.0
  - method=euler
  - lyapunov_projection=1.0
  - lyapunov_keep_best=false
  - tangent.steps=418
  - tangent.lr=0.017375922662946377
  - shoot_g.steps=2964
  - shoot_g.lr=0.0030447045004177954
  - shoot_g.shot_min=1
  - shoot_g.shot_max=12
  - shoot_g.lambda_ms=0.43881716694309264
  - lyapunov.steps=996
  - lyapunov.lr=0.006141758598342896
  - shoot_f.steps=4448
  - shoot_f.lr=0.0001983273455077899
  - shoot_f.shot_min=1
  - shoot_f.shot_max=23
  - shoot_f.lambda_ms=0.4655789238436418
  - reproduce.steps=0
  - stride=10
  config_sha256: 47d1be5dba0eebe6b153f00ba67756e72ab89be8fc0dab3a18d0a24ae031c3eb
  note: 'spec:multi-2-exp-std-pin-retuned (a study''s best for k = 2, 0.0780) with its networks widened
    from 64 to 128 units (model.hidden, feature_hidden, icnn_hidden), 3 times its shoot_g steps (988 ->
    2964) and 2 times its shoot_f steps (2224 -> 4448); nothing else changed, not tuned. Why: with 64
    units, g alone fitted the demos to 0.09005 after stage 1b (f 0.0908 after stage 2, final 0.07801),
    no better than the final f, so the stability projection was not what held k = 2 back; with this config
    g is at 0.05405 after stage 1b (f 0.05955 after stage 2, final 0.03036). Both from the "RMSE at the
    end of each stage" line of `snmode train --dataset multi:2 --root ../shared/data/robottasks9 --config
    CONFIG --out M.npz`, CONFIG the retuned config and this one (2026-12-18). Row: python experiments/manytasks.py
    multi --ks 2 --config spec:multi-2-exp-wide --out results/manytasks-wide.csv'
multi-3-exp-std-pin-retuned:
  dataset: multi:3
  manifold: R3xS3xR3xS3xR3xS3
  sets:
  - model.eps=0.5
  - model.rehu_d=1.0
  - method=euler
  - lyapunov_projection=1.0
  - lyapunov_keep_best=false
  - tangent.steps=828
  - tangent.lr=0.012955907176551675
  - shoot_g.steps=520
  - shoot_g.lr=0.007673654090712416
  - shoot_g.shot_min=2
  - shoot_g.shot_max=23
  - shoot_g.lambda_ms=0.22149084923083048
  - lyapunov.steps=617
  - lyapunov.lr=0.012127947790724333
  - shoot_f.steps=958
  - shoot_f.lr=0.00033625062223381776
  - shoot_f.shot_min=9
  - shoot_f.shot_max=50
  - shoot_f.lambda_ms=4.071802695348416
  - reproduce.steps=0
  - stride=10
  config_sha256: 1439be608dbdfcd9cdcf60e3578b610073f49db2a01110d95d0034cc945bc926
  note: 'Best of 24 trials (trial 21, RMSE 0.1267) of snmode tune --dataset multi:3 --root ../shared/data/robottasks9
    --solver exp --config spec:multi-4-exp-std-pin --trials T --timeout S --max-time-per-trial 600 --out
    FILE run twice on 2026-12-17 (15 trials at d230dd7 with --trials 16 --timeout 2900, then resumed at
    4bfcd5e with --trials 12 --timeout 1500), beside an SPD study on the 2-core machine; record in results/tune/multi-3-exp-std-pin.tune.json
    (trial 0, the base config: 0.1362; the paper: 0.12). Row: python experiments/manytasks.py multi --ks
    3 --config spec:multi-3-exp-std-pin-retuned --force --out results/manytasks-retuned.csv The study
    went on past trial 23: its record now names trial 55, kept in spec:multi-3-exp-std-pin-retuned2.'
multi-3-exp-std-pin-retuned2:
  dataset: multi:3
  manifold: R3xS3xR3xS3xR3xS3
  sets:
  - model.eps=0.5
  - model.rehu_d=1.0
  - method=euler
  - lyapunov_projection=1.0
  - lyapunov_keep_best=false
  - tangent.steps=769
  - tangent.lr=0.00699335352548574
  - shoot_g.steps=780
  - shoot_g.lr=0.0014125756586774816
  - shoot_g.shot_min=3
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=1.026660628155854
  - lyapunov.steps=904
  - lyapunov.lr=0.01150459144925129
  - shoot_f.steps=1130
  - shoot_f.lr=0.000263135578083964
  - shoot_f.shot_min=3
  - shoot_f.shot_max=40
  - shoot_f.lambda_ms=2.2150027837440414
  - reproduce.steps=0
  - stride=10
  config_sha256: 8bf63d6cf43c5b6e98be7ba1833925e06a4b63ab543623b3e328ae15f1fdceba
  note: 'Best trial (55, RMSE 0.1162) of the study that gave spec:multi-3-exp-std-pin-retuned (trial 21,
    0.1267), resumed a third time: snmode tune --dataset multi:3 --root ../shared/data/robottasks9 --solver
    exp --config spec:multi-4-exp-std-pin --trials 40 --timeout 6000 --max-time-per-trial 600 --sampler-seed
    S --out FILE 2026-12-17 at 9b65537, two processes sharing the study (S = 0 and 1000) on the 2-core
    machine, stopped by SIGTERM after 70 minutes once a trial was under the paper''s 0.12. Record: results/tune/multi-3-exp-std-pin.tune.json,
    rewritten from the study by the same command with --trials 0 (2026-12-17, at 37bc48a): 63 trials,
    61 complete, 2 failed (running when SIGTERM killed the processes, before snmode tune handled it in
    e7248aa). Row: python experiments/manytasks.py multi --ks 3 --config spec:multi-3-exp-std-pin-retuned2
    --out results/manytasks-retuned-2.csv Row on multi:2 (k = 2 with this k = 3 config): python experiments/manytasks.py
    multi --ks 2 --config spec:multi-3-exp-std-pin-retuned2 --out results/manytasks-retuned-3.csv'
multi-4-exp-std-pin:
  dataset: multi:4
  manifold: R3xS3xR3xS3xR3xS3xR3xS3
  sets:
  - model.eps=0.5
  - model.rehu_d=1.0
  - method=euler
  - lyapunov_projection=1.0
  - lyapunov_keep_best=false
  - tangent.steps=539
  - tangent.lr=0.012520653814999465
  - shoot_g.steps=425
  - shoot_g.lr=0.004815573400076287
  - shoot_g.shot_min=5
  - shoot_g.shot_max=36
  - shoot_g.lambda_ms=0.7501954443620124
  - lyapunov.steps=571
  - lyapunov.lr=0.018224988220277075
  - shoot_f.steps=599
  - shoot_f.lr=0.0005846326121643416
  - shoot_f.shot_min=12
  - shoot_f.shot_max=72
  - shoot_f.lambda_ms=7.098936257405906
  - reproduce.steps=0
  - stride=10
  config_sha256: 0bdca7457571a53b89644b97b9cc57a0ab5a28ae7c2d57051f8d046d62664206
  note: 'spec:multi-4-exp (its header: how snmode tune found it on multi:4) with standardize: scalar and
    pin_start: true added, not retuned (2026-12-17). Used for python experiments/manytasks.py multi --ks
    9,7,4,3 --config spec:multi-4-exp-std-pin --out results/manytasks-std-a.csv python experiments/manytasks.py
    multi --ks 8,6,5,2 --config spec:multi-4-exp-std-pin --out results/manytasks-std-b.csv (two processes
    side by side on the 2-core machine).'
multi-4-exp:
  dataset: multi:4
  manifold: R3xS3xR3xS3xR3xS3xR3xS3
  sets:
  - model.eps=0.5
  - model.rehu_d=1.0
  - method=euler
  - lyapunov_projection=1.0
  - lyapunov_keep_best=false
  - standardize=none
  - pin_start=false
  - tangent.steps=539
  - tangent.lr=0.012520653814999465
  - shoot_g.steps=425
  - shoot_g.lr=0.004815573400076287
  - shoot_g.shot_min=5
  - shoot_g.shot_max=36
  - shoot_g.lambda_ms=0.7501954443620124
  - lyapunov.steps=571
  - lyapunov.lr=0.018224988220277075
  - shoot_f.steps=599
  - shoot_f.lr=0.0005846326121643416
  - shoot_f.shot_min=12
  - shoot_f.shot_max=72
  - shoot_f.lambda_ms=7.098936257405906
  - reproduce.steps=0
  - stride=10
  config_sha256: 26e8609169136d6e12d7960f6a58cb61570ba9b2423cabc0c1d61f729ad03ea9
  note: 'Best of 12 trials of snmode tune --dataset multi:4 --root ../shared/data/robottasks9 --solver
    exp --config training/configs/manytasks-stable.yaml --trials 12 --timeout 1800 --out FILE 2026-12-16
    (the search centred on manytasks-stable.yaml: eps 0.5, rehu_d 1.0); record in results/tune/multi-4-exp.tune.json.
    RMSE 0.1795 on multi:4 (manytasks-stable.yaml: 0.1971, the default config: 0.2018; the paper: 0.19).
    The same search on multi:5 (10 trials, same command with multi:5 and --trials 10 --timeout 1700; results/tune/multi-5-exp.tune.json)
    found the same parameters best (its trial 0, same sampler seed): 0.1939 (paper 0.21). Used for every
    k; its rows came from two runs, k = 4, 2, 3 and then k = 5 to 9: python experiments/manytasks.py multi
    --ks 4,2,3 --config spec:multi-4-exp --out results/manytasks-tuned.csv python experiments/manytasks.py
    multi --ks 5,6,7,8,9 --config spec:multi-4-exp --out results/manytasks-tuned.csv'
rlasa2-s3-GShape-legible-exp:
  dataset: rlasa2-s3:GShape:legible
  manifold: S3
  sets:
  - model.hidden=64
  - model.centered=false
  - method=euler
  - lyapunov_projection=1.0
  - lyapunov_keep_best=false
  - standardize=none
  - pin_start=false
  - tangent.steps=539
  - tangent.lr=0.012520653814999465
  - shoot_g.steps=425
  - shoot_g.lr=0.004815573400076287
  - shoot_g.shot_min=5
  - shoot_g.shot_max=36
  - shoot_g.lambda_ms=0.7501954443620124
  - lyapunov.steps=571
  - lyapunov.lr=0.018224988220277075
  - shoot_f.steps=599
  - shoot_f.lr=0.0005846326121643416
  - shoot_f.shot_min=12
  - shoot_f.shot_max=72
  - shoot_f.lambda_ms=7.098936257405906
  - reproduce.steps=0
  - stride=10
  config_sha256: e2ada91868de84c051384bf075109e8edc7b7770d5255ffd4ea251eae3d956ad
  note: 'Best of 15 trials of snmode tune --dataset rlasa2-s3:GShape:legible --solver exp --trials 16
    --timeout 600 --out FILE 2026-12-16; record in results/tune/rlasa2-s3-GShape-legible-exp.tune.json.
    RMSE 0.1052 (the default config: 0.112). Row: python experiments/lasa.py comparison --families rlasa2-s3:legible
    --only GShape --solvers exp --config spec:rlasa2-s3-GShape-legible-exp --out results/tuned.csv Fine-tuned
    for 600 steps on the reproduction loss after training (RMSE 0.1056 -> 0.05192), its row: python experiments/lasa.py
    comparison --families rlasa2-s3:legible --only GShape --solvers exp --config spec:rlasa2-s3-GShape-legible-exp
    --fine-tune 600 --out results/finetune-tuned-s3.csv'
rlasa2-s3-Multi_Models_4-legible-ts:
  dataset: rlasa2-s3:Multi_Models_4:legible
  manifold: S3
  sets:
  - model.hidden=64
  - model.centered=false
  - solver=ts
  - method=euler
  - lyapunov_projection=1.0
  - lyapunov_keep_best=false
  - standardize=none
  - pin_start=false
  - tangent.steps=251
  - tangent.lr=0.01636253628652311
  - shoot_g.steps=279
  - shoot_g.lr=0.0037010255764848817
  - shoot_g.shot_min=6
  - shoot_g.shot_max=61
  - shoot_g.lambda_ms=0.1641390823577662
  - lyapunov.steps=298
  - lyapunov.lr=0.014324015491894857
  - shoot_f.steps=215
  - shoot_f.lr=0.001879106960464918
  - shoot_f.shot_min=14
  - shoot_f.shot_max=96
  - shoot_f.lambda_ms=8.9198811562335
  - reproduce.steps=0
  - stride=10
  config_sha256: 83d6e8472fcf78a58e156a080e2bd35be1b40542c85e03e22b8760120dc7ebb2
  note: 'Best of 59 trials of snmode tune --dataset rlasa2-s3:Multi_Models_4:legible --solver ts --trials
    12 --timeout 900 --out FILE (then the same with --trials 25, and --trials 30 --timeout 540, resuming
    the study), 2026-12-16; record in results/tune/rlasa2-s3-Multi_Models_4-legible-ts.tune.json. RMSE
    0.0848 (the default config: 0.149). Row: python experiments/lasa.py comparison --families rlasa2-s3:legible
    --only Multi_Models_4 --solvers ts --config spec:rlasa2-s3-Multi_Models_4-legible-ts --force --out
    results/tuned.csv Fine-tuned for 600 steps on the reproduction loss after training (RMSE 0.08479 ->
    0.03159), its row: python experiments/lasa.py comparison --families rlasa2-s3:legible --only Multi_Models_4
    --solvers ts --config spec:rlasa2-s3-Multi_Models_4-legible-ts --fine-tune 600 --out results/finetune-tuned-s3.csv'
rlasa2-s3-WShape-legible-exp:
  dataset: rlasa2-s3:WShape:legible
  manifold: S3
  sets:
  - model.hidden=64
  - model.centered=false
  - method=euler
  - lyapunov_projection=1.0
  - lyapunov_keep_best=false
  - standardize=none
  - pin_start=false
  - tangent.steps=601
  - tangent.lr=0.061690065916539395
  - shoot_g.steps=285
  - shoot_g.lr=0.00451105148176139
  - shoot_g.shot_min=11
  - shoot_g.shot_max=53
  - shoot_g.lambda_ms=0.184994980751611
  - lyapunov.steps=341
  - lyapunov.lr=0.006253884756150433
  - shoot_f.steps=587
  - shoot_f.lr=0.0011842701902524174
  - shoot_f.shot_min=7
  - shoot_f.shot_max=57
  - shoot_f.lambda_ms=0.2245970813408307
  - reproduce.steps=0
  - stride=10
  config_sha256: 4999e5571008bbc19e165122090f268462163d8e27288001480572a674dca19f
  note: 'Best of 50 trials of snmode tune --dataset rlasa2-s3:WShape:legible --solver exp --trials 12
    --timeout 900 --out FILE (then the same with --trials 20 --timeout 840 and --trials 30 --timeout 540,
    resuming the study), 2026-12-16; record in results/tune/rlasa2-s3-WShape-legible-exp.tune.json. RMSE
    0.0564 (the default config: 0.0795). Row: python experiments/lasa.py comparison --families rlasa2-s3:legible
    --only WShape --solvers exp --config spec:rlasa2-s3-WShape-legible-exp --force --out results/tuned.csv
    Fine-tuned for 600 steps on the reproduction loss after training (RMSE 0.05733 -> 0.04055), its row:
    python experiments/lasa.py comparison --families rlasa2-s3:legible --only WShape --solvers exp --config
    spec:rlasa2-s3-WShape-legible-exp --fine-tune 600 --out results/finetune-tuned-s3.csv'
rlasa2-spd-CShape-ambient-ts-pin:
  dataset: rlasa2-spd:CShape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - standardize=none
  - tangent.steps=383
  - tangent.lr=0.015376167821516105
  - shoot_g.steps=265
  - shoot_g.lr=0.0009711418897235379
  - shoot_g.shot_min=2
  - shoot_g.shot_max=21
  - shoot_g.lambda_ms=0.47663152482004534
  - lyapunov.steps=303
  - lyapunov.lr=0.0011699934498637236
  - shoot_f.steps=541
  - shoot_f.lr=0.0001596341613086509
  - shoot_f.shot_min=19
  - shoot_f.shot_max=65
  - shoot_f.lambda_ms=0.21775508091330406
  - reproduce.steps=0
  - stride=10
  config_sha256: c7a0182a026f9f3ca6f7b9c03ca71c3c3c9376bb430f9e57d241350b7b940142
  note: 'spec:rlasa2-spd-CShape-ambient-ts (its header: how snmode tune found it) with pin_start: true
    added, not retuned (2026-12-17). Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only CShape --solvers ts --config spec:rlasa2-spd-CShape-ambient-ts-pin --out results/tuned-spd-pin.csv'
rlasa2-spd-CShape-ambient-ts-std-pin-retuned:
  dataset: rlasa2-spd:CShape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - tangent.steps=320
  - tangent.lr=0.008607261138087872
  - shoot_g.steps=147
  - shoot_g.lr=0.0012539576425162362
  - shoot_g.shot_min=1
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.06529511753188609
  - lyapunov.steps=174
  - lyapunov.lr=0.0005305714018836135
  - shoot_f.steps=657
  - shoot_f.lr=0.00020787312312133124
  - shoot_f.shot_min=33
  - shoot_f.shot_max=89
  - shoot_f.lambda_ms=0.04669099507897425
  - reproduce.steps=0
  - stride=10
  config_sha256: 80ec57507b1297d315a11f74e3506291f0d76ce6516831f5742a2ed086193a9c
  note: 'Best of 29 trials of snmode tune --dataset rlasa2-spd:CShape:ambient --solver ts --config spec:rlasa2-spd-CShape-ambient-ts-std-pin
    --trials 40 --timeout 2900 --max-time-per-trial 300 --out FILE 2026-12-17, beside a multi:3 study
    on the 2-core machine; record in results/tune/rlasa2-spd-CShape-ambient-ts-std-pin.tune.json. RMSE
    0.0091 in the study (trial 0, the base config: 0.0111). Row: python experiments/lasa.py comparison
    --families rlasa2-spd:ambient --only CShape --solvers ts --config spec:rlasa2-spd-CShape-ambient-ts-std-pin-retuned
    --out results/tuned-spd-retuned.csv'
rlasa2-spd-CShape-ambient-ts-std-pin:
  dataset: rlasa2-spd:CShape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - tangent.steps=383
  - tangent.lr=0.015376167821516105
  - shoot_g.steps=265
  - shoot_g.lr=0.0009711418897235379
  - shoot_g.shot_min=2
  - shoot_g.shot_max=21
  - shoot_g.lambda_ms=0.47663152482004534
  - lyapunov.steps=303
  - lyapunov.lr=0.0011699934498637236
  - shoot_f.steps=541
  - shoot_f.lr=0.0001596341613086509
  - shoot_f.shot_min=19
  - shoot_f.shot_max=65
  - shoot_f.lambda_ms=0.21775508091330406
  - reproduce.steps=0
  - stride=10
  config_sha256: 918aaf853daa74a17d923770104137c04f98377fcd522b8e7ec772eb19f84e49
  note: 'spec:rlasa2-spd-CShape-ambient-ts (its header: how snmode tune found it) with standardize: scalar
    and pin_start: true added, not retuned (2026-12-17). Row: python experiments/lasa.py comparison --families
    rlasa2-spd:ambient --only CShape --solvers ts --config spec:rlasa2-spd-CShape-ambient-ts-std-pin --out
    results/tuned-spd-std.csv'
rlasa2-spd-CShape-ambient-ts-wide-g4-p100-f2-ev5:
  dataset: rlasa2-spd:CShape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=100.0
  - lyapunov_keep_best=false
  - tangent.steps=320
  - tangent.lr=0.002869087046029291
  - shoot_g.steps=2352
  - shoot_g.lr=0.00041798588083874537
  - shoot_g.shot_min=1
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.06529511753188609
  - lyapunov.steps=696
  - lyapunov.lr=0.0005305714018836135
  - shoot_f.steps=5256
  - shoot_f.lr=6.929104104044375e-05
  - shoot_f.shot_min=33
  - shoot_f.shot_max=89
  - shoot_f.lambda_ms=0.04669099507897425
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: 3994e2b125bfbfdc3bce10d1cd900d2c045f486040792d4be98b0638fae3888e
  note: 'spec:rlasa2-spd-CShape-ambient-ts-wide-g4 (not tuned; 0.008512) with stage 2''s projection weight
    100 instead of 10 (lyapunov_projection), 2 times stage 3''s steps (shoot_f.steps 2628 -> 5256) and
    stage 3 evaluated every 5 steps instead of 50; nothing else. Its row ends stage 2 with f at 0.01231,
    the -wide-g4 row at 0.0190; doubling stage 3''s steps had helped Leaf_1 and Sshape. Row: python experiments/lasa.py
    comparison --families rlasa2-spd:ambient --only CShape --solvers ts --config spec:rlasa2-spd-CShape-ambient-ts-wide-g4-p100-f2-ev5
    --out results/tuned-spd-wide-12.csv'
rlasa2-spd-CShape-ambient-ts-wide-g4-p100-f2-ms01-ev5:
  dataset: rlasa2-spd:CShape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=100.0
  - lyapunov_keep_best=false
  - tangent.steps=320
  - tangent.lr=0.002869087046029291
  - shoot_g.steps=2352
  - shoot_g.lr=0.00041798588083874537
  - shoot_g.shot_min=1
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.06529511753188609
  - lyapunov.steps=696
  - lyapunov.lr=0.0005305714018836135
  - shoot_f.steps=5256
  - shoot_f.lr=6.929104104044375e-05
  - shoot_f.shot_min=33
  - shoot_f.shot_max=89
  - shoot_f.lambda_ms=0.004669099507897425
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: 6a542534defcaac1d08fdaf2a3afc432fbd6f17942c7b1baac888840720e6295
  note: 'spec:rlasa2-spd-CShape-ambient-ts-wide-g4-p100-f2-ev5 (not tuned; 0.007608) with stage 3''s continuity
    weight times 0.1 (shoot_f.lambda_ms 0.04669 -> 0.004669), nothing else: the same change took Multi_Models_3''s
    d3-g3-f3-ev5 config from 0.002195 to 0.001947 (-ms01). Row: python experiments/lasa.py comparison
    --families rlasa2-spd:ambient --only CShape --solvers ts --config spec:rlasa2-spd-CShape-ambient-ts-wide-g4-p100-f2-ms01-ev5
    --out results/tuned-spd-wide-17.csv'
rlasa2-spd-CShape-ambient-ts-wide-g4-p100-f4-ms01-ev5:
  dataset: rlasa2-spd:CShape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=100.0
  - lyapunov_keep_best=false
  - tangent.steps=320
  - tangent.lr=0.002869087046029291
  - shoot_g.steps=2352
  - shoot_g.lr=0.00041798588083874537
  - shoot_g.shot_min=1
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.06529511753188609
  - lyapunov.steps=696
  - lyapunov.lr=0.0005305714018836135
  - shoot_f.steps=10512
  - shoot_f.lr=6.929104104044375e-05
  - shoot_f.shot_min=33
  - shoot_f.shot_max=89
  - shoot_f.lambda_ms=0.004669099507897425
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: 97e1a9f987f4abc71c7afdf392482714959fefc83c748e6fd8723d59efddd7df
  note: 'spec:rlasa2-spd-CShape-ambient-ts-wide-g4-p100-f2-ms01-ev5 (not tuned; 0.00726) with 2 times
    stage 3''s steps (shoot_f.steps 5256 -> 10512, 4 times those of -wide-g4), nothing else: -wide-g4
    has 0.008512, -wide-g4-p100-f2-ev5 (2 times them, with projection weight 100) 0.007608. Row: python
    experiments/lasa.py comparison --families rlasa2-spd:ambient --only CShape --solvers ts --config spec:rlasa2-spd-CShape-ambient-ts-wide-g4-p100-f4-ms01-ev5
    --out results/tuned-spd-wide-18.csv'
rlasa2-spd-CShape-ambient-ts-wide-g4:
  dataset: rlasa2-spd:CShape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=320
  - tangent.lr=0.002869087046029291
  - shoot_g.steps=2352
  - shoot_g.lr=0.00041798588083874537
  - shoot_g.shot_min=1
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.06529511753188609
  - lyapunov.steps=696
  - lyapunov.lr=0.0005305714018836135
  - shoot_f.steps=2628
  - shoot_f.lr=6.929104104044375e-05
  - shoot_f.shot_min=33
  - shoot_f.shot_max=89
  - shoot_f.lambda_ms=0.04669099507897425
  - reproduce.steps=0
  - stride=10
  config_sha256: 5a1423cb383ed970454d9eb20a2f56e78a1a9eb28a8ceb2a3c0a12b68bd8c1c6
  note: 'spec:rlasa2-spd-CShape-ambient-ts-wide (not tuned) with 4 times its shoot_g steps (588 -> 2352):
    its row''s g after stage 1b (0.0111) fitted worse than its final f (0.0089); nothing else changed.
    Stage figures: the "RMSE at the end of each stage" line of `snmode train --dataset rlasa2-spd:CShape:ambient
    --config CONFIG --out M.npz` for the config named first, as in its row''s model file. Row: python
    experiments/lasa.py comparison --families rlasa2-spd:ambient --only CShape --solvers ts --config spec:rlasa2-spd-CShape-ambient-ts-wide-g4
    --out results/tuned-spd-wide-4.csv'
rlasa2-spd-CShape-ambient-ts-wide:
  dataset: rlasa2-spd:CShape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=320
  - tangent.lr=0.002869087046029291
  - shoot_g.steps=588
  - shoot_g.lr=0.00041798588083874537
  - shoot_g.shot_min=1
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.06529511753188609
  - lyapunov.steps=696
  - lyapunov.lr=0.0005305714018836135
  - shoot_f.steps=2628
  - shoot_f.lr=6.929104104044375e-05
  - shoot_f.shot_min=33
  - shoot_f.shot_max=89
  - shoot_f.lambda_ms=0.04669099507897425
  - reproduce.steps=0
  - stride=10
  config_sha256: 1b99386a8f80ec018fe2f8cf6364d08dab72f35132a72c2fe5e566c50b7e5b2a
  note: 'spec:rlasa2-spd-CShape-ambient-ts-std-pin-retuned with wider networks, longer stages and a heavier
    stage-2 projection term, nothing tuned: model.hidden, feature_hidden, icnn_hidden 64 -> 128; the learning
    rates of tangent, shoot_g and shoot_f divided by 3; 4 times the steps of shoot_g (147 -> 588), lyapunov
    (174 -> 696) and shoot_f (657 -> 2628); lyapunov_projection 1 -> 10. The same recipe on each SPD shape,
    found on Sshape (2026-12-18): there rlasa2-spd-Sshape- ambient-ts-from-mm3.yaml (64 units) ends stage
    1b with g at 0.01104 and stage 2 with f at 0.01503 (final 0.008016), and spec:rlasa2-spd-Sshape-ambient-ts-wide
    ends them at 0.00692 and 0.00685 (final 0.006542): the "RMSE at the end of each stage" line of `snmode
    train --dataset rlasa2-spd:Sshape:ambient --config CONFIG --out M.npz`. Row: python experiments/lasa.py
    comparison --families rlasa2-spd:ambient --only CShape --solvers ts --config spec:rlasa2-spd-CShape-ambient-ts-wide
    --out results/tuned-spd-wide-2.csv'
rlasa2-spd-CShape-ambient-ts:
  dataset: rlasa2-spd:CShape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - standardize=none
  - pin_start=false
  - tangent.steps=383
  - tangent.lr=0.015376167821516105
  - shoot_g.steps=265
  - shoot_g.lr=0.0009711418897235379
  - shoot_g.shot_min=2
  - shoot_g.shot_max=21
  - shoot_g.lambda_ms=0.47663152482004534
  - lyapunov.steps=303
  - lyapunov.lr=0.0011699934498637236
  - shoot_f.steps=541
  - shoot_f.lr=0.0001596341613086509
  - shoot_f.shot_min=19
  - shoot_f.shot_max=65
  - shoot_f.lambda_ms=0.21775508091330406
  - reproduce.steps=0
  - stride=10
  config_sha256: ed1be5fde633e334d2508c5e6277426dc1b6723538d862765989c1d3e8a51f71
  note: 'Best of 30 trials of snmode tune --dataset rlasa2-spd:CShape:ambient --solver ts --trials 40
    --timeout 2700 --max-time-per-trial 300 --out FILE 2026-12-17, two studies side by side on the 2-core
    machine; record in results/tune/rlasa2-spd-CShape-ambient-ts.tune.json. RMSE 0.0164 in the study (the
    default config: 0.0230). Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only CShape --solvers ts --config spec:rlasa2-spd-CShape-ambient-ts --out results/tuned.csv'
rlasa2-spd-Leaf_1-ambient-ts-from-mm3:
  dataset: rlasa2-spd:Leaf_1:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - tangent.steps=680
  - tangent.lr=0.022053248057133774
  - shoot_g.steps=765
  - shoot_g.lr=0.0007527576635307625
  - shoot_g.shot_min=3
  - shoot_g.shot_max=19
  - shoot_g.lambda_ms=0.008880281398458336
  - lyapunov.steps=353
  - lyapunov.lr=0.023620112500066695
  - shoot_f.steps=1498
  - shoot_f.lr=0.0002780266375641324
  - shoot_f.shot_min=1
  - shoot_f.shot_max=28
  - shoot_f.lambda_ms=1.1363333559176538
  - reproduce.steps=0
  - stride=10
  config_sha256: ebbf27f14f6cd5bdee646182193d30fd49e774ab6f48d754a2e32a3aa90ab3a9
  note: 'snmode tune: trial 20, RMSE 0.00454838, the best of 50 complete trials (52 in all) of study rlasa2-spd-Leaf_1-ambient-ts
    in sqlite:////tmp/s17/tune/rlasa2-spd-Leaf_1-ambient-ts-mm3.db, trained in 104.0 s at 670ecf3188ce
    on vm (x86_64, 2 CPUs, Linux). Base config: spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned;
    its trial 0: RMSE 0.00567269. Record: results/tune/rlasa2-spd-Leaf_1-ambient-ts-from-mm3.tune.json.
    The commands that ran the study''s trials: snmode tune --dataset rlasa2-spd:Leaf_1:ambient --solver
    ts --config spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned --trials 60 --timeout 6100 --max-time-per-trial
    420 --sampler-seed 0 --out /tmp/s17/tune/rlasa2-spd-Leaf_1-ambient-ts-mm3.yaml snmode tune --dataset
    rlasa2-spd:Leaf_1:ambient --solver ts --config spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned
    --trials 60 --timeout 5400 --max-time-per-trial 420 --sampler-seed 0 --out /tmp/s17/tune/rlasa2-spd-Leaf_1-ambient-ts-mm3.yaml
    Train it: snmode train --dataset rlasa2-spd:Leaf_1:ambient --config spec:rlasa2-spd-Leaf_1-ambient-ts-from-mm3
    --seed 0 --out MODEL.npz Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only Leaf_1 --solvers ts --config spec:rlasa2-spd-Leaf_1-ambient-ts-from-mm3 --out results/tuned-spd-from-mm3.csv'
rlasa2-spd-Leaf_1-ambient-ts-pin-retuned:
  dataset: rlasa2-spd:Leaf_1:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - standardize=none
  - tangent.steps=256
  - tangent.lr=0.008914992934900974
  - shoot_g.steps=139
  - shoot_g.lr=0.0021001895244769572
  - shoot_g.shot_min=1
  - shoot_g.shot_max=25
  - shoot_g.lambda_ms=1.27410451637298
  - lyapunov.steps=88
  - lyapunov.lr=0.0002567525336502711
  - shoot_f.steps=1013
  - shoot_f.lr=0.0002152651749191081
  - shoot_f.shot_min=24
  - shoot_f.shot_max=98
  - shoot_f.lambda_ms=0.050616448630652594
  - reproduce.steps=0
  - stride=10
  config_sha256: 5c10d2235f5d7eb1f6d4c896b56fb9d1a9d84d3384dd97c11325a06670f01181
  note: 'Best of 27 trials (trial 23, RMSE 0.0126) of snmode tune --dataset rlasa2-spd:Leaf_1:ambient
    --solver ts --config spec:rlasa2-spd-Leaf_1-ambient-ts-pin --trials 40 --timeout 2600 --max-time-per-trial
    300 --out FILE 2026-12-17 at 8e6b357, beside an Sshape study on the 2-core machine; record in results/tune/rlasa2-spd-Leaf_1-ambient-ts-pin.tune.json
    (trial 0, the base config: 0.01528, its committed row exactly). Around the pin config, not the std-pin
    one: Leaf_1 got worse with standardisation (0.0328). Row: python experiments/lasa.py comparison --families
    rlasa2-spd:ambient --only Leaf_1 --solvers ts --config spec:rlasa2-spd-Leaf_1-ambient-ts-pin-retuned
    --out results/tuned-spd-retuned-2.csv'
rlasa2-spd-Leaf_1-ambient-ts-pin:
  dataset: rlasa2-spd:Leaf_1:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - standardize=none
  - tangent.steps=326
  - tangent.lr=0.011140862123322104
  - shoot_g.steps=249
  - shoot_g.lr=0.0032521693135594844
  - shoot_g.shot_min=1
  - shoot_g.shot_max=24
  - shoot_g.lambda_ms=1.4244192377337164
  - lyapunov.steps=173
  - lyapunov.lr=0.0008938238099521837
  - shoot_f.steps=583
  - shoot_f.lr=0.0005359784608156056
  - shoot_f.shot_min=27
  - shoot_f.shot_max=72
  - shoot_f.lambda_ms=0.2128595634137555
  - reproduce.steps=0
  - stride=10
  config_sha256: 516d45ffac651fe4b2f7137d4abc0a45324b288529d1448a959c9881d34ee0cd
  note: 'spec:rlasa2-spd-Leaf_1-ambient-ts (its header: how snmode tune found it) with pin_start: true
    added, not retuned (2026-12-17). Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only Leaf_1 --solvers ts --config spec:rlasa2-spd-Leaf_1-ambient-ts-pin --out results/tuned-spd-pin.csv'
rlasa2-spd-Leaf_1-ambient-ts-std-pin:
  dataset: rlasa2-spd:Leaf_1:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - tangent.steps=326
  - tangent.lr=0.011140862123322104
  - shoot_g.steps=249
  - shoot_g.lr=0.0032521693135594844
  - shoot_g.shot_min=1
  - shoot_g.shot_max=24
  - shoot_g.lambda_ms=1.4244192377337164
  - lyapunov.steps=173
  - lyapunov.lr=0.0008938238099521837
  - shoot_f.steps=583
  - shoot_f.lr=0.0005359784608156056
  - shoot_f.shot_min=27
  - shoot_f.shot_max=72
  - shoot_f.lambda_ms=0.2128595634137555
  - reproduce.steps=0
  - stride=10
  config_sha256: dbfe413e47af8380b81225e04c9a70616aba05ba1ec215c3ce83c8b7ae65464e
  note: 'spec:rlasa2-spd-Leaf_1-ambient-ts (its header: how snmode tune found it) with standardize: scalar
    and pin_start: true added, not retuned (2026-12-17). Row: python experiments/lasa.py comparison --families
    rlasa2-spd:ambient --only Leaf_1 --solvers ts --config spec:rlasa2-spd-Leaf_1-ambient-ts-std-pin --out
    results/tuned-spd-std.csv'
rlasa2-spd-Leaf_1-ambient-ts-wide-p100-f2-ev5:
  dataset: rlasa2-spd:Leaf_1:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=100.0
  - lyapunov_keep_best=false
  - tangent.steps=680
  - tangent.lr=0.007351082685711258
  - shoot_g.steps=3060
  - shoot_g.lr=0.00025091922117692085
  - shoot_g.shot_min=3
  - shoot_g.shot_max=19
  - shoot_g.lambda_ms=0.008880281398458336
  - lyapunov.steps=1412
  - lyapunov.lr=0.023620112500066695
  - shoot_f.steps=11984
  - shoot_f.lr=9.26755458547108e-05
  - shoot_f.shot_min=1
  - shoot_f.shot_max=28
  - shoot_f.lambda_ms=1.1363333559176538
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: 51a2ac78754dbe51a373742f56d6eb519ca19a95b8e97f165ec2ed2d66344356
  note: 'spec:rlasa2-spd-Leaf_1-ambient-ts-wide-p100-f2 (not tuned; 0.003703) with stage 3 evaluated every
    5 steps instead of 50 (shoot_f.eval_every), nothing else: training runs the same steps, and the best
    of ten times as many evaluations is kept (every 50th step is among them, so it can only be as good
    or better). Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Leaf_1
    --solvers ts --config spec:rlasa2-spd-Leaf_1-ambient-ts-wide-p100-f2-ev5 --out results/tuned-spd-wide-6.csv'
rlasa2-spd-Leaf_1-ambient-ts-wide-p100-f2:
  dataset: rlasa2-spd:Leaf_1:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=100.0
  - lyapunov_keep_best=false
  - tangent.steps=680
  - tangent.lr=0.007351082685711258
  - shoot_g.steps=3060
  - shoot_g.lr=0.00025091922117692085
  - shoot_g.shot_min=3
  - shoot_g.shot_max=19
  - shoot_g.lambda_ms=0.008880281398458336
  - lyapunov.steps=1412
  - lyapunov.lr=0.023620112500066695
  - shoot_f.steps=11984
  - shoot_f.lr=9.26755458547108e-05
  - shoot_f.shot_min=1
  - shoot_f.shot_max=28
  - shoot_f.lambda_ms=1.1363333559176538
  - reproduce.steps=0
  - stride=10
  config_sha256: 53bbd686268be308739d738b847458c6ed3fe823c0efa09761cf401d55ebea94
  note: 'spec:rlasa2-spd-Leaf_1-ambient-ts-wide-p100 (not tuned) with 2 times its shoot_f steps (5992
    -> 11984): its row''s f after stage 2 (0.00623) was as close as its g after stage 1b (0.00618), and
    stage 3 took it to 0.003915, so stage 3 is where it stops; nothing else changed. Stage figures: the
    "RMSE at the end of each stage" line of `snmode train --dataset rlasa2-spd:Leaf_1:ambient --config
    CONFIG --out M.npz` for the config named first, as in its row''s model file. Row: python experiments/lasa.py
    comparison --families rlasa2-spd:ambient --only Leaf_1 --solvers ts --config spec:rlasa2-spd-Leaf_1-ambient-ts-wide-p100-f2
    --out results/tuned-spd-wide-5.csv'
rlasa2-spd-Leaf_1-ambient-ts-wide-p100:
  dataset: rlasa2-spd:Leaf_1:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=100.0
  - lyapunov_keep_best=false
  - tangent.steps=680
  - tangent.lr=0.007351082685711258
  - shoot_g.steps=3060
  - shoot_g.lr=0.00025091922117692085
  - shoot_g.shot_min=3
  - shoot_g.shot_max=19
  - shoot_g.lambda_ms=0.008880281398458336
  - lyapunov.steps=1412
  - lyapunov.lr=0.023620112500066695
  - shoot_f.steps=5992
  - shoot_f.lr=9.26755458547108e-05
  - shoot_f.shot_min=1
  - shoot_f.shot_max=28
  - shoot_f.lambda_ms=1.1363333559176538
  - reproduce.steps=0
  - stride=10
  config_sha256: 061d5c51b44488479224b7a733556d7b2dd68eaba5f906900f59e8798197cc18
  note: 'spec:rlasa2-spd-Leaf_1-ambient-ts-wide (not tuned) with lyapunov_projection 10 -> 100: its row''s
    f after stage 2 (0.0317) was 5 times its g after stage 1b (0.0062); nothing else changed. Stage figures:
    the "RMSE at the end of each stage" line of `snmode train --dataset rlasa2-spd:Leaf_1:ambient --config
    CONFIG --out M.npz` for the config named first, as in its row''s model file. Row: python experiments/lasa.py
    comparison --families rlasa2-spd:ambient --only Leaf_1 --solvers ts --config spec:rlasa2-spd-Leaf_1-ambient-ts-wide-p100
    --out results/tuned-spd-wide-3.csv'
rlasa2-spd-Leaf_1-ambient-ts-wide:
  dataset: rlasa2-spd:Leaf_1:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=680
  - tangent.lr=0.007351082685711258
  - shoot_g.steps=3060
  - shoot_g.lr=0.00025091922117692085
  - shoot_g.shot_min=3
  - shoot_g.shot_max=19
  - shoot_g.lambda_ms=0.008880281398458336
  - lyapunov.steps=1412
  - lyapunov.lr=0.023620112500066695
  - shoot_f.steps=5992
  - shoot_f.lr=9.26755458547108e-05
  - shoot_f.shot_min=1
  - shoot_f.shot_max=28
  - shoot_f.lambda_ms=1.1363333559176538
  - reproduce.steps=0
  - stride=10
  config_sha256: 1a2042472304b8670dd8a1e035e0439458a6148b04f6dfe92d0b5e69a979fc94
  note: 'spec:rlasa2-spd-Leaf_1-ambient-ts-from-mm3 with wider networks, longer stages and a heavier stage-2
    projection term, nothing tuned: model.hidden, feature_hidden, icnn_hidden 64 -> 128; the learning
    rates of tangent, shoot_g and shoot_f divided by 3; 4 times the steps of shoot_g (765 -> 3060), lyapunov
    (353 -> 1412) and shoot_f (1498 -> 5992); lyapunov_projection 1 -> 10. The same recipe on each SPD
    shape, found on Sshape (2026-12-18): there rlasa2-spd-Sshape-ambient-ts- from-mm3.yaml (64 units)
    ends stage 1b with g at 0.01104 and stage 2 with f at 0.01503 (final 0.008016), and spec:rlasa2-spd-Sshape-ambient-ts-wide
    ends them at 0.00692 and 0.00685 (final 0.006542): the "RMSE at the end of each stage" line of `snmode
    train --dataset rlasa2-spd:Sshape:ambient --config CONFIG --out M.npz`. Row: python experiments/lasa.py
    comparison --families rlasa2-spd:ambient --only Leaf_1 --solvers ts --config spec:rlasa2-spd-Leaf_1-ambient-ts-wide
    --out results/tuned-spd-wide.csv'
rlasa2-spd-Leaf_1-ambient-ts:
  dataset: rlasa2-spd:Leaf_1:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - standardize=none
  - pin_start=false
  - tangent.steps=326
  - tangent.lr=0.011140862123322104
  - shoot_g.steps=249
  - shoot_g.lr=0.0032521693135594844
  - shoot_g.shot_min=1
  - shoot_g.shot_max=24
  - shoot_g.lambda_ms=1.4244192377337164
  - lyapunov.steps=173
  - lyapunov.lr=0.0008938238099521837
  - shoot_f.steps=583
  - shoot_f.lr=0.0005359784608156056
  - shoot_f.shot_min=27
  - shoot_f.shot_max=72
  - shoot_f.lambda_ms=0.2128595634137555
  - reproduce.steps=0
  - stride=10
  config_sha256: cb2eef484c8e036c19b3ee40d54bef0bb201682cddcca3a7654286e9b3537f94
  note: 'Best of 18 trials of snmode tune --dataset rlasa2-spd:Leaf_1:ambient --solver ts --trials 40
    --timeout 1800 --max-time-per-trial 300 --out FILE 2026-12-17, on the 2-core machine beside other
    jobs; record in results/tune/rlasa2-spd-Leaf_1-ambient-ts.tune.json. RMSE 0.0200 in the study (the
    default config: 0.0208). Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only Leaf_1 --solvers ts --config spec:rlasa2-spd-Leaf_1-ambient-ts --out results/tuned-spd.csv'
rlasa2-spd-Multi_Models_3-ambient-ts-pin:
  dataset: rlasa2-spd:Multi_Models_3:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - standardize=none
  - tangent.steps=517
  - tangent.lr=0.014463925398694366
  - shoot_g.steps=590
  - shoot_g.lr=0.000736834803275613
  - shoot_g.shot_min=3
  - shoot_g.shot_max=28
  - shoot_g.lambda_ms=0.15010551196836971
  - lyapunov.steps=264
  - lyapunov.lr=0.00977910336035699
  - shoot_f.steps=774
  - shoot_f.lr=0.0005733377963906675
  - shoot_f.shot_min=4
  - shoot_f.shot_max=73
  - shoot_f.lambda_ms=1.9161083797721905
  - reproduce.steps=0
  - stride=10
  config_sha256: b971491fcf1afa2e90f3e45ca6fec744b11837b4b73dd47cd1baf3785c8aaca1
  note: 'spec:rlasa2-spd-Multi_Models_3-ambient-ts (its header: how snmode tune found it) with pin_start:
    true added, not retuned (2026-12-17). Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only Multi_Models_3 --solvers ts --config spec:rlasa2-spd-Multi_Models_3-ambient-ts-pin --out results/tuned-spd-pin.csv'
rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned-d3-g3-f3-ev5:
  dataset: rlasa2-spd:Multi_Models_3:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.depth=3
  - method=euler
  - lyapunov_keep_best=false
  - tangent.steps=373
  - tangent.lr=0.03948731420220074
  - shoot_g.steps=2280
  - shoot_g.lr=0.0018249013636476006
  - shoot_g.shot_min=1
  - shoot_g.shot_max=16
  - shoot_g.lambda_ms=0.02961601105439934
  - lyapunov.steps=337
  - lyapunov.lr=0.011131781201063954
  - shoot_f.steps=3930
  - shoot_f.lr=0.00021271858921787198
  - shoot_f.shot_min=1
  - shoot_f.shot_max=39
  - shoot_f.lambda_ms=0.3197755849393261
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: 348bbcc123399dbad93cfb124ff7f43483d3a78750d6919a69055ce29711eb38
  note: 'spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned (tuned; 0.002979) with one more hidden
    layer in the base network (model.depth 2 -> 3), 3 times the steps of stages 1b and 3 (shoot_g.steps
    760 -> 2280, shoot_f.steps 1310 -> 3930) and stage 3 evaluated every 5 steps instead of 50, nothing
    else; not tuned. Found one change at a time with exploratory configs that are not in the repo (their
    figures are in the stop-19 note on issue 5). Its row ends stage 1b with g at 0.004409 (the base config''s
    `snmode train` prints 0.005847 there). Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only Multi_Models_3 --solvers ts --config spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned-d3-g3-f3-ev5
    --out results/tuned-spd-wide-9.csv'
rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned-d3-g3-f3-ms003-ev5:
  dataset: rlasa2-spd:Multi_Models_3:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.depth=3
  - method=euler
  - lyapunov_keep_best=false
  - tangent.steps=373
  - tangent.lr=0.03948731420220074
  - shoot_g.steps=2280
  - shoot_g.lr=0.0018249013636476006
  - shoot_g.shot_min=1
  - shoot_g.shot_max=16
  - shoot_g.lambda_ms=0.02961601105439934
  - lyapunov.steps=337
  - lyapunov.lr=0.011131781201063954
  - shoot_f.steps=3930
  - shoot_f.lr=0.00021271858921787198
  - shoot_f.shot_min=1
  - shoot_f.shot_max=39
  - shoot_f.lambda_ms=0.009593267548179784
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: e69f146dc420c91939c90b3caaf61d75afe86bbe1b62629417f62478b6b127a3
  note: 'spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned-d3-g3-f3-ev5 (not tuned; 0.002195)
    with stage 3''s continuity weight times 0.03 (shoot_f.lambda_ms 0.3198 -> 0.009593), nothing else:
    times 0.3 (-ms03) gave 0.002076. Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only Multi_Models_3 --solvers ts --config spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned-d3-g3-f3-ms003-ev5
    --out results/tuned-spd-wide-15.csv Fine-tuned for 1000 steps on the reproduction loss after training
    (RMSE 0.001795 -> 0.001341), its row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only Multi_Models_3 --solvers ts --config spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned-d3-g3-f3-ms003-ev5
    --fine-tune 1000 --out results/finetune-tuned-spd-mm3.csv'
rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned-d3-g3-f3-ms01-ev5:
  dataset: rlasa2-spd:Multi_Models_3:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.depth=3
  - method=euler
  - lyapunov_keep_best=false
  - tangent.steps=373
  - tangent.lr=0.03948731420220074
  - shoot_g.steps=2280
  - shoot_g.lr=0.0018249013636476006
  - shoot_g.shot_min=1
  - shoot_g.shot_max=16
  - shoot_g.lambda_ms=0.02961601105439934
  - lyapunov.steps=337
  - lyapunov.lr=0.011131781201063954
  - shoot_f.steps=3930
  - shoot_f.lr=0.00021271858921787198
  - shoot_f.shot_min=1
  - shoot_f.shot_max=39
  - shoot_f.lambda_ms=0.03197755849393261
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: d3a5fb619e815ddb70abba9052c68a83793c5de006bea60cedc06f6e4d91f18e
  note: 'spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned-d3-g3-f3-ev5 (not tuned; 0.002195)
    with stage 3''s continuity weight times 0.1 (shoot_f.lambda_ms 0.3198 -> 0.03198), nothing else: times
    0.3 (-ms03) gave 0.002076. Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only Multi_Models_3 --solvers ts --config spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned-d3-g3-f3-ms01-ev5
    --out results/tuned-spd-wide-14.csv'
rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned-d3-g3-f3-ms03-ev5:
  dataset: rlasa2-spd:Multi_Models_3:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.depth=3
  - method=euler
  - lyapunov_keep_best=false
  - tangent.steps=373
  - tangent.lr=0.03948731420220074
  - shoot_g.steps=2280
  - shoot_g.lr=0.0018249013636476006
  - shoot_g.shot_min=1
  - shoot_g.shot_max=16
  - shoot_g.lambda_ms=0.02961601105439934
  - lyapunov.steps=337
  - lyapunov.lr=0.011131781201063954
  - shoot_f.steps=3930
  - shoot_f.lr=0.00021271858921787198
  - shoot_f.shot_min=1
  - shoot_f.shot_max=39
  - shoot_f.lambda_ms=0.09593267548179783
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: 8cc30432aad0cf00df53f2d9f8377ffdc5038b338b22bd041a704bdf598a6af9
  note: 'spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned-d3-g3-f3-ev5 (not tuned; 0.002195)
    with stage 3''s continuity weight times 0.3 (shoot_f.lambda_ms 0.3198 -> 0.0959), nothing else. Row:
    python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Multi_Models_3 --solvers
    ts --config spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned-d3-g3-f3-ms03-ev5 --out results/tuned-spd-wide-13.csv'
rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned-d3-g3-f3-p100-ev5:
  dataset: rlasa2-spd:Multi_Models_3:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.depth=3
  - method=euler
  - lyapunov_projection=100.0
  - lyapunov_keep_best=false
  - tangent.steps=373
  - tangent.lr=0.03948731420220074
  - shoot_g.steps=2280
  - shoot_g.lr=0.0018249013636476006
  - shoot_g.shot_min=1
  - shoot_g.shot_max=16
  - shoot_g.lambda_ms=0.02961601105439934
  - lyapunov.steps=337
  - lyapunov.lr=0.011131781201063954
  - shoot_f.steps=3930
  - shoot_f.lr=0.00021271858921787198
  - shoot_f.shot_min=1
  - shoot_f.shot_max=39
  - shoot_f.lambda_ms=0.3197755849393261
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: 1d83dbcec3b1eeb14c25cfb5e3351b9e15ee8d1860c20449674f90595fbe1604
  note: 'spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned-d3-g3-f3-ev5 (not tuned; 0.002195)
    with stage 2''s projection weight 100 instead of 1 (lyapunov_projection), nothing else: its row ends
    stage 1b with g at 0.004409 and stage 2 with f at 0.01134, so stage 2 undoes most of what 1b fitted.
    Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Multi_Models_3 --solvers
    ts --config spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned-d3-g3-f3-p100-ev5 --out results/tuned-spd-wide-11.csv'
rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned:
  dataset: rlasa2-spd:Multi_Models_3:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - tangent.steps=373
  - tangent.lr=0.03948731420220074
  - shoot_g.steps=760
  - shoot_g.lr=0.0018249013636476006
  - shoot_g.shot_min=1
  - shoot_g.shot_max=16
  - shoot_g.lambda_ms=0.02961601105439934
  - lyapunov.steps=337
  - lyapunov.lr=0.011131781201063954
  - shoot_f.steps=1310
  - shoot_f.lr=0.00021271858921787198
  - shoot_f.shot_min=1
  - shoot_f.shot_max=39
  - shoot_f.lambda_ms=0.3197755849393261
  - reproduce.steps=0
  - stride=10
  config_sha256: 810c71e9e9a0c5db230cc71385c1984e61a15ecb93dd5fff91c5187211a548ac
  note: 'Best of 146 trials (trial 108, RMSE 0.00298) of a study centred on the std-pin config: snmode
    tune --dataset rlasa2-spd:Multi_Models_3:ambient --solver ts --config spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin
    --trials N --timeout T --max-time-per-trial 420 --sampler-seed S --out FILE 2026-12-17/18 on the 2-core
    machine: two processes (S = 0 and 1000, 60 trials each, at 425dd19), then two more (S = 2000 and 3000,
    14 and 12 trials, at 0bd8e21); every command is in the record, results/tune/rlasa2-spd-Multi_Models_3-ambient-ts-std-pin.tune.json
    (trial 0, the base config: 0.01407 at 425dd19; its committed row, 0.01105, ran before 8d49c33). Row:
    python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Multi_Models_3 --solvers
    ts --config spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned --out results/tuned-spd-retuned-3.csv'
rlasa2-spd-Multi_Models_3-ambient-ts-std-pin:
  dataset: rlasa2-spd:Multi_Models_3:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - tangent.steps=517
  - tangent.lr=0.014463925398694366
  - shoot_g.steps=590
  - shoot_g.lr=0.000736834803275613
  - shoot_g.shot_min=3
  - shoot_g.shot_max=28
  - shoot_g.lambda_ms=0.15010551196836971
  - lyapunov.steps=264
  - lyapunov.lr=0.00977910336035699
  - shoot_f.steps=774
  - shoot_f.lr=0.0005733377963906675
  - shoot_f.shot_min=4
  - shoot_f.shot_max=73
  - shoot_f.lambda_ms=1.9161083797721905
  - reproduce.steps=0
  - stride=10
  config_sha256: 740cb342bde76b622c8159bc3cc1b5b8776a6667b7f7d12011c19517727d51fc
  note: 'spec:rlasa2-spd-Multi_Models_3-ambient-ts (its header: how snmode tune found it) with standardize:
    scalar and pin_start: true added, not retuned (2026-12-17). Row: python experiments/lasa.py comparison
    --families rlasa2-spd:ambient --only Multi_Models_3 --solvers ts --config spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin
    --out results/tuned-spd-std.csv'
rlasa2-spd-Multi_Models_3-ambient-ts-wide:
  dataset: rlasa2-spd:Multi_Models_3:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=373
  - tangent.lr=0.013162438067400245
  - shoot_g.steps=3040
  - shoot_g.lr=0.0006083004545492002
  - shoot_g.shot_min=1
  - shoot_g.shot_max=16
  - shoot_g.lambda_ms=0.02961601105439934
  - lyapunov.steps=1348
  - lyapunov.lr=0.011131781201063954
  - shoot_f.steps=5240
  - shoot_f.lr=7.090619640595732e-05
  - shoot_f.shot_min=1
  - shoot_f.shot_max=39
  - shoot_f.lambda_ms=0.3197755849393261
  - reproduce.steps=0
  - stride=10
  config_sha256: 000ba6ccf94fd9435351f1ada70ff018199b7d89cce928314f808bff8105c3f0
  note: 'spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned with wider networks, longer stages
    and a heavier stage-2 projection term, nothing tuned: model.hidden, feature_hidden, icnn_hidden 64
    -> 128; the learning rates of tangent, shoot_g and shoot_f divided by 3; 4 times the steps of shoot_g
    (760 -> 3040), lyapunov (337 -> 1348) and shoot_f (1310 -> 5240); lyapunov_projection 1 -> 10. The
    same recipe on each SPD shape, found on Sshape (2026-12-18): there rlasa2-spd-Sshape- ambient-ts-from-mm3.yaml
    (64 units) ends stage 1b with g at 0.01104 and stage 2 with f at 0.01503 (final 0.008016), and spec:rlasa2-spd-Sshape-ambient-ts-wide
    ends them at 0.00692 and 0.00685 (final 0.006542): the "RMSE at the end of each stage" line of `snmode
    train --dataset rlasa2-spd:Sshape:ambient --config CONFIG --out M.npz`. Row: python experiments/lasa.py
    comparison --families rlasa2-spd:ambient --only Multi_Models_3 --solvers ts --config spec:rlasa2-spd-Multi_Models_3-ambient-ts-wide
    --out results/tuned-spd-wide-2.csv'
rlasa2-spd-Multi_Models_3-ambient-ts:
  dataset: rlasa2-spd:Multi_Models_3:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - standardize=none
  - pin_start=false
  - tangent.steps=517
  - tangent.lr=0.014463925398694366
  - shoot_g.steps=590
  - shoot_g.lr=0.000736834803275613
  - shoot_g.shot_min=3
  - shoot_g.shot_max=28
  - shoot_g.lambda_ms=0.15010551196836971
  - lyapunov.steps=264
  - lyapunov.lr=0.00977910336035699
  - shoot_f.steps=774
  - shoot_f.lr=0.0005733377963906675
  - shoot_f.shot_min=4
  - shoot_f.shot_max=73
  - shoot_f.lambda_ms=1.9161083797721905
  - reproduce.steps=0
  - stride=10
  config_sha256: bfad1f9c1ba8cf61f2a393c78480d220cb4d7dea1343e428af10517e4037edb6
  note: 'Best of 24 trials of snmode tune --dataset rlasa2-spd:Multi_Models_3:ambient --solver ts --trials
    40 --timeout 2700 --max-time-per-trial 300 --out FILE 2026-12-17, two studies side by side on the
    2-core machine; record in results/tune/rlasa2-spd-Multi_Models_3-ambient-ts.tune.json. RMSE 0.0149
    in the study (the default config: 0.0187). Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only Multi_Models_3 --solvers ts --config spec:rlasa2-spd-Multi_Models_3-ambient-ts --out results/tuned-spd.csv'
rlasa2-spd-Sshape-ambient-dc-wide-flr3-f4-ev5:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - solver=dc
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=263
  - tangent.lr=0.021832536302154194
  - shoot_g.steps=4788
  - shoot_g.lr=0.0007060643863912408
  - shoot_g.shot_min=2
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.008900873172178704
  - lyapunov.steps=2200
  - lyapunov.lr=0.10173313300942077
  - shoot_f.steps=11200
  - shoot_f.lr=0.00010005992879620761
  - shoot_f.shot_min=2
  - shoot_f.shot_max=35
  - shoot_f.lambda_ms=0.10372811102309874
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: 6081e9c21156a29d2e443c93199da162a0495b345630d0414b4f75452d008b10
  note: 'spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f4-ev5 (not tuned; 0.005432 with TS) with the DC
    solver instead of TS, nothing else: with the default config DC gave Sshape 0.02822 and TS 0.02991
    (results/comparison-spd-ambient.csv). Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only Sshape --solvers dc --config spec:rlasa2-spd-Sshape-ambient-dc-wide-flr3-f4-ev5 --out results/tuned-spd-wide-20.csv'
rlasa2-spd-Sshape-ambient-ts-from-mm3:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - tangent.steps=263
  - tangent.lr=0.06549760890646258
  - shoot_g.steps=1197
  - shoot_g.lr=0.0021181931591737224
  - shoot_g.shot_min=2
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.008900873172178704
  - lyapunov.steps=550
  - lyapunov.lr=0.10173313300942077
  - shoot_f.steps=700
  - shoot_f.lr=0.00010005992879620761
  - shoot_f.shot_min=2
  - shoot_f.shot_max=35
  - shoot_f.lambda_ms=0.10372811102309874
  - reproduce.steps=0
  - stride=10
  config_sha256: 25ad1c10a1baa9d96f27168bddf104bbd0c7d07cd3f652afb9d77c74c7aa3dc0
  note: 'snmode tune: trial 19, RMSE 0.00801629, the best of 24 complete trials (24 in all) of study rlasa2-spd-Sshape-ambient-ts
    in sqlite:////tmp/s17/tune/rlasa2-spd-Sshape-ambient-ts-mm3.db, trained in 77.3 s at e3b2ca985020
    on vm (x86_64, 2 CPUs, Linux). Base config: spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned;
    its trial 0: RMSE 0.00879682. Record: results/tune/rlasa2-spd-Sshape-ambient-ts-from-mm3.tune.json.
    The commands that ran the study''s trials: snmode tune --dataset rlasa2-spd:Sshape:ambient --solver
    ts --config spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned --trials 40 --timeout 2700 --max-time-per-trial
    420 --sampler-seed 0 --out /tmp/s17/tune/rlasa2-spd-Sshape-ambient-ts-mm3.yaml Train it: snmode train
    --dataset rlasa2-spd:Sshape:ambient --config spec:rlasa2-spd-Sshape-ambient-ts-from-mm3 --seed 0 --out
    MODEL.npz Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Sshape --solvers
    ts --config spec:rlasa2-spd-Sshape-ambient-ts-from-mm3 --out results/tuned-spd-from-mm3.csv'
rlasa2-spd-Sshape-ambient-ts-pin:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - standardize=none
  - tangent.steps=294
  - tangent.lr=0.016148055919154133
  - shoot_g.steps=483
  - shoot_g.lr=0.0026733968918693663
  - shoot_g.shot_min=1
  - shoot_g.shot_max=25
  - shoot_g.lambda_ms=0.3588197006536688
  - lyapunov.steps=205
  - lyapunov.lr=0.000578652057126712
  - shoot_f.steps=706
  - shoot_f.lr=0.00033302779148699086
  - shoot_f.shot_max=51
  - shoot_f.lambda_ms=0.2361460571389542
  - reproduce.steps=0
  - stride=10
  config_sha256: 44c38f750538f7581fdfd3efe00d32edc637a75611a8dfcc3a3836c58b446eb1
  note: 'spec:rlasa2-spd-Sshape-ambient-ts (its header: how snmode tune found it) with pin_start: true
    added, not retuned (2026-12-17). Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only Sshape --solvers ts --config spec:rlasa2-spd-Sshape-ambient-ts-pin --out results/tuned-spd-pin.csv'
rlasa2-spd-Sshape-ambient-ts-std-pin-retuned:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - tangent.steps=151
  - tangent.lr=0.07235738940608898
  - shoot_g.steps=471
  - shoot_g.lr=0.003212571879300439
  - shoot_g.shot_min=1
  - shoot_g.shot_max=13
  - shoot_g.lambda_ms=0.19384940480118054
  - lyapunov.steps=226
  - lyapunov.lr=0.0005979353663255583
  - shoot_f.steps=1213
  - shoot_f.lr=0.00031019568034685197
  - shoot_f.shot_min=3
  - shoot_f.shot_max=40
  - shoot_f.lambda_ms=0.0492964660863933
  - reproduce.steps=0
  - stride=10
  config_sha256: 45234529f377afd96995ec7f6bd8b47be0afdc9f617154cd84465e1d66435230
  note: 'Best of 34 trials (trial 26, RMSE 0.0082) of snmode tune --dataset rlasa2-spd:Sshape:ambient
    --solver ts --config spec:rlasa2-spd-Sshape-ambient-ts-std-pin --trials 40 --timeout 2900 --max-time-per-trial
    300 --out FILE 2026-12-17 at 9b65537, beside a multi:3 study and then a Leaf_1 study on the 2-core
    machine; record in results/tune/rlasa2-spd-Sshape-ambient-ts-std-pin.tune.json (trial 0, the base
    config: 0.01573 at this commit; its committed row, 0.01558, ran before 8d49c33). Row: python experiments/lasa.py
    comparison --families rlasa2-spd:ambient --only Sshape --solvers ts --config spec:rlasa2-spd-Sshape-ambient-ts-std-pin-retuned
    --out results/tuned-spd-retuned-1.csv'
rlasa2-spd-Sshape-ambient-ts-std-pin:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - tangent.steps=294
  - tangent.lr=0.016148055919154133
  - shoot_g.steps=483
  - shoot_g.lr=0.0026733968918693663
  - shoot_g.shot_min=1
  - shoot_g.shot_max=25
  - shoot_g.lambda_ms=0.3588197006536688
  - lyapunov.steps=205
  - lyapunov.lr=0.000578652057126712
  - shoot_f.steps=706
  - shoot_f.lr=0.00033302779148699086
  - shoot_f.shot_max=51
  - shoot_f.lambda_ms=0.2361460571389542
  - reproduce.steps=0
  - stride=10
  config_sha256: 456a677f27d964cb0fffbbbf72ae3c127fc32185c78b53c77ef947d141dfb9c7
  note: 'spec:rlasa2-spd-Sshape-ambient-ts (its header: how snmode tune found it) with standardize: scalar
    and pin_start: true added, not retuned (2026-12-17). Row: python experiments/lasa.py comparison --families
    rlasa2-spd:ambient --only Sshape --solvers ts --config spec:rlasa2-spd-Sshape-ambient-ts-std-pin --out
    results/tuned-spd-std.csv'
rlasa2-spd-Sshape-ambient-ts-wide-flr3-ev5:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=263
  - tangent.lr=0.021832536302154194
  - shoot_g.steps=4788
  - shoot_g.lr=0.0007060643863912408
  - shoot_g.shot_min=2
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.008900873172178704
  - lyapunov.steps=2200
  - lyapunov.lr=0.10173313300942077
  - shoot_f.steps=2800
  - shoot_f.lr=0.00010005992879620761
  - shoot_f.shot_min=2
  - shoot_f.shot_max=35
  - shoot_f.lambda_ms=0.10372811102309874
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: b399c99463306a77177edbd87568f5b6895b24525a81fab4dd0744c8b30dcc5a
  note: 'spec:rlasa2-spd-Sshape-ambient-ts-wide (not tuned; 0.006542) with 3 times stage 3''s learning
    rate (shoot_f.lr, back to that of the config the wide recipe started from) and stage 3 evaluated every
    5 steps instead of 50 (shoot_f.eval_every), nothing else. Its row''s stages end with g at 0.006917
    after 1b and f at 0.006848 after stage 2, so stage 3 is what has to improve f; with the recipe''s
    third of the rate it moved it only to 0.006542. Row: python experiments/lasa.py comparison --families
    rlasa2-spd:ambient --only Sshape --solvers ts --config spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-ev5
    --out results/tuned-spd-wide-7.csv'
rlasa2-spd-Sshape-ambient-ts-wide-flr3-f16-ms02-ev5:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=263
  - tangent.lr=0.021832536302154194
  - shoot_g.steps=4788
  - shoot_g.lr=0.0007060643863912408
  - shoot_g.shot_min=2
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.008900873172178704
  - lyapunov.steps=2200
  - lyapunov.lr=0.10173313300942077
  - shoot_f.steps=44800
  - shoot_f.lr=0.00010005992879620761
  - shoot_f.shot_min=2
  - shoot_f.shot_max=35
  - shoot_f.lambda_ms=0.02074562220461975
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: a1550196aef56e59434cf302e29383c0dfab6a4eb330691f14ba258adbc9718a
  note: 'spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ms02-ev5 (not tuned; 0.005026) with 2 times stage
    3''s steps (shoot_f.steps 22400 -> 44800, 16 times those of -wide-flr3-ev5), nothing else: at the
    continuity weight times 0.3, 2 times the steps had given 0.004902 (-f16-ms03) from 0.005075 (-f8-ms03).
    Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Sshape --solvers ts
    --config spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f16-ms02-ev5 --out results/tuned-spd-wide-28.csv'
rlasa2-spd-Sshape-ambient-ts-wide-flr3-f16-ms03-ev5:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=263
  - tangent.lr=0.021832536302154194
  - shoot_g.steps=4788
  - shoot_g.lr=0.0007060643863912408
  - shoot_g.shot_min=2
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.008900873172178704
  - lyapunov.steps=2200
  - lyapunov.lr=0.10173313300942077
  - shoot_f.steps=44800
  - shoot_f.lr=0.00010005992879620761
  - shoot_f.shot_min=2
  - shoot_f.shot_max=35
  - shoot_f.lambda_ms=0.03111843330692962
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: 80053132827a0f2db69b77a62a5cee2f4145df64ccd9181fc99e0bd27af3f1b5
  note: 'spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ms03-ev5 (not tuned; 0.005075) with 2 times stage
    3''s steps (shoot_f.steps 22400 -> 44800, 16 times those of -wide-flr3-ev5), nothing else: 4 and 8
    times them had given 0.005432 and 0.00535 at the continuity weight as it was. Row: python experiments/lasa.py
    comparison --families rlasa2-spd:ambient --only Sshape --solvers ts --config spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f16-ms03-ev5
    --out results/tuned-spd-wide-24.csv'
rlasa2-spd-Sshape-ambient-ts-wide-flr3-f2-ev5:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=263
  - tangent.lr=0.021832536302154194
  - shoot_g.steps=4788
  - shoot_g.lr=0.0007060643863912408
  - shoot_g.shot_min=2
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.008900873172178704
  - lyapunov.steps=2200
  - lyapunov.lr=0.10173313300942077
  - shoot_f.steps=5600
  - shoot_f.lr=0.00010005992879620761
  - shoot_f.shot_min=2
  - shoot_f.shot_max=35
  - shoot_f.lambda_ms=0.10372811102309874
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: e1a8353b2cc1814ee86a4b6350ee89464dc06daeadebf64703c9779eb70c23d9
  note: 'spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-ev5 (not tuned; 0.006103) with 2 times stage 3''s
    steps (shoot_f.steps 2800 -> 5600), nothing else: stage 3 is where Sshape''s f improves (g 0.006917
    after 1b, f 0.006848 after stage 2 in both), and it was still improving at its end. Row: python experiments/lasa.py
    comparison --families rlasa2-spd:ambient --only Sshape --solvers ts --config spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f2-ev5
    --out results/tuned-spd-wide-8.csv'
rlasa2-spd-Sshape-ambient-ts-wide-flr3-f32-ms02-ev5:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=263
  - tangent.lr=0.021832536302154194
  - shoot_g.steps=4788
  - shoot_g.lr=0.0007060643863912408
  - shoot_g.shot_min=2
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.008900873172178704
  - lyapunov.steps=2200
  - lyapunov.lr=0.10173313300942077
  - shoot_f.steps=89600
  - shoot_f.lr=0.00010005992879620761
  - shoot_f.shot_min=2
  - shoot_f.shot_max=35
  - shoot_f.lambda_ms=0.02074562220461975
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: 5cf4dcf18bb55d3ab60b8cb2188e4381544c520a347f167a619180a5b51601b7
  note: 'spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ms02-ev5 (not tuned; 0.005026) with 4 times stage
    3''s steps (shoot_f.steps 22400 -> 89600, 32 times those of -wide-flr3-ev5), nothing else: at the
    continuity weight times 0.3, 2 times the steps had given 0.004902 (-f16-ms03) from 0.005075 (-f8-ms03).
    Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Sshape --solvers ts
    --config spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f32-ms02-ev5 --out results/tuned-spd-wide-29.csv'
rlasa2-spd-Sshape-ambient-ts-wide-flr3-f4-ev5:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=263
  - tangent.lr=0.021832536302154194
  - shoot_g.steps=4788
  - shoot_g.lr=0.0007060643863912408
  - shoot_g.shot_min=2
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.008900873172178704
  - lyapunov.steps=2200
  - lyapunov.lr=0.10173313300942077
  - shoot_f.steps=11200
  - shoot_f.lr=0.00010005992879620761
  - shoot_f.shot_min=2
  - shoot_f.shot_max=35
  - shoot_f.lambda_ms=0.10372811102309874
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: aee9f2a44c025c081415fdc71bd12f5b55bc576e8f1b71a0f3758895da74fd02
  note: 'spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f2-ev5 (not tuned; 0.005667) with 2 times stage 3''s
    steps again (shoot_f.steps 5600 -> 11200, 4 times those of -wide-flr3-ev5), nothing else: doubling
    them had taken f from 0.006103 to 0.005667. Row: python experiments/lasa.py comparison --families
    rlasa2-spd:ambient --only Sshape --solvers ts --config spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f4-ev5
    --out results/tuned-spd-wide-10.csv'
rlasa2-spd-Sshape-ambient-ts-wide-flr3-f4-ms01-ev5:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=263
  - tangent.lr=0.021832536302154194
  - shoot_g.steps=4788
  - shoot_g.lr=0.0007060643863912408
  - shoot_g.shot_min=2
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.008900873172178704
  - lyapunov.steps=2200
  - lyapunov.lr=0.10173313300942077
  - shoot_f.steps=11200
  - shoot_f.lr=0.00010005992879620761
  - shoot_f.shot_min=2
  - shoot_f.shot_max=35
  - shoot_f.lambda_ms=0.010372811102309875
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: 3367cd3b2a549b90185518daa29d3ea093ecb9d9105b02f5b64f0a779f6d47bc
  note: 'spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f4-ev5 (not tuned; 0.005432) with stage 3''s continuity
    weight times 0.1 (shoot_f.lambda_ms 0.1037 -> 0.01037), nothing else: the same change took Multi_Models_3''s
    d3-g3-f3-ev5 config from 0.002195 to 0.001947 (-ms01). Row: python experiments/lasa.py comparison
    --families rlasa2-spd:ambient --only Sshape --solvers ts --config spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f4-ms01-ev5
    --out results/tuned-spd-wide-16.csv'
rlasa2-spd-Sshape-ambient-ts-wide-flr3-f4-ms3-ev5:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=263
  - tangent.lr=0.021832536302154194
  - shoot_g.steps=4788
  - shoot_g.lr=0.0007060643863912408
  - shoot_g.shot_min=2
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.008900873172178704
  - lyapunov.steps=2200
  - lyapunov.lr=0.10173313300942077
  - shoot_f.steps=11200
  - shoot_f.lr=0.00010005992879620761
  - shoot_f.shot_min=2
  - shoot_f.shot_max=35
  - shoot_f.lambda_ms=0.3111843330692962
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: 083e2286e60c89d7d5e411bf2291d6c9efec4dca061264c8661d8c6220d6910d
  note: 'spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f4-ev5 (not tuned; 0.005432) with stage 3''s continuity
    weight times 3 (shoot_f.lambda_ms 0.1037 -> 0.3112), nothing else: times 0.1 (-ms01) gave 0.00558.
    Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Sshape --solvers ts
    --config spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f4-ms3-ev5 --out results/tuned-spd-wide-19.csv'
rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ev5:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=263
  - tangent.lr=0.021832536302154194
  - shoot_g.steps=4788
  - shoot_g.lr=0.0007060643863912408
  - shoot_g.shot_min=2
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.008900873172178704
  - lyapunov.steps=2200
  - lyapunov.lr=0.10173313300942077
  - shoot_f.steps=22400
  - shoot_f.lr=0.00010005992879620761
  - shoot_f.shot_min=2
  - shoot_f.shot_max=35
  - shoot_f.lambda_ms=0.10372811102309874
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: 5f942a46bc3fb7ff85e5321d0bf7f16e287d0889a3502ec9d4e934deaaab044d
  note: 'spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f4-ev5 (not tuned; 0.005432) with 2 times stage 3''s
    steps again (shoot_f.steps 11200 -> 22400, 8 times those of -wide-flr3-ev5), nothing else: 2 and 4
    times them had given 0.005667 and 0.005432. Row: python experiments/lasa.py comparison --families
    rlasa2-spd:ambient --only Sshape --solvers ts --config spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ev5
    --out results/tuned-spd-wide-21.csv'
rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ms01-ev5:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=263
  - tangent.lr=0.021832536302154194
  - shoot_g.steps=4788
  - shoot_g.lr=0.0007060643863912408
  - shoot_g.shot_min=2
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.008900873172178704
  - lyapunov.steps=2200
  - lyapunov.lr=0.10173313300942077
  - shoot_f.steps=22400
  - shoot_f.lr=0.00010005992879620761
  - shoot_f.shot_min=2
  - shoot_f.shot_max=35
  - shoot_f.lambda_ms=0.010372811102309875
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: 3e56d1631018a08d3ba62a64f92b6ffbd1ac11ec979d29d0332cb072a2f65cf4
  note: 'spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ev5 (not tuned; 0.00535) with stage 3''s continuity
    weight times 0.1 (shoot_f.lambda_ms 0.1037 -> 0.01037), nothing else: times 0.3 had given 0.005075
    (-f8-ms03), and on CShape times 0.1 with more steps gave 0.006019 (-f4-ms01). Row: python experiments/lasa.py
    comparison --families rlasa2-spd:ambient --only Sshape --solvers ts --config spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ms01-ev5
    --out results/tuned-spd-wide-23.csv'
rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ms02-ev5:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=263
  - tangent.lr=0.021832536302154194
  - shoot_g.steps=4788
  - shoot_g.lr=0.0007060643863912408
  - shoot_g.shot_min=2
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.008900873172178704
  - lyapunov.steps=2200
  - lyapunov.lr=0.10173313300942077
  - shoot_f.steps=22400
  - shoot_f.lr=0.00010005992879620761
  - shoot_f.shot_min=2
  - shoot_f.shot_max=35
  - shoot_f.lambda_ms=0.02074562220461975
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: 41e053737fbb79d4497cf9463c3e46b2a4aad7f779cb91bee361c7a8e5f5301a
  note: 'spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ev5 (not tuned; 0.00535) with stage 3''s continuity
    weight times 0.2 (shoot_f.lambda_ms 0.1037 -> 0.02075), nothing else: times 0.3 and 0.1 had given
    0.005075 (-f8-ms03) and 0.005206 (-f8-ms01). Row: python experiments/lasa.py comparison --families
    rlasa2-spd:ambient --only Sshape --solvers ts --config spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ms02-ev5
    --out results/tuned-spd-wide-27.csv'
rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ms03-ev5:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=263
  - tangent.lr=0.021832536302154194
  - shoot_g.steps=4788
  - shoot_g.lr=0.0007060643863912408
  - shoot_g.shot_min=2
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.008900873172178704
  - lyapunov.steps=2200
  - lyapunov.lr=0.10173313300942077
  - shoot_f.steps=22400
  - shoot_f.lr=0.00010005992879620761
  - shoot_f.shot_min=2
  - shoot_f.shot_max=35
  - shoot_f.lambda_ms=0.03111843330692962
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: fc59ae233c66de3e6c72e5bd20ee7296f103d9ccb958d3b3f2ab18d48e63eab9
  note: 'spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ev5 (not tuned; 0.00535) with stage 3''s continuity
    weight times 0.3 (shoot_f.lambda_ms 0.1037 -> 0.03112), nothing else: on CShape times 0.1 came out
    better with more steps (-f4-ms01, 0.006019). Row: python experiments/lasa.py comparison --families
    rlasa2-spd:ambient --only Sshape --solvers ts --config spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ms03-ev5
    --out results/tuned-spd-wide-22.csv'
rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ms03-lf001-ev5:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=263
  - tangent.lr=0.021832536302154194
  - shoot_g.steps=4788
  - shoot_g.lr=0.0007060643863912408
  - shoot_g.shot_min=2
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.008900873172178704
  - lyapunov.steps=2200
  - lyapunov.lr=0.10173313300942077
  - shoot_f.steps=22400
  - shoot_f.lr=0.00010005992879620761
  - shoot_f.lr_final=0.01
  - shoot_f.shot_min=2
  - shoot_f.shot_max=35
  - shoot_f.lambda_ms=0.03111843330692962
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: f03606062ee5944f4b5200f5ace546a7a396cb0c26df253373455b7157addbb8
  note: 'spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ms03-ev5 (not tuned; 0.005075) with stage 3''s
    learning rate decayed by its cosine to 0.01 of itself instead of 0.1 (shoot_f.lr_final), nothing else:
    twice the learning rate had given 0.005091 (-flr6-f8-ms03), so this tries a smaller one at the end.
    Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Sshape --solvers ts
    --config spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ms03-lf001-ev5 --out results/tuned-spd-wide-26.csv'
rlasa2-spd-Sshape-ambient-ts-wide-flr6-f8-ms03-ev5:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=263
  - tangent.lr=0.021832536302154194
  - shoot_g.steps=4788
  - shoot_g.lr=0.0007060643863912408
  - shoot_g.shot_min=2
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.008900873172178704
  - lyapunov.steps=2200
  - lyapunov.lr=0.10173313300942077
  - shoot_f.steps=22400
  - shoot_f.lr=0.00020011985759241523
  - shoot_f.shot_min=2
  - shoot_f.shot_max=35
  - shoot_f.lambda_ms=0.03111843330692962
  - shoot_f.eval_every=5
  - reproduce.steps=0
  - stride=10
  config_sha256: 43b3a898f6271693e96386d96baa97f6d343d9e71c234ae9ee49f4ed18a3599d
  note: 'spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ms03-ev5 (not tuned; 0.005075) with 2 times stage
    3''s learning rate (shoot_f.lr 1.0006e-4 -> 2.0012e-4, 6 times that of -wide), nothing else: that
    of -wide-flr3-ev5 (times 3 that of -wide) was set for its 2800 stage-3 steps, not for 22400. Row:
    python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Sshape --solvers ts --config
    spec:rlasa2-spd-Sshape-ambient-ts-wide-flr6-f8-ms03-ev5 --out results/tuned-spd-wide-25.csv'
rlasa2-spd-Sshape-ambient-ts-wide:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=263
  - tangent.lr=0.021832536302154194
  - shoot_g.steps=4788
  - shoot_g.lr=0.0007060643863912408
  - shoot_g.shot_min=2
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.008900873172178704
  - lyapunov.steps=2200
  - lyapunov.lr=0.10173313300942077
  - shoot_f.steps=2800
  - shoot_f.lr=3.335330959873587e-05
  - shoot_f.shot_min=2
  - shoot_f.shot_max=35
  - shoot_f.lambda_ms=0.10372811102309874
  - reproduce.steps=0
  - stride=10
  config_sha256: 1e12a910f65d13fbadff9d7fcc25f3b074a700831dc451cc7aae5d3cc034cbf0
  note: 'spec:rlasa2-spd-Sshape-ambient-ts-from-mm3 with wider networks, longer stages and a heavier stage-2
    projection term, nothing tuned: model.hidden, feature_hidden, icnn_hidden 64 -> 128; the learning
    rates of tangent, shoot_g and shoot_f divided by 3; 4 times the steps of shoot_g (1197 -> 4788), lyapunov
    (550 -> 2200) and shoot_f (700 -> 2800); lyapunov_projection 1 -> 10. The same recipe on each SPD
    shape, found on Sshape (2026-12-18): there rlasa2-spd-Sshape-ambient-ts- from-mm3.yaml (64 units)
    ends stage 1b with g at 0.01104 and stage 2 with f at 0.01503 (final 0.008016), and spec:rlasa2-spd-Sshape-ambient-ts-wide
    ends them at 0.00692 and 0.00685 (final 0.006542): the "RMSE at the end of each stage" line of `snmode
    train --dataset rlasa2-spd:Sshape:ambient --config CONFIG --out M.npz`. Row: python experiments/lasa.py
    comparison --families rlasa2-spd:ambient --only Sshape --solvers ts --config spec:rlasa2-spd-Sshape-ambient-ts-wide
    --out results/tuned-spd-wide-2.csv'
rlasa2-spd-Sshape-ambient-ts:
  dataset: rlasa2-spd:Sshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - standardize=none
  - pin_start=false
  - tangent.steps=294
  - tangent.lr=0.016148055919154133
  - shoot_g.steps=483
  - shoot_g.lr=0.0026733968918693663
  - shoot_g.shot_min=1
  - shoot_g.shot_max=25
  - shoot_g.lambda_ms=0.3588197006536688
  - lyapunov.steps=205
  - lyapunov.lr=0.000578652057126712
  - shoot_f.steps=706
  - shoot_f.lr=0.00033302779148699086
  - shoot_f.shot_max=51
  - shoot_f.lambda_ms=0.2361460571389542
  - reproduce.steps=0
  - stride=10
  config_sha256: 13754fec59e18c6d14398b71b30959b7386a14fcb75ffa42c1083069a0b2a760
  note: 'Best of 22 trials of snmode tune --dataset rlasa2-spd:Sshape:ambient --solver ts --trials 40
    --timeout 1800 --max-time-per-trial 300 --out FILE 2026-12-17, two studies side by side on the 2-core
    machine; record in results/tune/rlasa2-spd-Sshape-ambient-ts.tune.json. RMSE 0.0237 in the study (the
    default config: 0.0299). Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only Sshape --solvers ts --config spec:rlasa2-spd-Sshape-ambient-ts --out results/tuned-spd.csv'
rlasa2-spd-Zshape-ambient-ts-from-mm3:
  dataset: rlasa2-spd:Zshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - tangent.steps=246
  - tangent.lr=0.057578906525895084
  - shoot_g.steps=394
  - shoot_g.lr=0.001221377202368214
  - shoot_g.shot_min=2
  - shoot_g.shot_max=15
  - shoot_g.lambda_ms=0.007273771132593574
  - lyapunov.steps=247
  - lyapunov.lr=0.055049663132678915
  - shoot_f.steps=1157
  - shoot_f.lr=0.0004913529716354739
  - shoot_f.shot_min=2
  - shoot_f.shot_max=20
  - shoot_f.lambda_ms=0.047594918788025235
  - reproduce.steps=0
  - stride=10
  config_sha256: bcbd025ea5dc8cdf030937d930e896ceefdb65cf2cd710c687b2119a744f4b1c
  note: 'snmode tune: trial 36, RMSE 0.00671457, the best of 52 complete trials (53 in all) of study rlasa2-spd-Zshape-ambient-ts
    in sqlite:////tmp/s17/tune/rlasa2-spd-Zshape-ambient-ts-mm3.db, trained in 60.9 s at ceb7e52df1c0
    on vm (x86_64, 2 CPUs, Linux). Base config: spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned;
    its trial 0: RMSE 0.00758198. Record: results/tune/rlasa2-spd-Zshape-ambient-ts-from-mm3.tune.json.
    The commands that ran the study''s trials: snmode tune --dataset rlasa2-spd:Zshape:ambient --solver
    ts --config spec:rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned --trials 60 --timeout 5800 --max-time-per-trial
    420 --sampler-seed 0 --out /tmp/s17/tune/rlasa2-spd-Zshape-ambient-ts-mm3.yaml Train it: snmode train
    --dataset rlasa2-spd:Zshape:ambient --config spec:rlasa2-spd-Zshape-ambient-ts-from-mm3 --seed 0 --out
    MODEL.npz Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Zshape --solvers
    ts --config spec:rlasa2-spd-Zshape-ambient-ts-from-mm3 --out results/tuned-spd-from-mm3.csv'
rlasa2-spd-Zshape-ambient-ts-pin:
  dataset: rlasa2-spd:Zshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - standardize=none
  - tangent.steps=284
  - tangent.lr=0.010298830357866634
  - shoot_g.steps=273
  - shoot_g.lr=0.0012390050615398278
  - shoot_g.shot_min=2
  - shoot_g.shot_max=28
  - shoot_g.lambda_ms=0.8115828290244215
  - lyapunov.steps=269
  - lyapunov.lr=0.0003643228403010924
  - shoot_f.steps=642
  - shoot_f.lr=0.0004850314956079683
  - shoot_f.shot_min=15
  - shoot_f.shot_max=55
  - shoot_f.lambda_ms=0.8710533409552492
  - reproduce.steps=0
  - stride=10
  config_sha256: ab457365ed214c287c7fb59be16101633ce1d73d66b91517c57a34464d5106d6
  note: 'spec:rlasa2-spd-Zshape-ambient-ts (its header: how snmode tune found it) with pin_start: true
    added, not retuned (2026-12-17). Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only Zshape --solvers ts --config spec:rlasa2-spd-Zshape-ambient-ts-pin --out results/tuned-spd-pin.csv'
rlasa2-spd-Zshape-ambient-ts-std-pin-retuned:
  dataset: rlasa2-spd:Zshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - tangent.steps=154
  - tangent.lr=0.025588822181653627
  - shoot_g.steps=346
  - shoot_g.lr=0.002670585652341371
  - shoot_g.shot_min=1
  - shoot_g.shot_max=18
  - shoot_g.lambda_ms=0.34688821992898417
  - lyapunov.steps=297
  - lyapunov.lr=0.000194494776008544
  - shoot_f.steps=1264
  - shoot_f.lr=0.00036557203595215357
  - shoot_f.shot_min=5
  - shoot_f.shot_max=31
  - shoot_f.lambda_ms=0.18308964668967978
  - reproduce.steps=0
  - stride=10
  config_sha256: 0c71dee9ee2ea7163ca831615d14416cf8fbe515f3b0aa774d682eda57f800c0
  note: 'Best of 17 trials (trial 4, RMSE 0.0099) of snmode tune --dataset rlasa2-spd:Zshape:ambient --solver
    ts --config spec:rlasa2-spd-Zshape-ambient-ts-std-pin --trials 30 --timeout 1500 --max-time-per-trial
    300 --out FILE 2026-12-17, beside a multi:3 study on the 2-core machine; record in results/tune/rlasa2-spd-Zshape-ambient-ts-std-pin.tune.json
    (trial 0, the base config: 0.0161). Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only Zshape --solvers ts --config spec:rlasa2-spd-Zshape-ambient-ts-std-pin-retuned --out results/tuned-spd-retuned.csv'
rlasa2-spd-Zshape-ambient-ts-std-pin:
  dataset: rlasa2-spd:Zshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - tangent.steps=284
  - tangent.lr=0.010298830357866634
  - shoot_g.steps=273
  - shoot_g.lr=0.0012390050615398278
  - shoot_g.shot_min=2
  - shoot_g.shot_max=28
  - shoot_g.lambda_ms=0.8115828290244215
  - lyapunov.steps=269
  - lyapunov.lr=0.0003643228403010924
  - shoot_f.steps=642
  - shoot_f.lr=0.0004850314956079683
  - shoot_f.shot_min=15
  - shoot_f.shot_max=55
  - shoot_f.lambda_ms=0.8710533409552492
  - reproduce.steps=0
  - stride=10
  config_sha256: 1c6fc8ff8b9d017043b3abe1cfa3bb2928298980ab10333bddfc5a8be02b0f25
  note: 'spec:rlasa2-spd-Zshape-ambient-ts (its header: how snmode tune found it) with standardize: scalar
    and pin_start: true added, not retuned (2026-12-17). Row: python experiments/lasa.py comparison --families
    rlasa2-spd:ambient --only Zshape --solvers ts --config spec:rlasa2-spd-Zshape-ambient-ts-std-pin --out
    results/tuned-spd-std.csv'
rlasa2-spd-Zshape-ambient-ts-wide:
  dataset: rlasa2-spd:Zshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - model.hidden=128
  - model.feature_hidden=128
  - model.icnn_hidden=128
  - method=euler
  - lyapunov_projection=10.0
  - lyapunov_keep_best=false
  - tangent.steps=246
  - tangent.lr=0.019192968841965027
  - shoot_g.steps=1576
  - shoot_g.lr=0.000407125734122738
  - shoot_g.shot_min=2
  - shoot_g.shot_max=15
  - shoot_g.lambda_ms=0.007273771132593574
  - lyapunov.steps=988
  - lyapunov.lr=0.055049663132678915
  - shoot_f.steps=4628
  - shoot_f.lr=0.00016378432387849132
  - shoot_f.shot_min=2
  - shoot_f.shot_max=20
  - shoot_f.lambda_ms=0.047594918788025235
  - reproduce.steps=0
  - stride=10
  config_sha256: 27af3211219979d2e6e7a3a7ae188e70070b45970dec666919180d91b896d518
  note: 'spec:rlasa2-spd-Zshape-ambient-ts-from-mm3 with wider networks, longer stages and a heavier stage-2
    projection term, nothing tuned: model.hidden, feature_hidden, icnn_hidden 64 -> 128; the learning
    rates of tangent, shoot_g and shoot_f divided by 3; 4 times the steps of shoot_g (394 -> 1576), lyapunov
    (247 -> 988) and shoot_f (1157 -> 4628); lyapunov_projection 1 -> 10. The same recipe on each SPD
    shape, found on Sshape (2026-12-18): there rlasa2-spd-Sshape-ambient-ts- from-mm3.yaml (64 units)
    ends stage 1b with g at 0.01104 and stage 2 with f at 0.01503 (final 0.008016), and spec:rlasa2-spd-Sshape-ambient-ts-wide
    ends them at 0.00692 and 0.00685 (final 0.006542): the "RMSE at the end of each stage" line of `snmode
    train --dataset rlasa2-spd:Sshape:ambient --config CONFIG --out M.npz`. Row: python experiments/lasa.py
    comparison --families rlasa2-spd:ambient --only Zshape --solvers ts --config spec:rlasa2-spd-Zshape-ambient-ts-wide
    --out results/tuned-spd-wide.csv Fine-tuned for 1000 steps on the reproduction loss after training
    (RMSE 0.00602 -> 0.004062), its row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only Zshape --solvers ts --config spec:rlasa2-spd-Zshape-ambient-ts-wide --fine-tune 1000 --out
    results/finetune-tuned-spd.csv'
rlasa2-spd-Zshape-ambient-ts:
  dataset: rlasa2-spd:Zshape:ambient
  manifold: SPD2
  sets:
  - model.body_frame=false
  - solver=ts
  - model.chart=false
  - model.centered=false
  - method=euler
  - lyapunov_keep_best=false
  - standardize=none
  - pin_start=false
  - tangent.steps=284
  - tangent.lr=0.010298830357866634
  - shoot_g.steps=273
  - shoot_g.lr=0.0012390050615398278
  - shoot_g.shot_min=2
  - shoot_g.shot_max=28
  - shoot_g.lambda_ms=0.8115828290244215
  - lyapunov.steps=269
  - lyapunov.lr=0.0003643228403010924
  - shoot_f.steps=642
  - shoot_f.lr=0.0004850314956079683
  - shoot_f.shot_min=15
  - shoot_f.shot_max=55
  - shoot_f.lambda_ms=0.8710533409552492
  - reproduce.steps=0
  - stride=10
  config_sha256: 51cde3e27fad5aa6eb128498fd5f341d15129e32dcd0dda26b79eecd616c0739
  note: 'Best of 22 trials of snmode tune --dataset rlasa2-spd:Zshape:ambient --solver ts --trials 40
    --timeout 1800 --max-time-per-trial 300 --out FILE 2026-12-17, two studies side by side on the 2-core
    machine; record in results/tune/rlasa2-spd-Zshape-ambient-ts.tune.json. RMSE 0.0327 in the study (the
    default config: 0.0373). Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient
    --only Zshape --solvers ts --config spec:rlasa2-spd-Zshape-ambient-ts --out results/tuned-spd.csv'
s3-paper-v:
  dataset: rlasa-s3, rlasa2-s3:legible (every shape)
  manifold: S3
  sets:
  - model.centered=false
  config_sha256: 092ac83befe5ff9b98c79b1014ac7802d726efa017533186ed6dce311b850e5f
  note: 'The S3 default with the paper''s V (an ICNN not centred at x_e), the default before
    stop 29: the side-by-side baseline of the centred default on the same machine. Row: python
    experiments/lasa.py comparison --families rlasa-s3,rlasa2-s3:legible --solvers exp --config
    spec:s3-paper-v --out results/paper-v-s3.csv'
