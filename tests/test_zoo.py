"""The model zoo: the registry mechanism (``sda.zoo``) and the repository's registry of its
committed policies (``study.zoo``): every policy is listed with its metrics, verified by
its sha256, and plays its committed test episodes exactly as the study's evaluation did."""

import csv
import json
import subprocess
import sys

import pytest

import sda.zoo as zoo
from study import zoo as committed

ROOT = committed.ROOT


@pytest.fixture
def checkout_registry(monkeypatch):
    monkeypatch.setenv(zoo.REGISTRY_ENV, str(ROOT / zoo.REGISTRY_FILE))


def test_the_committed_registry_is_generated_from_the_study_layer_and_lists_every_policy(checkout_registry, capsys):
    generated = committed.registry()
    on_disk = zoo.registry()
    assert on_disk.entries == generated.entries  # zoo.json is up to date: `python -m study.zoo` wrote it
    assert sum(len(item.seeds) for item in on_disk.entries.values()) == 66  # every finished run of the study, tables
    zoo.main(["list"])
    out = capsys.readouterr().out
    for name, item in on_disk.entries.items():
        for seed, listed in item.seeds.items():
            means = committed.policies()[name].metrics(seed)
            assert listed.metrics["S"] == means["S"]
            assert f"| `{name}` | {seed} | {item.agent} | {item.row} | {means['S']:.2f} | {means['SPS']:.2f} |" in out


def test_every_zoo_checkpoint_matches_its_sha256_and_bad_names_are_refused(checkout_registry):
    registry = zoo.registry()
    for name, item in registry.entries.items():
        for seed in item.seeds:
            assert zoo.checkpoint(name, seed, registry).is_file()
    with pytest.raises(ValueError, match="'sda' is not in the zoo; its policies are"):
        zoo.load("sda")
    with pytest.raises(ValueError, match=r"seed=7 is not in the zoo for this policy; its seeds are \[0\]"):
        zoo.load("sda_stage1_paper_frame", seed=7)
    baseline = registry.entries["baseline"]
    changed = zoo.ZooEntry(baseline.row, baseline.agent,
                           {0: zoo.ZooSeed(baseline.seeds[0].file, "0" * 64, baseline.seeds[0].metrics)})
    tampered = zoo.Registry(registry.path, {**registry.entries, "baseline": changed})
    with pytest.raises(ValueError, match="not the zoo's 0000"):
        zoo.checkpoint("baseline", 0, tampered)


def test_a_file_that_is_not_a_registry_is_refused_by_name(tmp_path, monkeypatch):
    bad = tmp_path / "zoo.json"
    bad.write_text(json.dumps({"policies": {"x": {"row": "r"}}}))
    monkeypatch.setenv(zoo.REGISTRY_ENV, str(bad))
    with pytest.raises(ValueError, match=f"{bad} is not a zoo registry \\(KeyError"):
        zoo.registry()


@pytest.mark.slow
@pytest.mark.parametrize("name", ["baseline", "sda_stage1_budget", "habitat_baseline", "habitat_sda_stage1",
                                  "habitat_sda_stage2"])
def test_a_zoo_policy_replays_its_committed_test_episodes_exactly(name, checkout_registry):
    """The outcome of each of the first 5 episodes (success, collision, first encounter,
    follow steps) exactly; distances to 1e-4 relative: the committed CSVs were written on
    an AVX-512 or AVX2 CPU, and another CPU's float kernels round differently. The budget
    policy's evaluation loaded a snapshot: its final, weights-only file must play the same."""
    item = committed.policies()[name]
    rows, _ = zoo.evaluate(name, seed=0, episodes=10)
    evaluated = item.evaluated or str(item.run(0).relative_to(ROOT))
    committed_rows = [r for r in csv.DictReader(open(ROOT / item.evaluation / "episodes.csv"))
                      if r["run"] == evaluated]
    assert committed_rows, evaluated
    for episode in range(5):
        ours = next(r for r in rows if int(r["episode_id"]) == episode)
        theirs = next(r for r in committed_rows if int(float(r["episode_id"])) == episode)
        for key in ("S", "F", "CR", "ES", "first_encounter_step", "follow_steps", "episode_steps", "failure_cause"):
            assert str(ours[key]) == theirs[key] or float(ours[key]) == float(theirs[key]), (episode, key)
        for key in ("SPS", "TD"):
            assert float(ours[key]) == pytest.approx(float(theirs[key]), rel=1e-4), (episode, key)


def test_a_table_policy_is_evaluated_with_its_table_s_settings(monkeypatch, checkout_registry):
    """An ORCA policy plays ORCA humanoids, as its committed evaluation did."""
    from sda.eval import runner
    seen = []
    monkeypatch.setattr(runner, "evaluate", lambda cfg, runs_from: seen.append(cfg) or ([], {}))
    zoo.evaluate("orca_baseline", episodes=1)
    zoo.evaluate("baseline", episodes=1)
    zoo.evaluate("habitat_baseline", episodes=1)
    assert (seen[0].env.human_avoidance, seen[0].env.waypoint_radius) == ("orca", 0.2)
    assert seen[1].env.human_avoidance == "none"
    from sda.resources import env_preset
    from sda.sim.config import make_config
    # a policy of Habitat's task plays env=habitat's test episodes, as study.main_table scored it
    assert seen[2].env == make_config(**{**env_preset("habitat"), "split": "test"}) != seen[1].env


