"""Latent analysis (the paper's Sec. 4.2): t-SNE of the latent per step, coloured by the
simulator's behaviour label (Find, Seek, Follow, Lost), and numbers for what the paper
only shows as a picture.

    python -m sda.eval.latent RUN --agent stage1|stage2 [--episodes 8] [--act-with z] [--threads 1] [--out DIR]
    python -m sda.eval.latent --table NAME=DIR [NAME=DIR ...] [--out FILE]   # the probes of analysed runs, one table

Episodes are the run's own task (its env config, e.g. env=search) on ``--split``.

* ``separation``: how well the behaviours separate in the latent: the held-out accuracy
  of a linear probe (standardised logistic regression, stratified 70/30 split) against the majority
  class's share, and the silhouette score of the behaviour labels (-1..1);
* for a stage-2 agent, the same numbers for the true z = mu(privileged input) of the
  same steps, and the mean cosine between z_hat and z, so stage 2's fidelity is measured;
  per behaviour too (share of steps, cosine, MSE, |z|), since z's size depends on the
  humanoid's distance. ``--act-with z`` lets the stage-2 agent act with the true z (the
  stage-1 policy) while z_hat is still computed: psi's fidelity on the states stage 1
  reaches, which its own z_hat may never reach;
* ``position``: does the latent say where the humanoid is? The held-out R² of a linear
  (ridge) probe from the latent to the humanoid's offset from the robot in the robot's
  frame (metres, x forward, y left, from the simulator's hGPS) and to its distance,
  over all steps and per behaviour, split by episode (the study's question: does z predict
  where the humanoid is relative to the robot?); ``observations``: the same probe on what
  stage 2's psi can read of each step, the perception features of the frozen stage-1
  CNN and the raw detector boxes (is the position in psi's input at all?).

Writes ``latents.npz``, ``scores.json`` (with each behaviour's share of the steps) and
``tsne.png`` (scikit-learn's t-SNE). ``--table`` reads the ``scores.json`` of analysed runs
and writes the position probes side by side as one markdown table.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch
from matplotlib.figure import Figure  # drawn without pyplot: no global backend is touched

try:
    from sklearn.linear_model import LogisticRegression, Ridge
    from sklearn.manifold import TSNE
    from sklearn.metrics import r2_score, silhouette_score
    from sklearn.model_selection import GroupShuffleSplit, train_test_split
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
except ModuleNotFoundError as missing:  # the optional "analysis" extra
    raise ModuleNotFoundError(f"sda.eval.latent needs scikit-learn ({missing}): install the analysis extra, "
                              "pip install 'sda[analysis]'", name=missing.name) from None
from torchrl.envs.utils import ExplorationType, set_exploration_type
from tqdm import tqdm

from sda.envs.torchrl_env import base_env
from sda.models.config import ACT_WITH
from sda.models.loading import load_agent
from sda.models.stage2 import build_stage2_agent
from sda.sim.config import make_config
from sda.sim.metrics import BEHAVIOURS
from sda.transforms.stack import make_env

MAX_POINTS = 2000  # t-SNE and the silhouette are quadratic in the points: a fixed subsample


def separation(latents: np.ndarray, labels: np.ndarray, seed: int = 0) -> dict:
    """Linear-probe held-out accuracy, the majority baseline and the silhouette score."""
    classes, counts = np.unique(labels, return_counts=True)
    out = {"points": int(len(labels)), "classes": [BEHAVIOURS[c] for c in classes],
           "majority": float(counts.max() / counts.sum())}
    if len(classes) < 2:
        return out | {"probe_accuracy": float("nan"), "silhouette": float("nan")}
    stratify = labels if counts.min() >= 2 else None
    x_train, x_test, y_train, y_test = train_test_split(latents, labels, test_size=0.3, random_state=seed,
                                                        stratify=stratify)
    # standardised first: latents are small (the adapter's MSE is ~1e-4), and the probe's
    # default L2 penalty would otherwise flatten it to the majority class
    probe = make_pipeline(StandardScaler(), LogisticRegression(max_iter=2000)).fit(x_train, y_train)
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(labels), min(len(labels), MAX_POINTS), replace=False)
    return out | {"probe_accuracy": float(probe.score(x_test, y_test)),
                  "silhouette": float(silhouette_score(latents[pick], labels[pick]))}


def offsets_from_hgps(hgps: np.ndarray) -> np.ndarray:
    """(distance, bearing) rows -> the humanoid's (x forward, y left) offset in metres."""
    return np.stack([hgps[:, 0] * np.cos(hgps[:, 1]), hgps[:, 0] * np.sin(hgps[:, 1])], axis=1)


