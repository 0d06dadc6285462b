"""The one bound on a hang in the suite.

A test that waits for a process, a server or a page waits at most ``HANG_S``
seconds: long enough that a slow or busy machine never reaches it (a hang is
what it catches, never a slow run; times belong in ``benchmarks/``), and
settable by ``DRIVELINE_TEST_HANG_S`` for a machine slower still.
"""

import os

HANG_S = float(os.environ.get("DRIVELINE_TEST_HANG_S", "1800"))