def test_the_readme_and_docs_zoo_tables_are_generated_from_the_registry():
    from study.readme import block
    assert block(committed.README_START, committed.README_END) == committed.summary()
    assert zoo.table(zoo.Registry.read(ROOT / zoo.REGISTRY_FILE)) == (ROOT / "results" / "zoo.md").read_text()


def test_the_readme_summary_names_the_study_policies_and_counts_the_rest():
    summary = committed.summary()
    assert "| `sda_stage1` | stage1 | 3 | SDA S1 (GT traj) |" in summary
    assert "| `traj1_robot` |" not in summary  # a paper-table policy: counted, not listed
    assert "| `habitat_baseline` | stage1 | 3 |" in summary  # the main comparison on Habitat's task
    tables = sum(not item.sweep.startswith(committed.MAIN_SWEEPS) for item in committed.policies().values())
    assert tables > 0 and f"and {tables} policies of the paper's other tables" in summary


def test_the_zoo_imports_without_a_checkout_and_says_where_it_looked_for_a_registry(tmp_path):
    """An installed package, run outside a checkout: importing reads nothing; listing says
    where a registry was looked for; with one, ``--where`` says which seeds are not here."""
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "SDA_ZOO_DIR": str(tmp_path / "cache")}
    probe = ("import builtins, pathlib\nopened = []\nopen_, read = builtins.open, pathlib.Path.read_text\n"
             "builtins.open = lambda f, *a, **k: opened.append(str(f)) or open_(f, *a, **k)\n"
             "pathlib.Path.read_text = lambda p, *a, **k: opened.append(str(p)) or read(p, *a, **k)\n"
             "import sda.zoo\n"
             "print('registries read at import:', sum(p.endswith(('zoo.json', 'registry.json')) for p in opened))\n"
             "print(sda.zoo.list())\nsda.zoo.main(['list'])")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=tmp_path, env=env,
                         timeout=300)
    assert "registries read at import: 0" in out.stdout, out.stderr
    assert f"no zoo registry: looked for {tmp_path / 'zoo.json'} and {tmp_path / 'cache' / 'registry.json'}" \
        in out.stdout  # sda.zoo.list() says where it looked
    assert out.returncode == 2 and f"no zoo registry: looked for {tmp_path / 'zoo.json'} and " in out.stderr
    listed = json.loads((ROOT / zoo.REGISTRY_FILE).read_text())
    (tmp_path / "zoo.json").write_text(json.dumps(listed))  # a registry whose files are not beside it
    out = subprocess.run([sys.executable, "-m", "sda.zoo", "list", "--where"], capture_output=True, text=True,
                         cwd=tmp_path, env=env, timeout=300)
    assert out.returncode == 0, out.stderr
    assert f"Registry: {tmp_path / 'zoo.json'}" in out.stdout
    assert "| `baseline` | 0 | stage1 | Baseline | not here |" in out.stdout


def test_a_wheel_user_fetches_a_policy_from_a_release_bundle_checked_by_its_sha256(
        tmp_path, monkeypatch, capsys, checkout_registry):
    """``pack`` writes the bundle from this checkout's registry; a local HTTP server on the
    loopback address serves it; an installation without a registry fetches the bundle's
    and a seed into its cache and loads it; a tampered download is refused and leaves
    nothing in the cache."""
    import functools
    import http.server
    import threading
    bundle = tmp_path / "release"
    (written,) = zoo.pack(bundle, names=["baseline"])[:1]
    assert written.name == "baseline_seed0.pt" and "baseline_seed0.pt" in (bundle / "SHA256SUMS").read_text()
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(bundle))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    url = f"http://127.0.0.1:{server.server_address[1]}"
    monkeypatch.delenv(zoo.REGISTRY_ENV)  # as a wheel sees it: no registry, no results/
    monkeypatch.chdir(tmp_path)
    cache = tmp_path / "cache"
    monkeypatch.setenv("SDA_ZOO_DIR", str(cache))
    try:
        with pytest.raises(FileNotFoundError, match="no zoo registry"):
            zoo.load("baseline", seed=0)
        zoo.main(["fetch", "baseline", "--seed", "0", "--url", url])
        assert capsys.readouterr().out.strip() == str(cache / "baseline_seed0.pt")
        assert zoo.load("baseline", seed=0).kind == "stage1"
        where = zoo.locations(zoo.registry())
        assert f"| `baseline` | 0 | stage1 | Baseline | {cache / 'baseline_seed0.pt'} |" in where
        (bundle / "baseline_seed1.pt").write_bytes(b"not the weights")  # a tampered download
        with pytest.raises(ValueError, match="sha256 .*, not the zoo's"):
            zoo.fetch("baseline", 1, url)
        assert sorted(p.name for p in cache.iterdir()) == ["baseline_seed0.pt", "registry.json"]
        monkeypatch.delenv("SDA_ZOO_URL", raising=False)
        with pytest.raises(SystemExit):
            zoo.main(["fetch", "baseline"])
        assert "no release to download from" in capsys.readouterr().err
    finally:
        server.shutdown()


def test_a_registry_written_before_protocols_reads_as_the_study_s_and_round_trips():
    """Entries of an older zoo.json have no "protocol": they were all scored on env=search."""
    old = {"row": "r", "agent": "stage1", "seeds": {"0": {"file": "f.pt", "sha256": "ab", "metrics": {"S": 0.5}}}}
    entry = zoo.ZooEntry.from_json(old)
    assert entry.protocol == "study" and entry.seed(0).metrics == {"S": 0.5}
    habitat = zoo.ZooEntry.from_json({**old, "protocol": "habitat"})
    assert habitat.protocol == "habitat" and zoo.ZooEntry.from_json(habitat.to_json()) == habitat
