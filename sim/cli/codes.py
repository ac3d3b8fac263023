"""The ``rsplan`` command's exit codes, defined once: 0 realizable / pass, 1 fail, 2 bad input,
3 not realizable (130 on Ctrl-C, 143 on SIGTERM)."""
from rsplan.core.outcome import FAIL, PASS, UNREALIZABLE

EXIT_OK, EXIT_FAIL, EXIT_BAD_INPUT, EXIT_UNREALIZABLE = 0, 1, 2, 3
EXIT_INTERRUPTED, EXIT_TERMINATED = 130, 143


def exit_code(verdict: str) -> int:
    """The exit code of a run's or a sweep's verdict (rsplan.core.outcome's words)."""
    return {PASS: EXIT_OK, FAIL: EXIT_FAIL, UNREALIZABLE: EXIT_UNREALIZABLE}[verdict]
