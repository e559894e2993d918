"""experiments.paired_runs: per-world differences and the t-interval over seeds, against a hand computation."""

import json
import math

import pytest

from uav_torchrl.experiments.paired_runs import compare, main

COLUMNS = ("episode", "reward", "collision", "coverage", "search_success", "tracking_steps")


def _eval_folder(path, tracking, coverage, success, collision, suite_seed=2000):
    path.mkdir(parents=True)
    config = {"suite_seed": suite_seed, "episodes": len(tracking)}
    (path / "metrics.json").write_text(json.dumps({"policy": "checkpoint", "config": config, "metrics": {}}))
    rows = [",".join(COLUMNS)]
    for i, (t, c, s, k) in enumerate(zip(tracking, coverage, success, collision, strict=True)):
        rows.append(f"{i},0,{k},{c},{s},{t}")
    (path / "episodes.csv").write_text("\n".join(rows) + "\n")
    return path


def test_paired_differences_by_hand(tmp_path, capsys):
    a0 = _eval_folder(tmp_path / "a0", [10, 20, 30], [0.5, 0.5, 0.5], [1, 0, 1], [0, 0, 1])
    b0 = _eval_folder(tmp_path / "b0", [14, 22, 30], [0.6, 0.5, 0.7], [1, 1, 1], [0, 0, 0])
    a1 = _eval_folder(tmp_path / "a1", [0, 0, 0], [0.2, 0.2, 0.2], [0, 0, 0], [0, 0, 0])
    b1 = _eval_folder(tmp_path / "b1", [8, 8, 8], [0.2, 0.2, 0.2], [0, 0, 0], [1, 0, 0])
    r = compare([a0, a1], [b0, b1])
    p0 = r["pairs"][0]["tracking_steps"]["b_minus_a"]
    d = [4.0, 2.0, 0.0]  # b0 - a0 per world
    sd = math.sqrt(sum((x - 2.0) ** 2 for x in d) / 2)
    assert p0["mean"] == pytest.approx(2.0)
    assert p0["ci_high"] - p0["mean"] == pytest.approx(1.959963984540054 * sd / math.sqrt(3))
    assert r["pairs"][0]["search_success"]["b_minus_a"]["mean"] == pytest.approx(1 / 3)
    assert r["pairs"][1]["collision"]["b_minus_a"]["mean"] == pytest.approx(1 / 3)
    over = r["over_seeds"]["tracking_steps"]["b_minus_a"]  # per-seed means 2 and 8: mean 5, t(1) 12.706 * 3 / sqrt 2
    assert over["mean"] == pytest.approx(5.0)
    assert over["ci_high"] - 5.0 == pytest.approx(12.706 * math.sqrt(18) / math.sqrt(2))
    assert r["over_seeds"]["coverage"]["a"]["mean"] == pytest.approx(0.35)
    out = tmp_path / "cmp.json"
    main([f"a={a0},{a1}", f"b={b0},{b1}", f"out={out}"])
    assert json.loads(out.read_text())["over_seeds"]["tracking_steps"]["b_minus_a"]["mean"] == pytest.approx(5.0)
    assert "over 2 seeds" in capsys.readouterr().out


def test_refuses_different_suites_and_uneven_arms(tmp_path):
    a = _eval_folder(tmp_path / "a", [1, 2], [0, 0], [0, 0], [0, 0], suite_seed=1000)
    b = _eval_folder(tmp_path / "b", [1, 2], [0, 0], [0, 0], [0, 0], suite_seed=2000)
    with pytest.raises(ValueError, match="different suites"):
        compare([a], [b])
    with pytest.raises(ValueError, match="same number of folders"):
        compare([a, a], [b])
    with pytest.raises(ValueError, match="not an evaluate output folder"):
        compare([tmp_path / "nowhere"], [b])
    with pytest.raises(SystemExit, match="usage"):
        main([f"a={a}"])
    with pytest.raises(SystemExit, match="usage"):  # a word without key=, e.g. a forgotten "b=", is not dropped
        main([f"a={a}", f"b={b}", str(b)])
