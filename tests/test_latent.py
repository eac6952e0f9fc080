"""Latent analysis: known clusters give the expected scores; a tiny run goes end to end."""

import json

import numpy as np
import pytest

from sda.eval.latent import (
    analyse,
    collect,
    embed,
    fidelity_by_behaviour,
    main,
    offsets_from_hgps,
    position_by_behaviour,
    position_probe,
    probe_table,
    separation,
)
from tests.stage_runs import stage2


def clusters(spread: float, n: int = 400, dim: int = 8, seed: int = 0):
    rng = np.random.default_rng(seed)
    labels = rng.integers(0, 4, n)
    centres = np.eye(4, dim) * 10.0
    return centres[labels] + rng.normal(0, spread, (n, dim)), labels


def test_separated_behaviours_score_high_and_mixed_ones_do_not():
    latents, labels = clusters(spread=0.5)
    good = separation(latents, labels)
    assert good["probe_accuracy"] > 0.98 and good["silhouette"] > 0.8
    shuffled = separation(latents, np.random.default_rng(1).permutation(labels))
    assert shuffled["probe_accuracy"] < good["majority"] + 0.15 and abs(shuffled["silhouette"]) < 0.1
    embedding, pick = embed(latents)
    assert embedding.shape == (len(pick), 2)


def test_a_tiny_run_end_to_end(tmp_path, stage1_run):
    data = collect(stage1_run, "stage1", episodes=2, max_steps=30)
    assert data["z"].shape == data["z_true"].shape and len(data["behaviour"]) == 60
    assert data["offset"].shape == (60, 2) and list(np.unique(data["episode"])) == [0, 1]
    assert np.all(np.linalg.norm(data["offset"], axis=1) > 0)  # the humanoid is never on the robot
    np.testing.assert_allclose(data["z"], data["z_true"], atol=1e-6)  # stage 1 acts with the true z
    scores = analyse(data, "stage1", tmp_path / "latent")
    assert (tmp_path / "latent" / "tsne.png").stat().st_size > 1000
    assert json.loads((tmp_path / "latent" / "scores.json").read_text())["latent"]["points"] == 60
    assert scores["agent"] == "stage1"
    assert scores["latent"]["position"]["test_episodes"] == 1  # 30 % of 2 episodes, rounded up
    assert data["perception"].shape == (60, 16) and data["bbox"].shape == (60, 5)  # tiny model, one camera
    assert set(scores["observations"]) == {"perception", "bbox"}
    assert "Find" in scores["observations"]["bbox"]["position_by_behaviour"]
    shares = scores["behaviour_share"]
    assert sum(shares.values()) == pytest.approx(1.0)
    assert shares["Follow"] == pytest.approx((data["behaviour"] == 2).mean())
    table = probe_table({"tiny": tmp_path / "latent"})
    assert table.splitlines()[2].startswith(f"| tiny | 60 | {shares['Follow']:.1%} | ")


def probe(r2_xy, r2_d, steps=10):
    return {"test_steps": steps, "test_episodes": 1, "r2_offset_xy": r2_xy, "r2_distance": r2_d}


def test_the_probe_table_puts_each_run_s_scores_in_its_row(tmp_path, capsys):
    behaviours = lambda follow, find: {"Find": find, "Seek": probe(0, 0, 0), "Follow": follow, "Lost": probe(0, 0, 0)}  # noqa: E731
    scores = {"agent": "stage2", "behaviour_share": {"Find": 0.75, "Seek": 0.0, "Follow": 0.25, "Lost": 0.0},
              "latent": {"points": 400, "position": probe(0.5, 0.25),
                         "position_by_behaviour": behaviours(probe(0.9, 0.8), probe(-0.1, -0.2))},
              "observations": {"perception": {"position_by_behaviour": behaviours(probe(0.45, 0.19), probe(0, 0))},
                               "bbox": {"position_by_behaviour": behaviours(probe(0.95, 0.9), probe(0, 0))}},
              "cosine_z_hat_z": 0.86}
    (tmp_path / "s2").mkdir()
    (tmp_path / "s2" / "scores.json").write_text(json.dumps(scores))
    row = probe_table({"S2": tmp_path / "s2"}).splitlines()[2]
    assert row == ("| S2 | 400 | 25.0% | 0.50 / 0.25 | 0.90 / 0.80 | -0.10 / -0.20 | 0.45 / 0.19 | 0.95 / 0.90 "
                   "| 0.86 |")
    out = tmp_path / "probes.md"
    main(["--table", f"S2={tmp_path / 's2'}", "--out", str(out)])
    assert out.read_text() == capsys.readouterr().out and "| S2 | 400 |" in out.read_text()
    with pytest.raises(FileNotFoundError, match="no scores.json"):
        probe_table({"missing": tmp_path / "nowhere"})
    with pytest.raises(SystemExit):
        main(["--table", "no-equals-sign"])