def position_probe(latents: np.ndarray, offsets: np.ndarray, episodes: np.ndarray, seed: int = 0) -> dict:
    """Held-out R² of a standardised ridge regression from the latent to the humanoid's
    (x, y) offset (the mean of the two R²) and to its distance. The split is by episode,
    70/30: neighbouring steps are nearly equal, so a split by step would score memory, not
    a linear read-out. 1 is a perfect read-out, 0 no better than each target's mean; NaN
    with fewer than 2 episodes (nothing to hold out)."""
    if len(np.unique(episodes)) < 2:
        return {"test_steps": 0, "test_episodes": 0, "r2_offset_xy": float("nan"), "r2_distance": float("nan")}
    train, test = next(GroupShuffleSplit(n_splits=1, test_size=0.3, random_state=seed).split(latents, groups=episodes))
    targets = np.concatenate([offsets, np.linalg.norm(offsets, axis=1, keepdims=True)], axis=1)
    probe = make_pipeline(StandardScaler(), Ridge(alpha=1.0)).fit(latents[train], targets[train])
    predicted = probe.predict(latents[test])
    return {"test_steps": int(len(test)), "test_episodes": int(len(np.unique(episodes[test]))),
            "r2_offset_xy": float(r2_score(targets[test, :2], predicted[:, :2])),
            "r2_distance": float(r2_score(targets[test, 2], predicted[:, 2]))}


def position_by_behaviour(latents: np.ndarray, offsets: np.ndarray, episodes: np.ndarray,
                          labels: np.ndarray) -> dict:
    """``position_probe`` on the steps of each behaviour label present: where the humanoid
    is in view (Follow, Seek) a history of egocentric observations can say where it is;
    while Find, nothing the robot sees can."""
    return {name: position_probe(latents[labels == k], offsets[labels == k], episodes[labels == k])
            for k, name in enumerate(BEHAVIOURS) if (labels == k).any()}


def embed(latents: np.ndarray, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """2-D t-SNE of at most MAX_POINTS steps; returns the embedding and the chosen rows."""
    rng = np.random.default_rng(seed)
    pick = np.sort(rng.choice(len(latents), min(len(latents), MAX_POINTS), replace=False))
    perplexity = min(30.0, max(2.0, (len(pick) - 1) / 3))
    return TSNE(2, init="pca", random_state=seed, perplexity=perplexity).fit_transform(latents[pick]), pick


def plot(embedding: np.ndarray, labels: np.ndarray, path: Path, title: str) -> Path:
    fig = Figure(figsize=(5, 5), dpi=100)
    ax = fig.subplots()
    for k, name in enumerate(BEHAVIOURS):
        chosen = labels == k
        if chosen.any():
            ax.scatter(embedding[chosen, 0], embedding[chosen, 1], s=4, label=name, alpha=0.7)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title)
    ax.legend(markerscale=3)
    fig.tight_layout()
    fig.savefig(path)
    return Path(path)


