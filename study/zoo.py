"""The registry of the policies this repository commits, and what is generated from it.

    python -m study.zoo              # write zoo.json, results/zoo.md and the README's zoo block

Each policy names its row of a main comparison's or a paper table's, the agent kind that
plays it, its runs (under ``results/habitat_main/``, ``results/study/`` or
``results/tables/runs/``; one finished, weights-only checkpoint per training seed, with its
sha256), the committed evaluation its metrics come from and the protocol it used, and the
sweep file and ``+exp`` row that trained it (``sweeps/NAME.yaml``: the main comparison's
runs are Habitat's task, ``+recipe=habitat_task``, evaluated with ``+protocol=habitat``;
the study's and the paper tables' are ``env=search`` with the study's shape,
``conf/preset/study.yaml``). ``zoo.json`` at the
checkout's root is the registry ``sda.zoo`` reads (``python -m sda.zoo list`` from the
checkout); ``python -m sda.zoo pack OUT`` makes a release bundle of it.
"""

from __future__ import annotations

import argparse
import functools
import math
from dataclasses import dataclass
from pathlib import Path

from omegaconf import OmegaConf

from sda.checkpoint import resolve_checkpoint
from sda.eval.report import seed_means
from sda.zoo import REGISTRY_FILE, Registry, ZooEntry, ZooSeed, table
from study.paper_tables import NOISE_FRAMES, STUDY_FRAMES, STUDY_STAGE2_FRAMES, TABLES, frames_needed
from study.readme import replace_block

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Policy:
    row: str  # the row of the study or of a paper table it plays
    agent: str  # the trained agent kind that plays it (sda.eval.agents.AGENTS)
    prefix: str  # its runs: RUNS/PREFIX_seedN
    evaluation: str  # its committed evaluation folder, from the checkout
    sweep: str  # the sweep file that trained it: sweeps/SWEEP.yaml
    overrides: str  # its train.py row
    sha256: dict  # training seed -> the sha256 of its finished checkpoint
    runs: str = "results/study"  # where its run directories are, from the checkout
    settings: tuple[str, ...] = ()  # evaluate.py overrides its committed evaluation used (ORCA humanoids)
    evaluated: str = ""  # the snapshot its committed evaluation loaded (same weights as the run's final file)
    protocol: str = "study"  # the evaluation protocol its committed evaluation used (conf/protocol/)

    def digest(self, seed: int) -> str:
        """The sha256 of this seed's finished checkpoint; a seed the zoo lacks is refused."""
        if seed not in self.sha256:
            raise ValueError(f"seed={seed} is not in the zoo for this policy; its seeds are {sorted(self.sha256)}")
        return self.sha256[seed]

    def run(self, seed: int) -> Path:
        self.digest(seed)
        return ROOT / self.runs / f"{self.prefix}_seed{seed}"

    def metrics(self, seed: int) -> dict:
        """The metric means of this seed in the committed evaluation."""
        return seed_means(ROOT / self.evaluation)[self.evaluated or str(self.run(seed).relative_to(ROOT))]


def table_run(row: str, table: str, label: str, sha256: str, frames: int = 0) -> Policy:
    """Seed 0 of a run trained for a paper table: the run, agent, evaluation and budget of
    that table's row ``label`` (study.paper_tables.TABLES, where they are declared); its
    sweep and ``+exp`` row as the run recorded them (``.hydra/overrides.yaml``). ``frames``:
    the policy's whole training, where its run continued another (the budget table's)."""
    found = next(r for r in TABLES[table].rows if r.label == label)
    run = Path(found.run)
    recorded = dict(item.split("=", 1) for item in OmegaConf.load(ROOT / run / ".hydra" / "overrides.yaml"))
    frames = frames or frames_needed(found, TABLES[table])
    return Policy(f"{row} ({frames:,} frames)", found.agent, run.name.removesuffix("_seed0"),
                           found.evaluation, recorded["+sweep"],
                           " ".join(f"{k}={v}" for k, v in recorded.items() if k in ("+exp", "+noise")),
                           {0: sha256}, runs=str(run.parent),
                           settings=found.overrides, evaluated=found.checkpoint if found.snapshot else "")


