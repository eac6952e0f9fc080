"""The model zoo: trained policies by name, from a registry file, verified by their sha256.

    python -m sda.zoo list [--where]                        # every policy and seed: its metrics (or weights)
    python -m sda.zoo eval sda_stage2_boxes --seed 1 --episodes 10
    python -m sda.zoo fetch sda_stage2_boxes --seed 0 --url BASE   # registry and weights from a release bundle
    python -m sda.zoo pack OUT                              # a release bundle from the registry's weights

    import sda.zoo
    agent = sda.zoo.load("sda_stage2_boxes", seed=1)        # a LoadedAgent (sda.models.loading)
    rows, summary = sda.zoo.evaluate("sda_stage2_boxes", seed=1, episodes=10)
    print(sda.zoo.list())                                   # where the registry and the weights are

The registry is a JSON file (``zoo.json``): for each policy its row, the agent kind that
plays it, how it was trained, the evaluation settings it was scored with, and per training
seed its checkpoint file (relative to the registry), sha256 and metrics. It is looked for
at ``$SDA_ZOO_REGISTRY``, then ``zoo.json`` in the working directory (a checkout of the
SDA repository has one at its root), then the download cache (``$SDA_ZOO_DIR``, default
``~/.cache/sda/zoo``), where ``fetch`` puts a release bundle's ``registry.json`` and its
``NAME_seedN.pt`` files. Loading checks a file's sha256 first. Nothing is read at import.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path

from sda.checkpoint import resolve_checkpoint
from sda.eval.runner import evaluate_with
from sda.models.loading import LoadedAgent, load_agent, trained_sensors
from sda.sim.metrics import PAPER_METRICS

REGISTRY_ENV, REGISTRY_FILE, BUNDLE_REGISTRY = "SDA_ZOO_REGISTRY", "zoo.json", "registry.json"


@dataclass(frozen=True)
class ZooSeed:
    file: str  # the checkpoint, relative to the registry file's folder
    sha256: str
    metrics: dict = field(default_factory=dict)  # metric -> mean over the episodes it was scored on


@dataclass(frozen=True)
class ZooEntry:
    row: str  # the row of a table it plays
    agent: str  # the trained agent kind that plays it (sda.eval.agents.AGENTS)
    seeds: dict  # training seed -> ZooSeed
    trained_by: str = ""  # the command or sweep that trained it
    settings: tuple[str, ...] = ()  # evaluate.py overrides its evaluation used (ORCA humanoids)
    # the evaluation protocol (conf/protocol/NAME.yaml: the task and split) it was scored on:
    # "study" (env=search, the study and the paper tables) or "habitat" (env=habitat)
    protocol: str = "study"

    def seed(self, seed: int) -> ZooSeed:
        """One training seed; a seed the zoo lacks is refused."""
        if seed not in self.seeds:
            raise ValueError(f"seed={seed} is not in the zoo for this policy; its seeds are {sorted(self.seeds)}")
        return self.seeds[seed]

    def to_json(self) -> dict:
        return {"row": self.row, "agent": self.agent, "trained_by": self.trained_by, "settings": [*self.settings],
                "protocol": self.protocol, "seeds": {str(s): vars(z) for s, z in sorted(self.seeds.items())}}

    @classmethod
    def from_json(cls, data: dict) -> ZooEntry:
        return cls(data["row"], data["agent"], {int(s): ZooSeed(**z) for s, z in data["seeds"].items()},
                   data.get("trained_by", ""), tuple(data.get("settings", ())), data.get("protocol", "study"))


@dataclass(frozen=True)
class Registry:
    path: Path  # the registry file; checkpoint files are relative to its folder
    entries: dict  # name -> ZooEntry

    @classmethod
    def read(cls, path: Path) -> Registry:
        try:
            data = json.loads(Path(path).read_text())
            entries = {name: ZooEntry.from_json(item) for name, item in data["policies"].items()}
        except (OSError, ValueError, KeyError, TypeError) as err:
            raise ValueError(f"{path} is not a zoo registry ({type(err).__name__}: {err})") from None
        return cls(Path(path), entries)

    def write(self, path: Path | None = None) -> Path:
        path = Path(path or self.path)
        doc = {"policies": {name: item.to_json() for name, item in self.entries.items()}}
        path.write_text(json.dumps(doc, indent=1) + "\n")
        return path

    def entry(self, name: str) -> ZooEntry:
        if name not in self.entries:
            raise ValueError(f"{name!r} is not in the zoo; its policies are {sorted(self.entries)}")
        return self.entries[name]

    def file(self, name: str, seed: int) -> Path:
        """Where the registry says a seed's checkpoint is (it may be absent: a checkout
        cloned without its results)."""
        return self.path.parent / self.entry(name).seed(seed).file


def zoo_dir() -> Path:
    """The download cache: ``$SDA_ZOO_DIR``, else ``~/.cache/sda/zoo``."""
    return Path(os.environ.get("SDA_ZOO_DIR") or Path.home() / ".cache" / "sda" / "zoo")


def registry_candidates() -> list[Path]:
    """Where a registry is looked for, in order."""
    given = os.environ.get(REGISTRY_ENV, "")
    return [Path(given)] if given else [Path.cwd() / REGISTRY_FILE, zoo_dir() / BUNDLE_REGISTRY]


def find_registry() -> Path | None:
    return next((path for path in registry_candidates() if path.is_file()), None)


def registry() -> Registry:
    """The registry in use (``registry_candidates``); none found is an error that says where it looked."""
    path = find_registry()
    if path is None:
        raise FileNotFoundError(f"no zoo registry: looked for {' and '.join(map(str, registry_candidates()))}. "
                                "Run from a checkout of the SDA repository (its zoo.json), set $SDA_ZOO_REGISTRY, "
                                "or download a release bundle's: `python -m sda.zoo fetch NAME --url BASE`")
    return Registry.read(path)


def bundle_name(name: str, seed: int) -> str:
    """A policy's seed in a release bundle and in the cache: ``NAME_seedN.pt``."""
    return f"{name}_seed{seed}.pt"


