"""benchmarks/mutation.py applies a mutant, judges it by its tests and restores the file."""

import ast
import textwrap

from benchmarks import mutation as mu

MODULE = textwrap.dedent('''\
    def clamp_count(n, hi):
        """n clipped to [0, hi]."""
        if n < 0:
            return 0
        return min(n, hi)
    ''')
TEST = textwrap.dedent('''\
    from swarm.replicates import clamp_count

    def test_clamp():
        assert clamp_count(5, 3) == 3
        assert clamp_count(2, 3) == 2
    ''')


def _fake_tree(root):
    (root / "swarm").mkdir()
    (root / "swarm" / "__init__.py").write_text("")
    (root / "swarm" / "replicates.py").write_text(MODULE)
    (root / "tests" / "swarm").mkdir(parents=True)
    (root / "tests" / "swarm" / "test_replicates.py").write_text(TEST)


def test_a_mutant_is_applied_judged_and_reverted(tmp_path):
    work = tmp_path / "tree"
    work.mkdir()
    _fake_tree(work)
    original = (work / "swarm" / "replicates.py").read_bytes()
    assert mu.tests_for("swarm/replicates.py", work) == ["tests/swarm/test_replicates.py"]

    by_kind = {}
    for m in mu.generated_mutants("swarm/replicates.py", work):
        by_kind.setdefault((m.kind, m.before), m)
    assert set(by_kind) == {("cmp", "n < 0"), ("int+1", "0"), ("int-1", "0"),
                            ("min/max", "min(n, hi)")}   # the docstring is not mutated
    assert by_kind[("min/max", "min(n, hi)")].after == "(max(n, hi))"
    # the mutated text is exactly the one node replaced
    flipped = by_kind[("cmp", "n < 0")]
    assert flipped.apply(MODULE) == MODULE.replace("if n < 0:", "if (n <= 0):")

    # min -> max breaks clamp_count(5, 3): killed; n < 0 -> n <= 0 changes nothing tested
    killed = mu.run_mutant(by_kind[("min/max", "min(n, hi)")], work, timeout_s=300)
    survived = mu.run_mutant(flipped, work, timeout_s=300)
    assert (killed["status"], survived["status"]) == ("killed", "survived")
    assert killed["tests"] == ["tests/swarm/test_replicates.py"]
    assert (work / "swarm" / "replicates.py").read_bytes() == original

    # the results file is resumable: both are done for this file's content
    assert mu._done_keys([killed, survived]) == {(killed["id"], killed["file_sha"]),
                                                 (survived["id"], survived["file_sha"])}
    summary = mu.summarize([killed, survived], work)   # rows of the current files of work
    assert summary["groups"]["generated"]["score"] == 0.5
    # once the file is edited its rows are stale (their ids may name other code now)
    (work / "swarm" / "replicates.py").write_text(MODULE + "\n# edited\n")
    edited = mu.summarize([killed, survived], work)
    assert edited["stale"] == 2 and edited["groups"] == {}


def test_every_curated_mutant_still_applies_to_the_tree():
    found, missing = mu.curated_mutants()
    assert missing == [], f"curated mutants whose text is gone from the source: {missing}"
    assert len(found) == len(mu.CURATED)
    for m in found:
        source = (mu.REPO / m.path).read_text()
        mutated = m.apply(source)
        assert mutated != source
        ast.parse(mutated)
        assert mu.tests_for(m.path), m.id


def test_generated_mutants_of_a_core_file_are_distinct_real_changes():
    path = "swarm/kernels/rng.py"
    source = (mu.REPO / path).read_text()
    mutants = mu.generated_mutants(path)
    assert len(mutants) > 20
    assert len({m.id for m in mutants}) == len(mutants)
    reference = ast.dump(ast.parse(source))
    for m in mutants:
        assert source[m.offset:m.offset + len(m.before)] == m.before
        assert ast.dump(ast.parse(m.apply(source))) != reference