@torch.no_grad()
def collect(run, agent: str, episodes: int, split: str = "test", max_steps: int | None = None,
            act_with: str = "z_hat") -> dict:
    """Per step of ``episodes`` fixed episodes of the run's own task: the latent the
    policy acted with (stage 2: z_hat, whatever it acts with), the true latent, and the
    behaviour label, the humanoid's offset from the robot, the episode's index, and the
    step's perception features and detector boxes."""
    loaded = load_agent(run, agent)
    sim = make_config(**{**loaded.config["env"], "split": split, "num_scenes": 0,
                         **({"max_steps": max_steps} if max_steps else {})})
    policy, primers = loaded.policy, loaded.primers
    if act_with != "z_hat":
        if agent != "stage2":
            raise ValueError(f"--act-with {act_with} needs --agent stage2 (a stage-1 agent acts with its own z)")
        wired = build_stage2_agent(loaded.stage1, loaded.adapter, act_with)
        policy, primers = wired.policy, wired.primers
    env = make_env(1, sim, loaded.transforms, primers=primers)
    true_latent = loaded.stage1.latent
    key = "z_hat" if agent == "stage2" else "z"
    steps = {"z": [], "z_true": [], "behaviour": [], "hgps": [], "episode": [], "perception": [], "bbox": []}
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        for episode in tqdm(range(episodes), desc="latents", unit="episode"):
            base_env(env).queue_episodes([episode])
            td = env.reset()
            while True:
                td = policy(td)
                steps["z"].append(td[key][0].clone())
                steps["z_true"].append(true_latent(td.select(*true_latent.in_keys).clone())["z"][0])
                steps["behaviour"].append(int(td["behaviour"][0]))
                steps["hgps"].append(td["hgps"][0].clone())
                steps["perception"].append(td["perception"][0].clone())
                steps["bbox"].append(td["bbox"][0].flatten().clone())
                steps["episode"].append(episode)
                out, td = env.step_and_maybe_reset(td)
                if out["next", "done"][0].item():
                    break
    env.close()
    return {"z": torch.stack(steps["z"]).numpy(), "z_true": torch.stack(steps["z_true"]).numpy(),
            "behaviour": np.array(steps["behaviour"]),
            "offset": offsets_from_hgps(torch.stack(steps["hgps"]).numpy()), "episode": np.array(steps["episode"]),
            "perception": torch.stack(steps["perception"]).numpy(), "bbox": torch.stack(steps["bbox"]).numpy()}


