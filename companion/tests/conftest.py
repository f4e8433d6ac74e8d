import pytest

from policy_factory import make_policy


@pytest.fixture
def policy_file(tmp_path):
    return make_policy(tmp_path / "policy.onnx")
