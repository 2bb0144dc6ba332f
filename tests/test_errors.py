"""One base for imitlab's errors; format, data, retarget and config errors are siblings."""

import itertools

import pytest

from imitlab.errors import ConfigError, DataError, FormatError, ImitlabError, RetargetError
from imitlab.human import HumanDataError
from imitlab.io.mocap import MocapFormatError
from imitlab.io.rcb import RCBFormatError
from imitlab.joints import ModelError
from imitlab.knowledge import KnowledgeError
from imitlab.motion import MotionFormatError

KINDS = {ConfigError: [], FormatError: [MotionFormatError, RCBFormatError, MocapFormatError, KnowledgeError,
                                        ModelError],
         DataError: [HumanDataError], RetargetError: []}


def test_every_error_is_an_imitlab_error_of_exactly_one_kind():
    for kind, members in KINDS.items():
        for cls in [kind, *members]:
            assert issubclass(cls, ImitlabError) and issubclass(cls, ValueError)
            assert [k for k in KINDS if issubclass(cls, k)] == [kind], cls
    for a, b in itertools.combinations(KINDS, 2):
        assert not issubclass(a, b) and not issubclass(b, a)
    # the readers' errors are siblings too: none is inside another
    for a, b in itertools.permutations(KINDS[FormatError], 2):
        assert not issubclass(a, b), (a, b)


def test_the_message_names_where():
    e = MocapFormatError("Frames: must be a count", source="x.bvh", line=12)
    assert str(e) == "x.bvh, line 12: Frames: must be a count" and (e.source, e.line) == ("x.bvh", 12)
    assert str(ImitlabError("plain")) == "plain"


def test_config_errors_are_config_errors():
    from imitlab.config import ImitatorConfig

    with pytest.raises(ConfigError, match="emission_floor"):
        ImitatorConfig(emission_floor=0)