def weights_location(zoo: Registry, name: str, seed: int) -> Path | None:
    """Where a policy's seed is here, unverified: the registry's file, else the download
    cache's; None when neither is."""
    listed, cached = zoo.file(name, seed), zoo_dir() / bundle_name(name, seed)
    return listed if listed.exists() else cached if cached.is_file() else None


def checkpoint(name: str, seed: int = 0, zoo: Registry | None = None) -> Path:
    """The verified checkpoint file of a zoo policy's seed."""
    zoo = zoo or registry()
    where = weights_location(zoo, name, seed)
    if where is None:
        raise FileNotFoundError(f"{name} seed {seed} is neither at {zoo.file(name, seed)} nor in the download cache "
                                f"({zoo_dir() / bundle_name(name, seed)}): `python -m sda.zoo fetch {name} --seed "
                                f"{seed}` downloads it (`python -m sda.zoo list` says where weights are looked for)")
    path = resolve_checkpoint(where) if where.is_dir() else where
    check_digest(path, zoo.entry(name).seed(seed).sha256)
    return path


def check_digest(path: Path, expected: str) -> None:
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    if digest != expected:
        raise ValueError(f"{path} has sha256 {digest}, not the zoo's {expected}: the file changed")


def download(url: str, target: Path, expected: str | None = None) -> Path:
    """``url`` into ``target`` through a temporary file, kept only when complete (and, with
    ``expected``, when its sha256 is that)."""
    target.parent.mkdir(parents=True, exist_ok=True)
    partial = target.with_suffix(".part")
    try:
        with urllib.request.urlopen(url, timeout=60) as response, open(partial, "wb") as out:
            shutil.copyfileobj(response, out)
        if expected:
            check_digest(partial, expected)
    except (OSError, ValueError) as err:
        partial.unlink(missing_ok=True)
        raise ValueError(f"could not fetch {url}: {err}") from None
    os.replace(partial, target)
    return target