def cosines(z_hat: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The cosine between z_hat and z at every step."""
    return (z_hat * z).sum(1) / (np.linalg.norm(z_hat, axis=1) * np.linalg.norm(z, axis=1) + 1e-12)


def fidelity_by_behaviour(z_hat: np.ndarray, z: np.ndarray, labels: np.ndarray) -> dict:
    """Per behaviour label present: the mean cosine, MSE and |z| of its steps (its share of
    the steps is the scores' ``behaviour_share``)."""
    cos = cosines(z_hat, z)
    mse = ((z_hat - z) ** 2).mean(1)
    norm = np.linalg.norm(z, axis=1)
    return {name: {"cosine": float(cos[labels == k].mean()),
                   "mse": float(mse[labels == k].mean()), "z_norm": float(norm[labels == k].mean())}
            for k, name in enumerate(BEHAVIOURS) if (labels == k).any()}


def analyse(data: dict, agent: str, out_dir: Path) -> dict:
    out_dir.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(out_dir / "latents.npz", **data)
    labels = data["behaviour"]

    def position(latents):
        return {"position": position_probe(latents, data["offset"], data["episode"]),
                "position_by_behaviour": position_by_behaviour(latents, data["offset"], data["episode"], labels)}

    shares = {name: float((labels == k).mean()) for k, name in enumerate(BEHAVIOURS)}
    scores = {"agent": agent, "behaviour_share": shares,
              "latent": separation(data["z"], labels) | position(data["z"]),
              "observations": {key: position(data[key]) for key in ("perception", "bbox")}}
    if agent == "stage2":
        scores["true_latent"] = separation(data["z_true"], labels) | position(data["z_true"])
        scores["cosine_z_hat_z"] = float(cosines(data["z"], data["z_true"]).mean())
        scores["by_behaviour"] = fidelity_by_behaviour(data["z"], data["z_true"], labels)
    (out_dir / "scores.json").write_text(json.dumps(scores, indent=2))
    embedding, pick = embed(data["z"])
    plot(embedding, labels[pick], out_dir / "tsne.png", f"{agent}: latent by behaviour")
    return scores


TABLE_HEADER = ("| analysed run | steps | Follow share | latent R² offset / distance: all steps | Follow steps "
                "| Find steps | perception features, Follow steps | detector boxes, Follow steps | cosine z_hat, z |\n"
                "|---|---|---|---|---|---|---|---|---|\n")


def probe_table(folders: dict[str, Path]) -> str:
    """One row per analysed run (name -> its folder with ``scores.json``): its steps, the
    Follow share, the held-out R² of the position probe on the latent it acted with (all,
    Follow and Find steps), on the perception features and on the detector boxes of its
    Follow steps, and for stage 2 the mean cosine between z_hat and the true z."""
    def r2(probe: dict | None) -> str:  # None: no step of that behaviour
        if not probe or not probe["test_steps"]:
            return "-"
        return f"{probe['r2_offset_xy']:.2f} / {probe['r2_distance']:.2f}"

    rows = []
    for name, folder in folders.items():
        path = Path(folder) / "scores.json"
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no scores.json (run python -m sda.eval.latent RUN --out {folder} first)")
        scores = json.loads(path.read_text())
        latent, obs = scores["latent"], scores["observations"]
        by = latent["position_by_behaviour"]
        share = scores.get("behaviour_share", {}).get("Follow")
        cosine = scores.get("cosine_z_hat_z")
        rows.append(f"| {name} | {latent['points']} | {'-' if share is None else f'{share:.1%}'} "
                    f"| {r2(latent['position'])} | {r2(by.get('Follow'))} | {r2(by.get('Find'))} "
                    f"| {r2(obs['perception']['position_by_behaviour'].get('Follow'))} "
                    f"| {r2(obs['bbox']['position_by_behaviour'].get('Follow'))} "
                    f"| {'-' if cosine is None else f'{cosine:.2f}'} |\n")
    return TABLE_HEADER + "".join(rows)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", nargs="?", help="a checkpoint file or run directory")
    parser.add_argument("--table", nargs="+", metavar="NAME=DIR",
                        help="write the probes of these analysed runs (folders with scores.json) as one table")
    parser.add_argument("--agent", default="stage1", choices=("stage1", "stage2"))
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--split", default="test")
    parser.add_argument("--act-with", default="z_hat", choices=ACT_WITH,
                        help="stage 2: act with z_hat (deployed) or with the true z (stage 1's states)")
    parser.add_argument("--out", default=None, help="output directory (default RUN/latent_AGENT[_act_z])")
    parser.add_argument("--threads", type=int, default=None,
                        help="torch threads (default torch's: every core); 1 beside other jobs, whose cores "
                             "torch's spinning threads would fight for (measured: 322 s against 34 s per "
                             "episode on 2 cores with 3 trainings beside it)")
    args = parser.parse_args(argv)
    if args.table:
        pairs = [item.partition("=") for item in args.table]
        if any(not sep or not name or not folder for name, sep, folder in pairs):
            parser.error(f"--table takes NAME=DIR pairs, got {args.table}")
        table = probe_table({name: Path(folder) for name, _, folder in pairs})
        if args.out:
            Path(args.out).write_text(table)
        print(table, end="")
        return
    if args.run is None:
        parser.error("give a RUN to analyse, or --table NAME=DIR ...")
    if args.threads:
        torch.set_num_threads(args.threads)
    suffix = "" if args.act_with == "z_hat" else f"_act_{args.act_with}"
    out = Path(args.out) if args.out else Path(args.run) / f"latent_{args.agent}{suffix}"
    data = collect(args.run, args.agent, args.episodes, args.split, act_with=args.act_with)
    print(json.dumps(analyse(data, args.agent, out), indent=2))


if __name__ == "__main__":
    main()
