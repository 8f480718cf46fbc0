"""Fuzz: generated files of every kind against their shared loaders (hypothesis, bounded).

Property: the loaders of a kind either accept a file or raise ``InputError`` with a
non-empty one-line message of bounded length, never any other exception
(``fuzz_cases.outcome``). ``scripts/fuzz_inputs.py`` runs the same cases at >= 10,000.
"""
import pytest
from hypothesis import given

import fuzz_cases

EXAMPLES = {"engine": 300, "map": 300, "scenario": 300, "volumes": 300, "run": 200}


@pytest.mark.parametrize("kind", fuzz_cases.KINDS)
def test_loader_accepts_or_refuses_with_one_line(kind, tmp_path):
    path = tmp_path / f"case.{'mcap' if kind == 'run' else 'yaml'}"
    seen = set()

    @fuzz_cases.fuzz_settings(EXAMPLES[kind])
    @given(data=fuzz_cases.STRATEGIES[kind])
    def check(data):
        path.write_bytes(data)
        seen.add(fuzz_cases.outcome(kind, path)[0])

    check()
    assert seen == {"accepted", "rejected"}, f"{kind}: only {seen}"


def test_chunk_with_a_data_length_past_any_index_is_refused(tmp_path):
    """Found by scripts/fuzz_inputs.py: a chunk's 64-bit data length of 2^64 - 1."""
    data = bytearray(fuzz_cases.GOOD_RUN)
    chunk = 8  # after the magic: walk the top-level records to the first chunk (opcode 6)
    while data[chunk] != 6:
        chunk += 9 + int.from_bytes(data[chunk + 1:chunk + 9], "little")
    name_length = chunk + 9 + 8 + 8 + 8 + 4
    field = name_length + 4 + int.from_bytes(data[name_length:name_length + 4], "little")
    data[field:field + 8] = b"\xff" * 8
    path = tmp_path / "run.mcap"
    path.write_bytes(bytes(data))
    kind, text = fuzz_cases.outcome("run", path)
    assert kind == "rejected" and "damaged" in text