def habitat_run(row: str, agent: str, prefix: str, evaluation: str, sweep: str, overrides: str,
                sha256: dict) -> Policy:
    """A row of the main comparison on Habitat's task: its runs and its evaluation
    (``eval_EVALUATION``) under ``results/habitat_main``, evaluated with ``+protocol=habitat``."""
    return Policy(row, agent, prefix, f"results/habitat_main/eval_{evaluation}", sweep, overrides, sha256,
                  runs="results/habitat_main", protocol="habitat")


NOISE_WORDS = {"depth": "depth noise", "bbox": "box noise", "actuators": "actuator noise",
               "all": "all three noises"}
# the noise table's policies -> what was fine-tuned, and the frames of training before it
NOISE_TUNED = {"Baseline": ("Baseline", STUDY_FRAMES), "SDA S2": ("SDA S2's adapter", STUDY_STAGE2_FRAMES)}


def noise_run(policy: str, noise: str, sha256: str) -> Policy:
    """The noise table's ``policy`` row fine-tuned ``NOISE_FRAMES`` more with ``noise``: the Baseline's
    policy (stage 1) or SDA's adapter (stage 2, its policy frozen)."""
    tuned, before = NOISE_TUNED[policy]
    return table_run(f"noise: {tuned} fine-tuned with {NOISE_WORDS[noise]}", "noise", f"{policy}, {noise}",
                     sha256, frames=before + NOISE_FRAMES)