def fetch(name: str, seed: int = 0, base_url: str | None = None) -> Path:
    """Download a policy's seed from a release bundle (``base_url``/NAME_seedN.pt, the
    base from ``$SDA_ZOO_URL`` when not given) into the cache, and return it; without a
    registry here, the bundle's ``registry.json`` comes first. The file is kept only if
    its sha256 is the registry's."""
    base = (base_url or os.environ.get("SDA_ZOO_URL", "")).rstrip("/")
    if not base:
        raise ValueError("no release to download from: give the base URL of a zoo bundle (--url, or $SDA_ZOO_URL); "
                         "`python -m sda.zoo pack OUT` writes one from the weights a registry lists")
    if find_registry() is None:
        download(f"{base}/{BUNDLE_REGISTRY}", zoo_dir() / BUNDLE_REGISTRY)
        Registry.read(zoo_dir() / BUNDLE_REGISTRY)  # refuse a file that is not one
    expected = registry().entry(name).seed(seed).sha256
    try:
        return download(f"{base}/{bundle_name(name, seed)}", zoo_dir() / bundle_name(name, seed), expected)
    except ValueError as err:
        raise ValueError(f"{name} seed {seed}: {err}") from None


def pack(out: Path, names=None) -> list[Path]:
    """A release bundle of the registry's policies (all, or ``names``): each seed as
    ``NAME_seedN.pt`` in ``out``, checked against the registry, with ``SHA256SUMS`` and
    the bundle's ``registry.json``; upload the folder's files as release assets and point
    ``$SDA_ZOO_URL`` at them."""
    zoo, out = registry(), Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written, sums, bundled = [], [], {}
    for name in names or [*zoo.entries]:
        item = zoo.entry(name)
        for seed, listed in sorted(item.seeds.items()):
            target = out / bundle_name(name, seed)
            shutil.copyfile(checkpoint(name, seed, zoo), target)
            written.append(target)
            sums.append(f"{listed.sha256}  {target.name}\n")
        bundled[name] = ZooEntry(item.row, item.agent,
                                 {s: ZooSeed(bundle_name(name, s), z.sha256, z.metrics) for s, z in item.seeds.items()},
                                 item.trained_by, item.settings, item.protocol)
    (out / "SHA256SUMS").write_text("".join(sums))
    Registry(out / BUNDLE_REGISTRY, bundled).write()
    return written


def load(name: str, seed: int = 0) -> LoadedAgent:
    """A zoo policy's seed as an agent: ``agent.policy`` acts in ``agent.make_env(sim, n)``."""
    zoo = registry()
    return load_agent(checkpoint(name, seed, zoo), zoo.entry(name).agent)


def evaluate(name: str, seed: int = 0, episodes: int = 10, threads: int = 1, overrides=()) -> tuple[list[dict], dict]:
    """A zoo policy's seed on the first ``episodes`` test episodes of its task (its
    protocol: env=search, or env=habitat for the policies of Habitat's task), as its
    registry says it was scored (so its rows equal the committed ones; ORCA humanoids for
    the ORCA policies); ``overrides`` are more evaluate.py settings (``env.max_steps=500``
    for a quick look)."""
    zoo = registry()
    path, item = checkpoint(name, seed, zoo), zoo.entry(name)
    return evaluate_with([f"agent={item.agent}", f"checkpoints=[{path}]", f"episodes={episodes}",
                          f"+protocol={item.protocol}", f"threads={threads}", *trained_sensors(path), *item.settings,
                          *overrides])


