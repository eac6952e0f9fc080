"""``algo.collector=pipelined``: the next batch collected in a thread while the learner
trains, one update behind, its schedule and random numbers independent of the timing."""

import pytest
import torch

from sda.config import PPOConfig
from sda.train.collectors import collect_ahead
from tests.stage_runs import stage2
from tests.test_collectors import largest_log_ratio
from tests.test_train import read_curve, trainer

pytestmark = pytest.mark.slow  # trains


def same_curve(a, b) -> bool:
    """The same frames, values equal to 1e-3: a pipelined run's arithmetic can differ in its
    last bits from run to run (docs/scaling.md); a different schedule or different random
    numbers move them by far more (sync's curve on the same seed: from the first batch)."""
    return [f for f, _ in a] == [f for f, _ in b] and [v for _, v in a] == pytest.approx(
        [v for _, v in b], rel=1e-3, abs=1e-6)


def pipelined(**changes) -> PPOConfig:
    return PPOConfig(num_envs=2, rollout_steps=16, collector="pipelined", **changes)  # 32 frames a batch


def test_a_batch_collected_ahead_acts_with_the_weights_from_before_the_update(tmp_path):
    t = trainer(tmp_path, algo=pipelined())
    threads = torch.get_num_threads()
    collector = t.make_collector()
    try:
        t.start_segment(collector)
        batches = iter(collector)
        first = next(batches)
        assert first.batch_size == (2, 16) and largest_log_ratio(t, first) < 1e-3
        before = {k: v.clone() for k, v in t.agent.modules.state_dict().items()}
        collect_ahead(collector)  # collects with the weights of this moment ...
        with torch.no_grad():  # ... while the learner's change ("an update")
            for p in t.agent.modules.parameters():
                p.add_(0.05 * torch.randn_like(p))
        with pytest.raises(RuntimeError, match="while a batch is being collected ahead"):
            collector.set_seed(1)
        ahead = next(batches)
        assert largest_log_ratio(t, ahead) > 1e-2  # not the learner's new weights
        after = {k: v.clone() for k, v in t.agent.modules.state_dict().items()}
        t.agent.modules.load_state_dict(before)
        assert largest_log_ratio(t, ahead) < 1e-3  # the weights from before the update
        t.agent.modules.load_state_dict(after)
        assert largest_log_ratio(t, next(batches)) < 1e-3  # nothing ahead: the learner's weights now
    finally:
        collector.shutdown()
    assert torch.get_num_threads() == threads  # half each side while collecting, given back after


def test_collection_leaves_the_learners_random_numbers_alone(tmp_path):
    """Actions draw from the collector's own generator: the global one, which the learner's
    minibatch order and entropy estimate use, gives the same numbers whatever was collected."""
    t = trainer(tmp_path, algo=pipelined())
    collector = t.make_collector()
    try:
        t.start_segment(collector)
        torch.manual_seed(5)
        expected = torch.rand(3)
        torch.manual_seed(5)
        batches = iter(collector)
        next(batches)
        collect_ahead(collector)
        next(batches)
        assert torch.equal(torch.rand(3), expected)
    finally:
        collector.shutdown()


def test_the_same_seed_repeats_the_run_and_a_resumed_run_continues_it(tmp_path):
    """3 batches per segment (2 of them collected ahead), 2 segments; at one thread too."""
    threads = torch.get_num_threads()
    whole = trainer(tmp_path / "whole", frames=192, checkpoint_every=96, algo=pipelined())
    whole.train()
    again = trainer(tmp_path / "again", frames=192, checkpoint_every=96, algo=pipelined())
    again.train()
    cut = trainer(tmp_path / "cut", frames=96, checkpoint_every=96, algo=pipelined())
    cut.train()
    resumed = trainer(tmp_path / "cut", frames=192, checkpoint_every=96, algo=pipelined())
    resumed.resume()
    resumed.train()
    curve = read_curve(tmp_path / "whole", "train/loss_objective")
    assert [frames for frames, _ in curve] == [32, 64, 96, 128, 160, 192]
    assert same_curve(read_curve(tmp_path / "again", "train/loss_objective"), curve)
    assert same_curve(read_curve(tmp_path / "cut", "train/loss_objective"), curve)
    background = dict(read_curve(tmp_path / "whole", "time/collect_background_ms"))
    parts = [dict(read_curve(tmp_path / "whole", f"time/{name}_ms")) for name in ("simulate", "infer", "plumbing")]
    assert len(background) == 6 and all(ms > 0 for ms in background.values())
    for frames, ms in background.items():  # the collection thread's own time, split as sync's collect is
        assert all(part[frames] > 0 for part in parts)
        assert sum(part[frames] for part in parts) == pytest.approx(ms, rel=1e-3)
    torch.set_num_threads(1)  # no second core: collected ahead in place, the same run
    try:
        alone = trainer(tmp_path / "alone", frames=192, checkpoint_every=96, algo=pipelined())
        alone.train()
    finally:
        torch.set_num_threads(threads)
    assert same_curve(read_curve(tmp_path / "alone", "train/loss_objective"), curve)
    sync = trainer(tmp_path / "sync", frames=192, checkpoint_every=96,
                   algo=PPOConfig(num_envs=2, rollout_steps=16, collector="sync"))
    sync.train()
    assert not same_curve(read_curve(tmp_path / "sync", "train/loss_objective"), curve)  # the lag is real


def test_pipelined_collection_takes_one_worker():
    with pytest.raises(ValueError, match="algo.collector=pipelined collects in one thread"):
        PPOConfig(collector="pipelined", workers=2)


def test_stage2_collects_ahead_too_and_its_runs_repeat(tmp_path, stage1_run):
    """The adapter's run, 8 batches per segment, 7 of them collected ahead: the same seed
    gives the same adapter curve (to the last bits)."""
    runs = [stage2(tmp_path / name, stage1_run, frames=512, algo=PPOConfig(collector="pipelined"))
            for name in ("a", "b")]
    for run in runs:
        run.train()
    curve = read_curve(tmp_path / "a" / "stage2", "train/mse")
    assert len(curve) == 8 and same_curve(read_curve(tmp_path / "b" / "stage2", "train/mse"), curve)
    assert len(read_curve(tmp_path / "a" / "stage2", "time/collect_background_ms")) == 8


def test_a_run_resumed_with_another_collector_says_so(tmp_path, caplog):
    cut = trainer(tmp_path, frames=64, checkpoint_every=64, algo=pipelined())
    cut.train()
    resumed = trainer(tmp_path, frames=128, checkpoint_every=64, algo=PPOConfig(num_envs=2, rollout_steps=16))
    with caplog.at_level("WARNING"):
        resumed.resume()
    assert "was collected with algo.collector=pipelined; it goes on with sync" in caplog.text