@functools.cache
def policies() -> dict[str, Policy]:
    """Every committed policy by name, built on first use (the paper tables' entries read
    their runs' recorded overrides)."""
    return {
        "baseline": Policy("Baseline", "stage1", "baseline", "results/study/eval_baseline",
                          "study", "+exp=baseline",
                          {
                           0: "a1b2d706cd3c26561366719f0f24323d66c24c94b5b02b505302a470ee5a3077",
                           1: "cd59de91801bdbf33ed52d2baae44024b748d4992fca1250f352c9c01aae2d30",
                           2: "06b5ddbb9772ed1cdf1f4277033f97ce1d5eee20f7d40ce1944e0d5a4b483692",
                          }),
        "habitat_baseline": habitat_run("Baseline on Habitat's task (+recipe=habitat_task, 10.24M frames)", "stage1",
                                        "baseline", "baseline", "habitat_main",
                                        "+exp=baseline",
                                        {
                                         0: "e70dfa2deceb0191ab5059486d00a27218042f27f6eafbfc483688352131f083",
                                         1: "3a07ea3532ec010c11bf12b00840d1ef00f26b44e1224208dc2747e98ee9e75d",
                                         2: "3ace8d3731421b40d238924feeb7d1e413218edb9f42ebbebf74ffc751deb11e",
                                        }),
        "habitat_sda_stage1": habitat_run("SDA S1 (GT traj) on Habitat's task (+recipe=habitat_task, 10.24M frames)",
                                          "stage1", "traj20_robot", "sda_stage1", "habitat_main",
                                          "+exp=traj20_robot",
                                          {
                                           0: "a9d3ec9b4898777f994a534dadad4597e581f861bc13f8053a2e2bcc3258edf9",
                                           1: "24d83f1664ca024bfb78bdfbac20035f12038821ddcab111f8777cf1ff0c0db0",
                                           2: "e89bf933dd2f819eedb03f79e42406d1254b845dba49c70f8048019dde1853ba",
                                          }),
        "habitat_proximity": habitat_run("Baseline+Proximity on Habitat's task (+recipe=habitat_task, 10.24M frames)",
                                         "stage1", "proximity", "proximity", "habitat_main",
                                         "+exp=proximity",
                                         {
                                          0: "d54e5c2be01df31241328e0ab7cb21b567682e8852bba6d16526d841737776bf",
                                          1: "5d148c9c2c15bcb6ae4e5fd34dba842d744869ece73f2b6a8643f373e2cd7121",
                                          2: "58fcadc05d6152cf7b9a4f5f0b66392d1d52395ccb208ec6bbf5dfce737ee9df",
                                         }),
        "habitat_sda_stage2": habitat_run("SDA S2 on Habitat's task (the paper's recipe, 1.024M frames on SDA S1)",
                                          "stage2", "traj20_robot_stage2", "sda_stage2",
                                          "habitat_main_stage2", "+exp=traj20_robot stage=2",
                                          {
                                           0: "ebb79834a7cf44557640eb7a1cc6b7fe6a9ed11deb468a734f82e3fbc266c56b",
                                           1: "054b0f7f7c523c18989fb458c1136a7ffa9ee150d36d67a619d967e855396b4a",
                                           2: "bfc39295585eb16545b123a11b389049f6858daf2260c12bc4c97794af7f43b0",
                                          }),
        "habitat_sda_stage2_boxes": habitat_run("SDA S2 on Habitat's task (DAgger mix + relative + boxes, "
                                                "1.024M frames on SDA S1)", "stage2", "traj20_robot_stage2_boxes",
                                                "sda_stage2_boxes", "habitat_main_stage2_boxes",
                                                "+exp=traj20_robot stage=2",
                                                {
                                                 0: "c375a032a51981a75419780564c5855e57365abd215dbcab5bc0f9cd8ab34ba3",
                                                 1: "7101542534da22f235bce1549b8f99e6e5a283ae9a7667c65f5d39ba1efd8fbf",
                                                 2: "3103833934599adf8b4603e1103c6f33157665bd28ebb94577d66ea4ae5e8915",
                                                }),
        "proximity": Policy("Baseline+Proximity", "stage1", "proximity", "results/study/eval_proximity",
                          "study", "+exp=proximity",
                          {
                           0: "e60cc4191882621e126d54ab4c91f8faf3b30cfc61d50217f76ba035e94960a4",
                           1: "cfb32629a95ce4b54b700e5c6bfbfa1e1d3bde7d024dc2b63239a5f9c5cd3ce0",
                           2: "b20b7c7e5bd1e2123d1db5293aa28088f6ac789e35a76d9287feeefd3d92b779",
                          }),
        "sda_stage1": Policy("SDA S1 (GT traj)", "stage1", "traj20_robot", "results/study/eval_sda_stage1",
                          "study", "+exp=traj20_robot",
                          {
                           0: "e698ea3be50c7deb4a390d1db677ef5433285a79f4f8fedbd104f09bc7f54bfe",
                           1: "05e7c045374ed259db3d757f4ddaae773e8f2c3cf8676a01c596558654b12532",
                           2: "2c406e2c10753f9acf8162051b0070e51c09020d52d5552ddf471eb6a4f16681",
                          }),
        "sda_stage2": Policy("SDA S2", "stage2", "traj20_robot_stage2", "results/study/eval_sda_stage2",
                          "study_stage2", "+exp=traj20_robot stage=2",
                          {
                           0: "b11508ddea1b7024a1e6cbd17ef45c9127189006779ee08148206cdab9376cc4",
                           1: "6ccdd0455d6b0770a9e56cbe9b008dca7c8f7b9dad133fe8015492d1a10b618c",
                           2: "807f14f4b6bc7bafc4f0d363caffd93367f756f3f7b158f228a2e3ea05c09485",
                          }),
        "sda_stage2_dagger": Policy("SDA S2, DAgger mix + relative loss", "stage2", "traj20_robot_stage2_dagger",
                          "results/study/eval_sda_stage2_dagger", "study_stage2_dagger", "+exp=traj20_robot stage=2",
                          {
                           0: "5ccbb24b3958c22bd31f4aa8782722fcf8f4ac8a0138d0c54edf2927f4efd140",
                           1: "3929f25641fa0ff52dcb6d249c5fdabe1c8e4d90d4459a22d0bbd7a78a81ec06",
                           2: "f8a6998c22a1eb19d0a5d1aa103ab5829c5e788ca1158e87ff8a9a8985e4bbff",
                          }),
        "sda_stage2_boxes": Policy("SDA S2, DAgger mix + relative + boxes", "stage2", "traj20_robot_stage2_boxes",
                          "results/study/eval_sda_stage2_boxes", "study_stage2_boxes", "+exp=traj20_robot stage=2",
                          {
                           0: "e2458e1d00aafa6678b30ebd0633cd18b73698a99d2e94d6b097f05ece0971aa",
                           1: "005422d3d32e59103d3c5ec77cca89875b307275d7a574342a2bd9feebb0808d",
                           2: "71b30172cda8a205402289e38efd59b4822df154ec61c4bcd45acdb8dfaf6477",
                          }),
        "sda_stage1_paper_frame": Policy("SDA S1, paper frame", "stage1", "traj20",
                          "results/study/eval_paper_frame_stage1", "study_paper_frame", "+exp=traj20",
                          {
                           0: "e8ae55d2f27b52f29c57dbb429d1c2e5f799bb54c6578219ac0a9927c5185a24",
                          }),
        "traj1_robot": table_run("trajectory length N = 1", "traj_length", "1",
                                 "94f17017dccd254440606722be1ff51476fb8bf253f67440085dc02807cba83e"),
        "traj5_robot": table_run("trajectory length N = 5", "traj_length", "5",
                                 "4f03162964bdf6a88be2dda7035425729079145cee9618bb8d231c0dbb5cdaef"),
        "traj50_robot": table_run("trajectory length N = 50", "traj_length", "50",
                                  "f6aa4c128b29a930e5a036c3d8445259efe37f6cdcdbea0d4d50d314cc4820d8"),
        "traj20_robot_stage2": table_run("trajectory length N = 20, stage 2", "traj_length",
                                         "20 (MLP), stage 2",
                                         "f34eecd28cc9781bdc3c7b61048d6e39893140fd8e58629ef52d83edd74c5ac5"),
        "traj1_robot_stage2": table_run("trajectory length N = 1, stage 2", "traj_length", "1, stage 2",
                                        "f2bfa8edd1f2ac1220f87e386c544143875e359390fa97866364d3c0276207c1"),
        "traj5_robot_stage2": table_run("trajectory length N = 5, stage 2", "traj_length", "5, stage 2",
                                        "08832f0a659b077ef42be71ffdf958b8411b51f8884c8f853f22b594d0adf4e8"),
        "traj50_robot_stage2": table_run("trajectory length N = 50, stage 2", "traj_length", "50, stage 2",
                                         "1062ac25d2e0e80dd75368d8eefda318f0aa5b93a565270256807c12c567e9b6"),
        "traj20_robot_transformer": table_run("trajectory encoder: Transformer", "traj_encoder", "Transformer",
                                              "77e60c845ff9b23bcca0de08a3c2dfb69a9cdaa7a49be2dbc6e2196654192011"),
        "traj20_robot_transformer_stage2": table_run("trajectory encoder: Transformer, stage 2", "traj_encoder",
                                                     "Transformer, stage 2",
                                                     "3ad4ff896d7d5391b80d778c3562ef0ea36fda2af27b823807a055c70f308bf7"),
        "privileged_hgps": table_run("privileged information: hGPS (GT)", "privileged", "hGPS (GT)",
                                     "0b85873904b35fe58a4d1cd715abeb4e20afefadcccc0ad10f17e84e2dabbfb4"),
        "privileged_hgps_traj": table_run("privileged information: hGPS + traj (GT)", "privileged",
                                          "hGPS + traj (GT)",
                                          "26a65643cb42e1162415ed9648615ce73037fb60dfb54327191a4ecbab9a868a"),
        "privileged_hgps_latent": table_run("privileged information: z from hGPS", "privileged",
                                            "z from hGPS (hGPS_A's stage 1)",
                                            "4a1c7a3860924e75a60703502eec72c31cc5a72eb5592b3d68af037e311c93ff"),
        "privileged_hgps_traj_latent": table_run("privileged information: z from hGPS + traj", "privileged",
                                                 "z from hGPS + traj (hGPS_A + traj_A's stage 1)",
                                                 "fc675f3bcea26abc5ca9a80d31343db1406414d11adb84ad95cf0e6652165562"),
        "privileged_hgps_latent_stage2": table_run("privileged information: hGPS_A, stage 2", "privileged",
                                                   "hGPS_A, stage 2",
                                                   "6437e473f4a6aff83e357371abaaf5adead8f1abfc2beb464d0a88bb811bd457"),
        "privileged_hgps_traj_latent_stage2": table_run("privileged information: hGPS_A + traj_A, stage 2",
                                                        "privileged", "hGPS_A + traj_A, stage 2",
                                                        "7d63344eb115e6dbe739017be1ce1cf2f1bfe171fa3c9f102d11bb5559f7077f"),
        "orca_baseline": table_run("ORCA humanoids: Baseline", "orca", "Baseline + ORCA",
                                   "ff11018aa1c0c706486c98a269ffa8fea0bde6c06b2dacbe6065f0b36d519292"),
        "orca_sda_stage1": table_run("ORCA humanoids: SDA S1", "orca", "SDA S1 + ORCA",
                                     "1a32f6e5867a35aead8414a9bd86afebf941bba64fba3d73f3f7fffd59fed744"),
        "baseline_budget": table_run("Baseline, the study's run continued", "budget", "Baseline, 10.240M",
                                     "354806ac5ef779f4da84669587831fc5d86d0e783b2812a90704a98e26676b98",
                                     frames=2 * STUDY_FRAMES),
        "sda_stage1_budget": table_run("SDA S1, the study's run continued", "budget", "SDA S1, 10.240M",
                                       "39e9226bf8867098c0452c512b2771d6b71e07d43c34606b721d1061616bdc9f",
                                       frames=2 * STUDY_FRAMES),
        "scenes20_sda_stage1_paper_frame": table_run("scene repetition: SDA S1, paper frame, 20 apartments", "scenes",
                                                     "SDA S1 (world frame), 20 apartments, test split",
                                                     "aba53f8f5be2706bb888cc25029c711b26a82ff539fad469fc7a71a87127995d"),
        "scenes20_baseline": table_run("scene repetition: Baseline, 20 apartments", "scenes",
                                       "Baseline, 20 apartments, test split",
                                       "136535c29b605748aa2bf130b79916a40e122b2d20c5fd7c2a080a76899a16e4"),
        "noise_baseline_depth": noise_run("Baseline", "depth",
                                          "66517b0c178992632b4881d0781179621d914f6287884bd7a91bfc076a6c75ec"),
        "noise_baseline_bbox": noise_run("Baseline", "bbox",
                                         "e84f6b15ba0a8ddd531ce75b750204beed2f44658ade86b1bdd182e94aac2b75"),
        "noise_baseline_actuators": noise_run("Baseline", "actuators",
                                              "628ce4da88ee01959c3130725177d9480c302ab5e4d3a84da01f5af8e0821c81"),
        "noise_baseline_all": noise_run("Baseline", "all",
                                        "84ac419d4a32a2c0e274c13eba94775de22a07eeb85745701f3b443b16220e62"),
        "noise_sda_depth": noise_run("SDA S2", "depth",
                                     "caf9e8945da06b41de8df8106dd7f1c348d06544c6a8831199b135fd9cdda781"),
        "noise_sda_bbox": noise_run("SDA S2", "bbox",
                                    "7ac6c389099dda40fdda2dc696d313e71fc66a4872c50d51c6f05d7e8b01f957"),
        "noise_sda_actuators": noise_run("SDA S2", "actuators",
                                         "cab930f25b3b6d7860c2a7f46cf247a69da084bcc843271bd0c227d50c25208d"),
        "noise_sda_all": noise_run("SDA S2", "all",
                                   "c0205d0bfacb5b286ecd1b48de56e66fa5b4b34ac6bd109fc87efc951ac0350f"),
        "baseline_hgps": Policy("Baseline (GT hGPS)", "stage1", "baseline_hgps", "results/study/eval_baseline_hgps",
                          "study_hgps", "+exp=baseline_hgps",
                          {
                           0: "020396c998e7fba328b89fd2dab3a55160e33bc6262e8d610dff55cbc6ef2652",
                           1: "05e242be14b2fed53be8b0b16a0ca157bf91c6bf6b4ed24ede476542b99a74cb",
                           2: "190e829feb8d0ffc5224084d97eab6bc1245bc3a302016c344dd4a187f00357a",
                          }),
    }


