"""Where the corpus is (KINETREE_CORPUS, default ../shared/corpus from the repository root)."""

import os
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]
CORPUS = pathlib.Path(os.environ.get("KINETREE_CORPUS", REPO.parent / "shared" / "corpus"))


@pytest.fixture(scope="session")
def corpus() -> pathlib.Path:
    if not CORPUS.is_dir():
        if os.environ.get("CI"):
            pytest.fail(f"the corpus is missing: {CORPUS} (set KINETREE_CORPUS)")
        pytest.skip(f"no corpus at {CORPUS}")
    return CORPUS


@pytest.fixture(scope="session")
def repo() -> pathlib.Path:
    return REPO
