"""The model zoo: every committed policy is listed with its metrics, verified by its
sha256, and plays its committed test episodes exactly as the study's evaluation did."""

import csv

import pytest

import sda.zoo as zoo


def test_the_zoo_lists_every_committed_policy_with_its_metrics(capsys):
    zoo.main(["list"])
    out = capsys.readouterr().out
    for name, item in zoo.registry().items():
        for seed in item.sha256:
            means = item.metrics(seed)
            assert f"| `{name}` | {seed} | {item.agent} | {item.row} | {means['S']:.2f} | {means['SPS']:.2f} |" in out
    assert sum(len(item.sha256) for item in zoo.registry().values()) == 51  # every finished run of the study and tables


def test_every_zoo_checkpoint_matches_its_sha256_and_bad_names_are_refused(tmp_path, monkeypatch):
    for name, item in zoo.registry().items():
        for seed in item.sha256:
            assert zoo.checkpoint(name, seed).is_file()
    with pytest.raises(ValueError, match="'sda' is not in the zoo; its policies are"):
        zoo.load("sda")
    with pytest.raises(ValueError, match=r"seed=7 is not in the zoo for this policy; its seeds are \[0\]"):
        zoo.load("sda_stage1_paper_frame", seed=7)
    changed = zoo.ZooEntry(**{**zoo.registry()["baseline"].__dict__, "sha256": {0: "0" * 64}})
    monkeypatch.setitem(zoo.registry(), "baseline", changed)
    with pytest.raises(ValueError, match="not the zoo's 0000"):
        zoo.checkpoint("baseline", 0)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["baseline", "sda_stage1_budget"])
def test_a_zoo_policy_replays_its_committed_test_episodes_exactly(name):
    """The outcome of each of the first 5 episodes (success, collision, first encounter,
    follow steps) exactly; distances to 1e-4 relative: the committed CSVs were written on
    an AVX-512 or AVX2 CPU, and another CPU's float kernels round differently. The budget
    policy's evaluation loaded a snapshot: its final, weights-only file must play the same."""
    item = zoo.registry()[name]
    rows, _ = zoo.evaluate(name, seed=0, episodes=10)
    evaluated = item.evaluated or str(item.run(0).relative_to(zoo.ROOT))
    committed = [r for r in csv.DictReader(open(zoo.ROOT / item.evaluation / "episodes.csv"))
                 if r["run"] == evaluated]
    assert committed, evaluated
    for episode in range(5):
        ours = next(r for r in rows if int(r["episode_id"]) == episode)
        theirs = next(r for r in committed if int(float(r["episode_id"])) == episode)
        for key in ("S", "F", "CR", "ES", "first_encounter_step", "follow_steps", "episode_steps", "failure_cause"):
            assert str(ours[key]) == theirs[key] or float(ours[key]) == float(theirs[key]), (episode, key)
        for key in ("SPS", "TD"):
            assert float(ours[key]) == pytest.approx(float(theirs[key]), rel=1e-4), (episode, key)


def test_a_table_policy_is_evaluated_with_its_table_s_settings(monkeypatch):
    """An ORCA policy plays ORCA humanoids, as its committed evaluation did."""
    from sda.eval import runner
    seen = []
    monkeypatch.setattr(runner, "evaluate", lambda cfg: seen.append(cfg) or ([], {}))
    zoo.evaluate("orca_baseline", episodes=1)
    zoo.evaluate("baseline", episodes=1)
    assert (seen[0].env.human_avoidance, seen[0].env.waypoint_radius) == ("orca", 0.2)
    assert seen[1].env.human_avoidance == "none"


def test_the_readme_and_docs_zoo_tables_are_generated_from_the_list():
    readme = (zoo.ROOT / "README.md").read_text()
    block = readme.split(zoo.README_START + "\n", 1)[1].split(zoo.README_END, 1)[0]
    assert block == zoo.summary()
    assert zoo.table() == (zoo.ROOT / "results" / "zoo.md").read_text()


def test_the_readme_summary_names_the_study_policies_and_counts_the_rest():
    summary = zoo.summary()
    assert "| `sda_stage1` | stage1 | 3 | SDA S1 (GT traj) |" in summary
    assert "| `traj1_robot` |" not in summary  # a paper-table policy: counted, not listed
    tables = sum(not item.sweep.startswith("study") for item in zoo.registry().values())
    assert tables > 0 and f"and {tables} policies of the paper's other tables" in summary


def test_the_zoo_imports_and_lists_where_its_weights_are_looked_for_without_a_checkout(tmp_path, monkeypatch):
    """An installed package has no results/: importing the zoo reads nothing from disk, and
    listing says where the weights are looked for and that they are not there."""
    import subprocess
    import sys
    probe = ("from omegaconf import OmegaConf\nloads = []\nreal = OmegaConf.load\n"
             "OmegaConf.load = lambda path: loads.append(str(path)) or real(path)\n"
             "import sda.zoo\nprint('overrides read at import:', sum('overrides.yaml' in p for p in loads))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert out.returncode == 0 and "overrides read at import: 0" in out.stdout, out.stderr
    monkeypatch.setattr(zoo, "ROOT", tmp_path)  # as a wheel sees it: no results/ beside the package
    zoo.registry.cache_clear()
    try:
        listing = zoo.locations()
        assert f"looked for under {tmp_path / 'results'} (not here" in listing
        assert "| `baseline` | 0 | stage1 | Baseline | not here |" in listing
        with pytest.raises(FileNotFoundError, match="python -m sda.zoo list"):
            zoo.checkpoint("baseline", 0)
    finally:
        zoo.registry.cache_clear()


def test_a_wheel_user_fetches_a_policy_from_a_release_bundle_checked_by_its_sha256(tmp_path, monkeypatch, capsys):
    """``pack`` writes the bundle from this checkout; a local HTTP server on the loopback
    address serves it; an installation without results/ fetches a seed into its cache and
    loads it; a tampered download is refused and leaves nothing in the cache."""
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
    monkeypatch.setattr(zoo, "ROOT", tmp_path / "site-packages")  # as a wheel sees it: no results/
    monkeypatch.setenv("SDA_ZOO_DIR", str(tmp_path / "cache"))
    zoo.registry.cache_clear()
    try:
        with pytest.raises(FileNotFoundError, match="python -m sda.zoo fetch baseline --seed 0"):
            zoo.load("baseline", seed=0)
        zoo.main(["fetch", "baseline", "--seed", "0", "--url", url])
        assert capsys.readouterr().out.strip() == str(tmp_path / "cache" / "baseline_seed0.pt")
        assert zoo.load("baseline", seed=0).kind == "stage1"
        assert f"| `baseline` | 0 | stage1 | Baseline | {tmp_path / 'cache' / 'baseline_seed0.pt'} |" in zoo.locations()
        (bundle / "baseline_seed1.pt").write_bytes(b"not the weights")  # a tampered download
        with pytest.raises(ValueError, match="sha256 .*, not the zoo's"):
            zoo.fetch("baseline", 1, url)
        assert sorted(p.name for p in (tmp_path / "cache").iterdir()) == ["baseline_seed0.pt"]
        monkeypatch.delenv("SDA_ZOO_URL", raising=False)
        with pytest.raises(SystemExit):
            zoo.main(["fetch", "baseline"])
        assert "no release to download from" in capsys.readouterr().err
    finally:
        server.shutdown()
        zoo.registry.cache_clear()