def registry() -> Registry:
    """The committed policies as the registry ``sda.zoo`` reads: each seed's finished
    checkpoint (relative to the checkout), sha256 and the metrics of its committed evaluation."""
    entries = {}
    for name, item in policies().items():
        seeds = {}
        for seed, digest in item.sha256.items():
            means = item.metrics(seed)
            seeds[seed] = ZooSeed(str(resolve_checkpoint(item.run(seed)).relative_to(ROOT)), digest,
                                  {k: float(v) for k, v in means.items() if math.isfinite(v)})
        entries[name] = ZooEntry(item.row, item.agent, seeds, f"`+sweep={item.sweep}` ({item.overrides})",
                                 tuple(item.settings), item.protocol)
    return Registry(ROOT / REGISTRY_FILE, entries)


MAIN_SWEEPS = ("habitat_main", "study")  # the main comparisons' sweeps (study.main_table's STUDIES)


def summary() -> str:
    """The README's short zoo table: the names of the main comparisons' policies (the
    ``MAIN_SWEEPS``; the README's results tables above it have their metrics), then how
    many more policies the paper tables add (``results/zoo.md`` lists them all, with metrics)."""
    lines = ["| name | agent | seeds | row | trained by |", "|---|---|---|---|---|"]
    zoo = policies()
    study = {name: item for name, item in zoo.items() if item.sweep.startswith(MAIN_SWEEPS)}
    for name, item in study.items():
        lines.append(f"| `{name}` | {item.agent} | {len(item.sha256)} | {item.row} "
                     f"| `+sweep={item.sweep}` ({item.overrides}) |")
    lines += ["", f"and {len(zoo) - len(study)} policies of the paper's other tables (seed 0 each): "
              "`python -m sda.zoo list` lists every policy with its metrics."]
    return "\n".join(lines) + "\n"


README_START, README_END = "<!-- zoo: python -m study.zoo writes this block -->", "<!-- zoo end -->"


def write() -> None:
    """The registry into ``zoo.json``, its table into ``results/zoo.md`` (the docs include
    it) and ``summary()`` into the README's block."""
    zoo = registry()
    zoo.write()
    (ROOT / "results" / "zoo.md").write_text(table(zoo))
    replace_block(README_START, README_END, summary())


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m study.zoo", description=__doc__.split("\n\n")[0])
    parser.parse_args(argv)
    write()
    print(f"{ROOT / REGISTRY_FILE}, {ROOT / 'results' / 'zoo.md'} and the README's zoo block written")


if __name__ == "__main__":
    main()
