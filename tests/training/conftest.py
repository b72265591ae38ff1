import pytest

pytest.importorskip("torch")
pytest.importorskip("yaml")

from training_data import small_dataset  # noqa: E402


@pytest.fixture
def s3_data():
    return small_dataset("S3")
