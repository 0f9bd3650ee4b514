"""Mutated bundled scenarios through `locoman plan`: every outcome is a clean exit.

A seeded generator deletes keys, changes types, puts in NaN, inf, huge and negative
numbers, bad names, deep nesting, long and odd strings, and damages the text itself (cut,
byte flips, a byte-order mark). Each case runs `scenarios.cli.main(["plan", ...])` in
process with a search budget of a few iterations and must exit 0, 1 or 2, print no traceback, and on
exit 2 leave nothing on disk (no plan file, no folder). A case that fails prints its seed:
`case_text(seed)` rebuilds it.
"""

from __future__ import annotations

import json
import math
import random
import tomllib
from pathlib import Path

import pytest

from scenarios.cli import main
from scenarios.schema import SCENARIO_DIR

BUNDLED = ("mm_table_grasp", "humanoid_walk", "humanoid_remove_object")
BASES = {name: tomllib.loads((SCENARIO_DIR / f"{name}.toml").read_text()) for name in BUNDLED}
MAX_ITERATIONS, TIME_LIMIT = 20, 0.5  # the search budget of a case: milliseconds, found or not
FAST_CASES, SLOW_CASES = 300, 3000


# --- a small TOML writer for the values the mutations produce ------------------------------

def _key(k: str) -> str:
    return k if k and all(c.isalnum() or c in "_-" for c in k) and k.isascii() else json.dumps(k)


def _value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(data: dict) -> str:
    lines = [f"{_key(k)} = {_value(v)}" for k, v in data.items()
             if not isinstance(v, dict) and not _is_table_array(v)]
    for k, v in data.items():
        if isinstance(v, dict):
            lines.append(f"[{_key(k)}]")
            lines += [f"{_key(kk)} = {_value(vv)}" for kk, vv in v.items()]
        elif _is_table_array(v):
            for item in v:
                lines.append(f"[[{_key(k)}]]")
                lines += [f"{_key(kk)} = {_value(vv)}" for kk, vv in item.items()]
    return "\n".join(lines) + "\n"


def _is_table_array(v: object) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


# --- mutations ----------------------------------------------------------------------------

ODD_VALUES = [math.nan, math.inf, -math.inf, 1e308, -1e308, 10**18, -(10**18), 2**63 - 1,
              -1, 0, 0.0, -0.0, 1e-300, True, False, "", "x", "\u00e9\u4e2d", "a\nb", [],
              [1], [1, 2, 3, 4], [[1, 2]], ["a", "b"], {}, {"x": 1}, [math.nan, 0.0],
              [1e308, -1e308, 1e308]]
BAD_NAMES = ["../../escaped", "/tmp/locoman-fuzz/escaped", ".hidden", "a/b", "", " ",
             "x" * 500, "nul\u0001", "..", "a b", "caf\u00e9"]