def at_least(lowest: int):
    """An argparse type: a whole number >= ``lowest`` (argparse names the option when refused)."""
    def whole(text: str) -> int:
        value = int(text) if text.lstrip("-").isdigit() else None
        if value is None or value < lowest:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number >= {lowest}")
        return value
    return whole


def table(zoo: Registry) -> str:
    """Every policy and seed with its metrics and how it was trained (Markdown)."""
    lines = ["| name | seed | agent | row | " + " | ".join(PAPER_METRICS) + " | trained by |",
             "|---|---|---|---|" + "---|" * len(PAPER_METRICS) + "---|"]
    for name, item in zoo.entries.items():
        for seed, listed in sorted(item.seeds.items()):
            cells = " | ".join(f"{listed.metrics[k]:.2f}" if k in listed.metrics else "–" for k in PAPER_METRICS)
            lines.append(f"| `{name}` | {seed} | {item.agent} | {item.row} | {cells} | {item.trained_by} |")
    return "\n".join(lines) + "\n"


def locations(zoo: Registry) -> str:
    """Where the registry is, and for every policy and seed where its weights are (or that they are not here)."""
    lines = [f"Registry: {zoo.path}. Weights are looked for where it says, then in the download cache {zoo_dir()} "
             "(`python -m sda.zoo fetch NAME --seed N`)", "", "| name | seed | agent | row | weights |",
             "|---|---|---|---|---|"]
    for name, item in zoo.entries.items():
        for seed in sorted(item.seeds):
            lines.append(f"| `{name}` | {seed} | {item.agent} | {item.row} | "
                         f"{weights_location(zoo, name, seed) or 'not here'} |")
    return "\n".join(lines) + "\n"


def list(where: bool = True) -> str:  # the builtin is not used in this module: sda.zoo.list() as the command
    """What ``python -m sda.zoo list --where`` prints: the registry in use and, for every
    policy and seed, where its weights are; without a registry, where one was looked for.
    ``where=False``: the policies with their metrics instead."""
    try:
        zoo = registry()
    except FileNotFoundError as err:
        return f"{err}\n"
    return locations(zoo) if where else table(zoo)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m sda.zoo", description=__doc__.split("\n\n")[0])
    commands = parser.add_subparsers(dest="command", required=True)
    listing = commands.add_parser("list", help="every policy and seed: its metrics, or with --where its weights")
    listing.add_argument("--where", action="store_true", help="where the registry and each seed's weights are")
    run = commands.add_parser("eval", help="evaluate one policy's seed on test episodes of env=search")
    run.add_argument("name")
    run.add_argument("--seed", type=at_least(0), default=0)
    run.add_argument("--episodes", type=at_least(1), default=10)
    run.add_argument("--threads", type=at_least(0), default=1, help="torch/numba threads; 0: automatic")
    get = commands.add_parser("fetch", help="download one policy's seed into the cache, checked by its sha256")
    get.add_argument("name")
    get.add_argument("--seed", type=at_least(0), default=0)
    get.add_argument("--url", default=None, help="the release bundle's base URL (default: $SDA_ZOO_URL)")
    bundle = commands.add_parser("pack", help="write a release bundle of the registry's policies")
    bundle.add_argument("out")
    args = parser.parse_args(argv)
    try:
        if args.command == "list":
            print(locations(registry()) if args.where else table(registry()), end="")
        elif args.command == "fetch":
            print(fetch(args.name, args.seed, args.url))
        elif args.command == "pack":
            print(f"{len(pack(Path(args.out)))} files, SHA256SUMS and {BUNDLE_REGISTRY} in {args.out}")
        else:
            _, summary = evaluate(args.name, args.seed, args.episodes, args.threads)
            print(" ".join(f"{k} {summary['mean'][k]:.2f}" for k in PAPER_METRICS))
    except (ValueError, FileNotFoundError) as err:
        parser.exit(2, f"python -m sda.zoo {args.command}: error: {err}\n")


if __name__ == "__main__":
    main()
