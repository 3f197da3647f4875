"""Runs pytest on the given paths, quietly, without a cache folder in the source tree; exit 77
(ctest's SKIP) when pytest is not installed."""
import sys

try:
    import pytest
except ImportError:
    print("pytest not installed: skipped")
    sys.exit(77)

sys.exit(pytest.main(["-q", "-p", "no:cacheprovider", *sys.argv[1:]]))
