"""The LRU cache behind built NLPs, traced OCP functions and derived BVPs."""

import doctest

import pytest

import methods.cache
from methods.cache import LRUCache


def test_the_least_recently_used_entry_goes_first():
    c = LRUCache(3)
    for k in "abc":
        c.put(k, k.upper())
    assert c.get("a") == "A"  # a is now the most recent; b the least
    c.put("d", "D")
    assert "b" not in c and len(c) == 3
    assert [c.get(k) for k in "acd"] == ["A", "C", "D"]
    c.put("c", "C2")  # overwriting refreshes too
    c.put("e", "E")
    assert "a" not in c and c.get("c") == "C2"


def test_a_miss_returns_the_default_and_clear_empties():
    c = LRUCache(1)
    assert c.get("x") is None and c.get("x", 7) == 7
    c.put("x", 0)
    assert c.get("x", 7) == 0  # a stored falsy value is a hit
    c.clear()
    assert len(c) == 0 and c.size == 1


@pytest.mark.parametrize("size", [0, -1, 1.5, True, "2"])
def test_size_is_a_positive_integer(size):
    with pytest.raises(ValueError, match="`size`"):
        LRUCache(size)


def test_docstring_example():
    assert doctest.testmod(methods.cache).failed == 0


def test_the_three_caches_are_lru_caches():
    from methods import DirectMethod, Indirect
    from methods.ocp import _FUNCTION_CACHE

    assert all(isinstance(c, LRUCache) for c in (DirectMethod._cache, Indirect._cache, _FUNCTION_CACHE))


def test_the_reintegrators_caches_are_lru_caches_of_256():
    import methods.reintegrate as mreint

    caches = (mreint._INTEGRATOR_CACHE, mreint._MAP_CACHE)
    assert all(isinstance(c, LRUCache) and c.size == 256 for c in caches)
    mreint._INTEGRATOR_CACHE.put(("a key",), (None, None))
    mreint.clear_integrator_cache()
    assert len(mreint._INTEGRATOR_CACHE) == 0