def _paths(data: object, prefix: tuple = ()) -> list[tuple]:
    """The addressable places in the document, dict keys and list items, 6 levels deep."""
    out: list[tuple] = []
    if len(prefix) >= 6:
        return out
    if isinstance(data, dict):
        for k, v in data.items():
            out.append((*prefix, k))
            out += _paths(v, (*prefix, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out.append((*prefix, i))
            out += _paths(v, (*prefix, i))
    return out


def _parent(data: object, path: tuple) -> object:
    for step in path[:-1]:
        data = data[step]
    return data


def _random_number(rng: random.Random) -> float:
    return rng.choice([rng.uniform(-1e6, 1e6), -rng.uniform(0, 10), rng.uniform(0, 1e-6),
                       10.0 ** rng.randint(-320, 308), -(10.0 ** rng.randint(-10, 308))])


def mutate(data: dict, rng: random.Random) -> None:
    """One structural change somewhere in `data`."""
    places = _paths(data)
    path = rng.choice(places)
    parent = _parent(data, path)
    leaf = path[-1]
    op = rng.randrange(9)
    if op == 0:  # delete
        del parent[leaf]
    elif op == 1:  # an odd value of another type
        parent[leaf] = rng.choice(ODD_VALUES)
    elif op == 2:  # a number far from sane
        parent[leaf] = _random_number(rng)
    elif op == 3:  # a negated or scaled number
        v = parent[leaf]
        if isinstance(v, int | float) and not isinstance(v, bool):
            parent[leaf] = rng.choice([-v, v * 1e6, v * 1e-6, v + 1e-3, int(v)])
        else:
            parent[leaf] = -1
    elif op == 4:  # a bad name
        data["name"] = rng.choice(BAD_NAMES)
    elif op == 5:  # nesting
        depth = rng.choice([2, 10, 100])  # thousands deep: see damage_text
        v: object = parent[leaf]
        for _ in range(depth):
            v = [v]
        parent[leaf] = v
    elif op == 6:  # an unknown key
        target = parent if isinstance(parent, dict) else data
        target[rng.choice(["extra", "X", "planner2", "événement", "seed"])] = 1
    elif op == 7:  # a long or odd string
        parent[leaf] = rng.choice(["y" * rng.randint(1, 20000), "\u202e\u0000?"[:2], "'\"\\",
                                   "mobile_manipulator", "humanoid", "sequential"])
    else:  # a table where a value was, or a value where a table was
        parent[leaf] = {"min": [0, 0], "max": [1, 1], "height": 0.5} if rng.random() < 0.5 \
            else [parent[leaf], parent[leaf]]


def damage_text(text: str, rng: random.Random) -> bytes:
    raw = text.encode("utf-8")
    op = rng.randrange(5)
    if op == 0:
        return raw[: rng.randrange(len(raw))]
    if op == 1:
        b = bytearray(raw)
        for _ in range(rng.randint(1, 5)):
            b[rng.randrange(len(b))] = rng.randrange(256)
        return bytes(b)
    if op == 2:
        return b"\xef\xbb\xbf" + raw
    if op == 3:
        return raw.replace(b"\n", b"\n" * rng.randint(0, 2), rng.randint(0, 5))
    lines = raw.split(b"\n")  # a value nested thousands deep (the reader recurses)
    i = rng.choice([i for i, line in enumerate(lines) if b" = " in line])
    key, value = lines[i].split(b" = ", 1)
    depth = rng.choice([500, 3000, 20000])
    lines[i] = key + b" = " + b"[" * depth + value + b"]" * depth
    return b"\n".join(lines)


def case_text(seed: int) -> bytes:
    """The scenario file of fuzz case `seed`."""
    rng = random.Random(seed)
    data = json.loads(json.dumps(BASES[rng.choice(BUNDLED)]))  # a deep copy of plain values
    for _ in range(rng.choice([0, 1, 1, 1, 2, 3])):
        if _paths(data):
            mutate(data, rng)
    text = to_toml(data)
    return damage_text(text, rng) if rng.random() < 0.25 else text.encode("utf-8")


# --- the check ------------------------------------------------------------------------------

def run_case(seed: int, folder: Path, capsys) -> None:
    folder.mkdir()
    scenario = folder / "case.toml"
    scenario.write_bytes(case_text(seed))
    out = folder / "out" / "plan.json"
    code = main(["plan", str(scenario), "--out", str(out)])
    captured = capsys.readouterr()
    where = f"fuzz case {seed} ({scenario}): exit {code}\n{captured.err[-2000:]}"
    assert code in (0, 1, 2), where
    assert "Traceback" not in captured.err, where
    if code == 2:
        assert captured.err.startswith("locoman: error: "), where
        assert sorted(p.name for p in folder.iterdir()) == ["case.toml"], where
    else:
        assert json.loads(out.read_text())["mode"] in ("parallel", "sequential"), where


@pytest.fixture
def small_budget(monkeypatch):
    """`locoman plan` as it is, with the search cut to a few iterations."""
    import scenarios.problem

    real = scenarios.problem.plan_scenario

    def budgeted(scenario, seed=None, mode=None, **overrides):
        return real(scenario, seed=seed, mode=mode,
                    max_iterations=min(scenario.planner.max_iterations, MAX_ITERATIONS),
                    time_limit=min(scenario.planner.time_limit, TIME_LIMIT))

    monkeypatch.setattr(scenarios.problem, "plan_scenario", budgeted)


def _sweep(seeds: range, tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)  # a default output would land here, never in the repo
    for seed in seeds:
        run_case(seed, tmp_path / f"case{seed}", capsys)
    assert not Path("/tmp/locoman-fuzz").exists()
    assert [p.name for p in tmp_path.iterdir() if not p.name.startswith("case")] == [], \
        "something was written outside a case's folder"


def test_fuzzed_scenarios_exit_cleanly(tmp_path, monkeypatch, capsys, small_budget):
    _sweep(range(FAST_CASES), tmp_path, monkeypatch, capsys)


def test_the_generator_reaches_every_outcome(tmp_path, monkeypatch, capsys, small_budget):
    """The fuzzing is worth something only if it produces valid and invalid files."""
    monkeypatch.chdir(tmp_path)
    codes = set()
    for seed in range(60):
        folder = tmp_path / f"c{seed}"
        folder.mkdir()
        (folder / "case.toml").write_bytes(case_text(seed))
        codes.add(main(["plan", str(folder / "case.toml")]))
        capsys.readouterr()
    assert {0, 2} <= codes


@pytest.mark.slow
def test_many_more_fuzzed_scenarios_exit_cleanly(tmp_path, monkeypatch, capsys,
                                                 small_budget):
    _sweep(range(FAST_CASES, FAST_CASES + SLOW_CASES), tmp_path, monkeypatch, capsys)
