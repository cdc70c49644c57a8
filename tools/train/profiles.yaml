# Sizes of the training pipeline (tools/train-all --profile NAME; cahsor_train.study --profile).
# collect: simulated seconds per world of each set (hunter-sim collect, tools/sim/README.md);
#          `explore` drives the held-out-location worlds over every terrain type, gravel and mud
#          included (the evaluation of unknown terrain), the others keep to the training types.
# dataset: the builder's parameters that differ from its defaults (tools/dataset/README.md).
# train:   epochs, global batch (split over the processes under torchrun), AdamW settings.
# The default (tools/train-all): sized for this 2-core machine shared with other work (about
# 30 ms per 64 x 64 patch through the vision encoder forward and backward under that load), so
# that the whole chain stays within the 90 minutes the issue allows.
full:
  collect:
    train: {seeds: [1, 2, 3, 4], seconds: 150}
    val: {seeds: [101, 102], seconds: 75}
    heldout: {seeds: [901, 902, 903, 904], seconds: 60}
    explore: {seeds: [901, 902, 903, 904], seconds: 60}
  dataset:
    sampling: {rate_hz: 5.0}
    output: {shard_samples: 256}
  train:
    tron: {epochs: 3, batch: 128, lr: 5.0e-4, weight_decay: 5.0e-5}
    sterling: {epochs: 3, batch: 128, lr: 3.0e-4, weight_decay: 1.0e-6, amsgrad: true, clip: 10.0}
    heads: {epochs: 30, batch: 256, lr: 5.0e-4, weight_decay: 0.01, amsgrad: true}
    e2e: {epochs: 3, batch: 128, lr: 5.0e-4, weight_decay: 0.01, amsgrad: true}

# Three times the data and twice the epochs: for a machine with more cores or a GPU (about 3 h
# on this one; not run here). tools/train-all --profile large
large:
  collect:
    train: {seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12], seconds: 150}
    val: {seeds: [101, 102, 103, 104], seconds: 75}
    heldout: {seeds: [901, 902, 903, 904], seconds: 75}
    explore: {seeds: [901, 902, 903, 904], seconds: 75}
  dataset:
    sampling: {rate_hz: 5.0}
    output: {shard_samples: 256}
  train:
    tron: {epochs: 6, batch: 128, lr: 5.0e-4, weight_decay: 5.0e-5}
    sterling: {epochs: 6, batch: 128, lr: 3.0e-4, weight_decay: 1.0e-6, amsgrad: true, clip: 10.0}
    heads: {epochs: 40, batch: 256, lr: 5.0e-4, weight_decay: 0.01, amsgrad: true}
    e2e: {epochs: 6, batch: 128, lr: 5.0e-4, weight_decay: 0.01, amsgrad: true}

# The whole chain, tiny: what CI runs (a weight file the C++ loader must accept and agree on).
quick:
  collect:
    train: {seeds: [1, 2], seconds: 12}
    val: {seeds: [101], seconds: 8}
    heldout: {seeds: [901], seconds: 12}
    explore: {seeds: [902], seconds: 12}
  dataset:
    sampling: {rate_hz: 5.0}
    output: {shard_samples: 64}
  train:
    tron: {epochs: 1, batch: 32, lr: 5.0e-4, weight_decay: 5.0e-5}
    sterling: {epochs: 1, batch: 32, lr: 3.0e-4, weight_decay: 1.0e-6, amsgrad: true, clip: 10.0}
    heads: {epochs: 2, batch: 32, lr: 5.0e-4, weight_decay: 0.01, amsgrad: true}
    e2e: {epochs: 1, batch: 32, lr: 5.0e-4, weight_decay: 0.01, amsgrad: true}

# The scale-out check (cahsor_train.ddp_check): TRON and the VSI heads on 1 and on 2 processes,
# on data of its own (tools/train-all --profile ddp --until dataset), small enough to train twice.
ddp:
  collect:
    train: {seeds: [1, 2], seconds: 45}
    val: {seeds: [101], seconds: 30}
    heldout: {seeds: [901], seconds: 20}
  dataset:
    sampling: {rate_hz: 5.0}
    output: {shard_samples: 32}
  train:
    tron: {epochs: 4, batch: 32, lr: 5.0e-4, weight_decay: 5.0e-5}
    heads: {epochs: 10, batch: 64, lr: 5.0e-4, weight_decay: 0.01, amsgrad: true}

# Unit tests on the synthetic fixture (cahsor_train/synthetic.py).
test:
  train:
    tron: {epochs: 2, batch: 16, lr: 1.0e-3, weight_decay: 5.0e-5}
    sterling: {epochs: 1, batch: 16, lr: 1.0e-3, weight_decay: 1.0e-6, amsgrad: true, clip: 10.0}
    heads: {epochs: 3, batch: 16, lr: 1.0e-3, weight_decay: 0.01, amsgrad: true}
    e2e: {epochs: 1, batch: 16, lr: 1.0e-3, weight_decay: 0.01, amsgrad: true}