def test_fidelity_by_behaviour_on_hand_made_latents():
    z = np.array([[3.0, 4.0], [3.0, 4.0], [0.6, 0.8], [0.0, 1.0]])
    z_hat = np.array([[3.0, 4.0], [3.0, 4.0], [-0.6, -0.8], [0.0, 1.0]])
    scores = fidelity_by_behaviour(z_hat, z, np.array([0, 0, 2, 2]))
    assert set(scores) == {"Find", "Follow"}  # only the labels present
    assert scores["Find"] == pytest.approx({"cosine": 1.0, "mse": 0.0, "z_norm": 5.0})
    assert np.isclose(scores["Follow"]["cosine"], 0.0) and np.isclose(scores["Follow"]["mse"], (1.44 + 2.56) / 4)


@pytest.mark.slow
def test_a_tiny_stage2_run_acting_with_z_hat_or_with_the_true_z(tmp_path, stage1_run):
    trainer = stage2(tmp_path, stage1_run, frames=512)
    trainer.train()
    deployed = collect(trainer.out_dir, "stage2", episodes=1, max_steps=30)
    expert = collect(trainer.out_dir, "stage2", episodes=1, max_steps=30, act_with="z")
    for data in (deployed, expert):
        assert len(data["behaviour"]) == 30 and not np.allclose(data["z"], data["z_true"])
    with pytest.raises(ValueError, match="--act-with z needs --agent stage2"):
        collect(stage1_run, "stage1", episodes=1, max_steps=30, act_with="z")
    scores = analyse(expert, "stage2", tmp_path / "latent")
    assert np.isclose(sum(scores["behaviour_share"].values()), 1.0)
    present = {name for name, share in scores["behaviour_share"].items() if share > 0}
    assert set(scores["by_behaviour"]) == present


def test_the_position_probe_reads_a_linear_code_of_the_offset_and_not_noise():
    rng = np.random.default_rng(0)
    episodes = np.repeat(np.arange(10), 50)
    hgps = np.stack([rng.uniform(0.5, 20.0, 500), rng.uniform(-np.pi, np.pi, 500)], axis=1)
    offsets = offsets_from_hgps(hgps)
    np.testing.assert_allclose(offsets[:, 0] ** 2 + offsets[:, 1] ** 2, hgps[:, 0] ** 2, rtol=1e-9)
    np.testing.assert_allclose(offsets_from_hgps(np.array([[2.0, np.pi / 2]])), [[0.0, 2.0]], atol=1e-12)  # left
    # a latent that holds the offset and the distance linearly (mixed into 8 dimensions)
    code = np.concatenate([offsets, hgps[:, :1]], axis=1) @ rng.normal(size=(3, 8))
    good = position_probe(code + rng.normal(0, 0.01, code.shape), offsets, episodes)
    assert good["r2_offset_xy"] > 0.99 and good["r2_distance"] > 0.99
    assert good["test_episodes"] == 3 and good["test_steps"] == 150  # whole episodes held out
    noise = position_probe(rng.normal(size=(500, 8)), offsets, episodes)
    assert noise["r2_offset_xy"] < 0.05 and noise["r2_distance"] < 0.05
    assert np.isnan(position_probe(code, offsets, np.zeros(500))["r2_distance"])  # one episode: nothing held out
    # per behaviour: the code holds the offset only on the steps labelled Follow (2)
    labels = np.where(np.arange(500) % 50 < 25, 2, 0)
    mixed = np.where((labels == 2)[:, None], code, rng.normal(size=code.shape))
    by_behaviour = position_by_behaviour(mixed, offsets, episodes, labels)
    assert set(by_behaviour) == {"Find", "Follow"}
    assert by_behaviour["Follow"]["r2_distance"] > 0.99 and by_behaviour["Find"]["r2_distance"] < 0.05
