"""Random command sequences against the ROS-free plant core (no ROS graph, hypothesis).

Strategies and property are in ``command_cases`` (command ranges the engine's or widened;
nothing raises, model time goes on, finite outputs, held commands in range, every command
accepted or rejected, the design command brings the design state back);
``scripts/fuzz_commands.py`` runs the same cases at >= 10,000.
``VCE_FUZZ_EXAMPLES`` sets the number of sequences here (default 30, bounded for CI).
"""
import os

from hypothesis import given

import command_cases
import fuzz_cases

EXAMPLES = int(os.environ.get("VCE_FUZZ_EXAMPLES", "30"))


@fuzz_cases.fuzz_settings(EXAMPLES)
@given(command_cases.CASES)
def test_random_command_sequences(case):
    command_cases.check_sequence(*case)
