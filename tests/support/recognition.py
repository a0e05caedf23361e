"""The tests that need the example grammars' speech heard right, marked as failing while they do not.

Issue 14 is open: under the speech grammars coldc derives from examples/machine_tending.cold and
examples/pick_and_place.cold, the recogniser mishears the bundled synthesised recordings (docs/speech.md,
"Status"). These tests are the issue's acceptance criteria. They are strict: the day one passes, the
suite fails until its mark is removed.
"""

import pytest

MISHEARD = pytest.mark.xfail(
    strict=True, reason="issue 14 (open): the example grammars' speech is misheard (docs/speech.md, Status)")
