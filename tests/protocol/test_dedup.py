from protocol.codec import make_envelope
from protocol.dedup import SeenFilter
from protocol.messages import Intent


def env(sender: str, seq: int):
    return make_envelope(sender, seq, Intent(task="t", cost=1.0))


def test_copies_are_caught_and_reordered_originals_pass():
    f = SeenFilter(window=8)
    assert [f.fresh(env("r1", s)) for s in (1, 3, 2, 3, 1)] == [True, True, True, False, False]
    assert f.fresh(env("r2", 1))  # per sender
    for s in range(4, 40):
        assert f.fresh(env("r1", s))
    assert not f.fresh(env("r1", 10))  # far behind the newest: an old copy
