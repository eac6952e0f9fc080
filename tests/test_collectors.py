"""The collectors of ``algo.collector``: batch layout, weight sync, training, bad input."""

import pytest
import torch
from torchrl.modules import set_recurrent_mode

from sda.config import PPOConfig
from sda.train.distributed import Ranks
from tests.test_train import read_curve, trainer

pytestmark = pytest.mark.slow  # trains, learns or starts processes: not in the quick loop


def largest_log_ratio(t, data) -> float:
    """max |log pi_learner(a) - log pi_collector(a)| over a batch: 0 (to float precision)
    when the workers acted with the learner's weights."""
    with torch.no_grad(), set_recurrent_mode(True):
        log_prob = t.agent.actor.get_dist(data.clone()).log_prob(data["action"])
    return (log_prob - data["action_log_prob"]).abs().max().item()


# Batches after an update that may still have been collected with the old weights: the
# overlapped workers are a batch ahead of the learner (and one more may be in the queue).
LAGGING_BATCHES = {"multi_sync": 0, "distributed": 0, "overlapped": 2}


@pytest.mark.parametrize("kind", sorted(LAGGING_BATCHES))
def test_workers_act_with_the_learners_weights_after_an_update(tmp_path, kind):
    """The first batch is the learner's policy; after an update (and a new segment, which
    must not stop the workers), the next batch, or for ``overlapped`` the first batch
    started after the update, is the new policy."""
    t = trainer(tmp_path, algo=PPOConfig(num_envs=2, workers=2, collector=kind, rollout_steps=16))
    collector = t.make_collector()
    try:
        t.start_segment(collector)
        batches = iter(collector)
        before = next(batches)
        assert before.batch_size == (4, 16)  # [workers x envs, steps], whatever the collector
        # the two workers play different episodes (their env seeds differ)
        assert not torch.equal(before["human_pos"][0, 0], before["human_pos"][2, 0])
        assert largest_log_ratio(t, before) < 1e-3
        with torch.no_grad():
            for p in t.agent.modules.parameters():
                p.add_(0.05 * torch.randn_like(p))
        collector.update_policy_weights_()
        t.start_segment(collector)
        after = [next(batches) for _ in range(LAGGING_BATCHES[kind] + 1)][-1]
    finally:
        collector.shutdown()
    assert largest_log_ratio(t, after) < 1e-3  # the new weights reached every worker
    assert largest_log_ratio(t, before) > 1e-2  # and they do differ from the old ones


@pytest.mark.parametrize("kind", ["overlapped", "distributed"])
def test_worker_collection_trains_checkpoints_and_resumes(tmp_path, kind):
    algo = PPOConfig(num_envs=2, workers=2, collector=kind, rollout_steps=16)
    t = trainer(tmp_path, frames=128, algo=algo)
    t.train()
    assert [p.name for p in t.checkpoints.all()] == ["ckpt_000000000064.pt", "ckpt_000000000128.pt"]
    assert [frames for frames, _ in read_curve(tmp_path, "train/loss_objective")] == [64, 128]
    resumed = trainer(tmp_path, frames=192, algo=algo)
    resumed.resume()
    resumed.train()
    assert [frames for frames, _ in read_curve(tmp_path, "train/loss_objective")] == [64, 128, 192]


def test_bad_collector_settings_are_refused():
    with pytest.raises(ValueError, match="algo.launcher='ssh' is invalid"):
        PPOConfig(collector="distributed", launcher="ssh")
    with pytest.raises(ValueError, match="algo.collector='ray' is invalid"):
        PPOConfig(collector="ray")


def test_distributed_collection_under_torchrun_is_refused(tmp_path):
    with pytest.raises(ValueError, match="algo.collector=distributed under torchrun"):
        trainer(tmp_path, algo=PPOConfig(collector="distributed", workers=2, num_envs=2, rollout_steps=16),
                ranks=Ranks(rank=0, world=2))


def test_slurm_settings_compose_into_the_typed_config():
    from hydra import compose, initialize_config_dir

    from sda.config import register_configs, train_config
    from tests.test_train_entry import ROOT
    register_configs()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        node = compose("config", overrides=["+exp=traj20", "algo.collector=distributed", "algo.workers=8",
                                            "algo.launcher=submitit", "+algo.slurm.partition=cpu",
                                            "+algo.slurm.timeout_min=600", "total_frames=16384",
                                            "checkpoint_every=16384"])
    algo = train_config(node).algo
    assert algo.slurm == {"partition": "cpu", "timeout_min": 600} and algo.frames_per_batch == 32 * 8 * 64


def test_torchrls_private_carrier_is_read_in_one_place_that_names_the_version_it_needs():
    """An exact mid-segment resume reads the tensordict TorchRL's Collector carries between
    batches (``_carrier``, private): only ``sda.train.collectors`` touches it, and a TorchRL
    without it is refused by name instead of failing somewhere inside a resume."""
    from pathlib import Path

    import torchrl

    from sda.train import collectors
    root = Path(collectors.__file__).resolve().parents[1]
    touching = sorted(str(p.relative_to(root)) for p in root.rglob("*.py") if "._carrier" in p.read_text())
    assert touching == ["train/collectors.py"]
    with pytest.raises(RuntimeError, match=f"torchrl {torchrl.__version__}'s Collector keeps no '_carrier'.*"
                                           f"Pin torchrl {collectors.CARRIER_TORCHRL}"):
        collectors.carried_state(object())
