backends: [csv, wandb]
wandb_mode: offline
