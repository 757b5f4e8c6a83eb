"""`Scenario.experiment`, `Results` and `merge`: the content of the command's results.json and
results.csv, shards merged into one run, and errors with the command's messages."""

import csv
import json
import math

import pytest

import flatsense

TIMING = {"solve_seconds", "wall_seconds", "threads", "command"}


def without_timing(value):
    """`value` without its timing keys (at any depth) and the comparisons of solve time."""
    if isinstance(value, dict):
        return {k: without_timing(v) for k, v in value.items() if k not in TIMING}
    if isinstance(value, list):
        return [without_timing(v) for v in value if not (isinstance(v, dict) and v.get("metric") == "solve_seconds")]
    return value


@pytest.fixture(scope="module")
def unicycle():
    return flatsense.Scenario.load("unicycle")


def test_results_hold_what_the_command_writes(unicycle, cli, tmp_path):
    code, _, err = cli("experiment", "unicycle", "--paths", "3", "--runs", "2", "--out", tmp_path / "cli")
    assert code == 0, err
    written = json.loads((tmp_path / "cli" / "results.json").read_text())
    results = unicycle.experiment(paths=3, runs=2)
    assert without_timing(results.to_dict()) == without_timing(written)
    assert without_timing(results.summary) == without_timing(written["summary"])
    assert without_timing(results.paths) == without_timing(written["paths"])
    assert results.comparisons[0].keys() == written["comparisons"][0].keys()
    assert results.shard is None and results.online is None


def test_records_are_the_rows_of_results_csv(unicycle, tmp_path):
    results = unicycle.experiment(paths=2, runs=2, methods=["random", "as"], estimators=["ekf", "ukf"])
    records = results.to_records()
    folder = results.write(tmp_path / "run")
    with open(folder / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(records) == len(rows) == 2 * 2
    assert list(records[0]) == list(rows[0]), "the same columns, in order"
    for record, row in zip(records, rows):
        for column, value in record.items():
            cell = row[column]
            if value is None:
                assert cell == "", column
            elif isinstance(value, bool):
                assert cell == str(value).lower(), column
            elif isinstance(value, float):
                assert float(cell) == value, column  # the shortest round-trip form reads back exactly
            else:
                assert cell == str(value), column
    assert {"ekf.rms_final", "ukf.nees_final", "lambda_min_gramian"} <= set(records[0])
    assert all(isinstance(r["path"], int) and r["method"] in ("random", "as") for r in records)


def test_three_shards_merged_are_one_run(unicycle, tmp_path):
    whole = unicycle.experiment(paths=5, runs=2)
    folders = []
    for i in (1, 2, 3):
        shard = unicycle.experiment(paths=5, runs=2, shard=(i, 3))
        assert shard.shard == (i, 3)
        folders.append(shard.write(tmp_path / f"shard{i}"))
    merged = flatsense.merge(tmp_path / "merged", list(reversed(folders)))
    assert without_timing(merged.to_dict()) == without_timing(whole.to_dict())
    assert (tmp_path / "merged" / "results.json").exists()
    with pytest.raises(ValueError, match="shard 2/3 is missing"):
        flatsense.merge(tmp_path / "partial", [folders[0], folders[2]])


def test_online_variants_come_with_their_latency(unicycle):
    results = unicycle.experiment(
        paths=2, runs=1, methods=["random", "as"], estimators=["ekf"], control="tracking", online=True, replan_every=20
    )
    assert results.online["replan_every"] == 20
    latency = results.online["latency"][0]
    assert (latency["method"], latency["estimator"]) == ("as-online", "ekf")
    ekf = results.paths[0]["methods"]["as-online"]["ekf"]
    assert ekf["replans"] > 0 and math.isfinite(ekf["rms_final"])


@pytest.mark.parametrize(
    "options, needle",
    [
        ({"paths": -1}, "paths: expected a non-negative integer"),
        ({"paths": 0}, "--paths = 0"),
        ({"methods": ["as", "bogus"]}, "--methods: unknown method `bogus`"),
        ({"methods": ["as", "as-online"]}, "`as-online` is an online variant"),
        ({"estimators": ["kalman"]}, "--estimators: unknown estimator `kalman`"),
        ({"truth": "sideways"}, "--truth"),
        ({"online": True}, "--online"),
        ({"online": "yes"}, "online: expected True or False"),
        ({"shard": (0, 2)}, "--shard = 0/2"),
        ({"shard": "1/2"}, "shard: expected a pair"),
        ({"seed": -1}, "seed = -1"),
        ({"threads": 0}, "--threads = 0"),
        ({"pathz": 3}, "pathz: not an argument of experiment"),
    ],
)
def test_bad_arguments_raise_value_errors_naming_them(unicycle, options, needle):
    with pytest.raises(ValueError) as error:
        unicycle.experiment(**options)
    assert needle in str(error.value)


def test_merge_refuses_what_is_not_a_shard(tmp_path):
    with pytest.raises(ValueError, match="not a shard folder"):
        flatsense.merge(tmp_path / "out", [tmp_path])
    with pytest.raises(ValueError, match="^dirs: expected a list of folders .*one folder, not a list"):
        flatsense.merge(tmp_path / "out", str(tmp_path))
    with pytest.raises(ValueError, match=r"^dirs\[1\]: expected a folder"):
        flatsense.merge(tmp_path / "out", [tmp_path, 3])
    with pytest.raises(ValueError, match="^out: expected a folder"):
        flatsense.merge(None, [tmp_path])
