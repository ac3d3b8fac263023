"""MuJoCo's warnings collected, not printed or appended to MUJOCO_LOG.TXT in the working
folder (one home, so that rsplan.planar.chain and rsplan.model.robot share it without importing each other)."""

from __future__ import annotations

import contextlib


@contextlib.contextmanager
def captured_warnings():
    """Collect MuJoCo's warning texts instead of letting MuJoCo print them and append them to
    MUJOCO_LOG.TXT in the working folder (restores the old handler), and the Python warnings the
    bindings issue meanwhile (a compiler's "Inertia matrix is too close to singular")."""
    import warnings

    import mujoco

    messages: list[str] = []
    old = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(messages.append)
    try:
        with warnings.catch_warnings(record=True) as caught:  # the bindings' own (a compiler's UserWarning)
            warnings.simplefilter("always")
            try:
                yield messages
            finally:
                messages.extend(str(w.message) for w in caught)
    finally:
        mujoco.set_mju_user_warning(old)
